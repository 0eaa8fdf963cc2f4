"""Reader of the shared test vectors (protocol/vectors/*.txt; syntax in their README)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

VECTORS = Path(__file__).resolve().parents[2] / "protocol" / "vectors"


@dataclasses.dataclass
class Step:
    kind: str                       # reset, send, wait, sample
    line: int
    frame: tuple[int, bytes] | None = None
    wait_ms: int = 0
    sample: dict | None = None
    expect: list = dataclasses.field(default_factory=list)  # [(id, bytes)] after this step


def _frame(text: str, where: str) -> tuple[int, bytes]:
    parts = text.split()
    try:
        can_id = int(parts[0], 16)
        data = bytes(int(b, 16) for b in parts[1:])
    except (ValueError, IndexError) as e:
        raise ValueError(f"{where}: malformed frame {text!r}") from e
    if can_id > 0x7FF or len(data) > 8:
        raise ValueError(f"{where}: frame {text!r} is not a classic 11-bit frame of at most 8 bytes")
    return can_id, data


def load(name: str) -> list[Step]:
    path = VECTORS / name
    steps: list[Step] = []
    for n, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{path.name}:{n}"
        if line == "reset":
            steps.append(Step("reset", n))
        elif line.startswith(">"):
            steps.append(Step("send", n, frame=_frame(line[1:], where)))
        elif line.startswith("<"):
            if not steps:
                raise ValueError(f"{where}: expected frame before any action")
            steps[-1].expect.append(_frame(line[1:], where))
        elif line.startswith("wait"):
            steps.append(Step("wait", n, wait_ms=int(line[4:])))
        elif line.startswith("sample"):
            kv = dict(tok.split("=", 1) for tok in line[6:].split())
            steps.append(Step("sample", n, sample={k: int(v, 0) for k, v in kv.items()}))
        else:
            raise ValueError(f"{where}: cannot parse {raw!r}")
    return steps
