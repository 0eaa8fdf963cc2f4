"""The host knows every emergency the firmware can send, by the firmware's own codes: the
EMCY_* of the header the firmware is built with (generated from protocol/emcy.toml), per
axis where the firmware adds the axis index, each with a meaning and the fatality the
protocol gives it; and the host's generated names are those gen_od.py writes from protocol/."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gonio import od_names
from gonio.driver.device import Emergency
from gonio.od_names import EMERGENCY_CODES

REPO = Path(__file__).resolve().parents[2]
GEN_OD = REPO / "protocol" / "gen_od.py"
FIRMWARE = REPO / "firmware"


@pytest.fixture(scope="module")
def firmware_header(tmp_path_factory) -> tuple[dict[str, int], int]:
    """(EMCY_* name -> code, number of axes), as the firmware's build generates them."""
    out = tmp_path_factory.mktemp("gen")
    subprocess.run([sys.executable, str(GEN_OD), "c", str(out)], check=True)
    text = (out / "emcy_gen.h").read_text()
    codes = {m[1]: int(m[2], 16) for m in re.finditer(r"#define (EMCY_\w+) 0x([0-9A-F]{4})u", text)}
    assert codes, "the generated header defines no EMCY_* code"
    axes = re.search(r"#define OD_AXIS_COUNT (\d+)u", (out / "od_gen.h").read_text())
    return codes, int(axes[1])


def _firmware_sources() -> str:
    files = [p for d in ("app", "acq", "canopen", "motion", "port") for p in (FIRMWARE / d).rglob("*.[ch]")]
    return "\n".join(p.read_text() for p in files)


def test_every_code_the_firmware_sends_is_in_the_hosts_table_with_a_meaning(firmware_header):
    header, axis_count = firmware_header
    per_axis = set(re.findall(r"\b(EMCY_[A-Z0-9_]+)\s*\+\s*\w+->n\b", _firmware_sources()))
    assert {"EMCY_LIMIT_SWITCH", "EMCY_HOMING"} <= per_axis, per_axis
    for name, code in header.items():
        for c in ([code + k for k in range(axis_count)] if name in per_axis else [code]):
            known = EMERGENCY_CODES.get(c)
            assert known is not None, f"{name} + {c - code} = 0x{c:04X} is not in the host's table"
            assert known.name == name and known.summary and "unknown" not in known.summary
        assert getattr(od_names, name) == code, f"the host's {name} differs from the firmware's"
    assert {e.name for e in EMERGENCY_CODES.values()} == set(header), "the host names a code the firmware lacks"


def test_the_firmware_uses_only_the_generated_codes(firmware_header):
    header, _ = firmware_header
    sources = _firmware_sources()
    assert not re.findall(r"#define (EMCY_\w+) 0x", sources), "an EMCY code is written by hand in firmware/"
    local = set(re.findall(r"#define (EMCY_\w+)", sources))   # include guards, queue sizes
    used = set(re.findall(r"\b(EMCY_[A-Z0-9_]+)\b", sources)) - local
    assert used and used <= set(header), f"not generated from protocol/emcy.toml: {sorted(used - set(header))}"


def test_an_absent_adc_is_fatal_and_lost_conversions_are_not():
    assert EMERGENCY_CODES[0x5010].fatal, "no ADC, nothing to measure: the run cannot go on"
    assert Emergency(0x5010, 0x01, bytes(5), 0.0).describe() == "EMCY 0x5010 (ADC not answering), error register 0x01"
    # CRC errors and missed conversions are rate-limited events that cost samples (counted
    # from the stream's time stamps), like a FIFO overflow
    for code in (0x5020, 0x5030, 0xFF30):
        assert not EMERGENCY_CODES[code].fatal, f"0x{code:04X}"
    fatal = {c for c, e in EMERGENCY_CODES.items() if e.fatal}
    assert fatal == {0x5010, 0x8130, 0x9000} | {0xFF10 + n for n in range(4)} | {0xFF20 + n for n in range(4)}
    assert EMERGENCY_CODES[0xFF13].summary == "limit switch of axis 4"
    assert not Emergency(0x1234, 0x01, bytes(5), 0.0).fatal
    assert "(unknown)" in Emergency(0x1234, 0x01, bytes(5), 0.0).describe()


def test_the_hosts_names_are_what_gen_od_writes_from_the_eds_now():
    r = subprocess.run([sys.executable, str(GEN_OD), "check-py", od_names.__file__], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert od_names.GAIN_MODE == (0x2120, 1)
    assert od_names.AXIS_STATUSWORD.of(1) == (0x6041, 0) and od_names.AXIS_STATUSWORD.of(4) == (0x6041 + 3 * 0x800, 0)
    assert od_names.TPDO_MAPPING_PARAMETER_HIGHEST_SUB.of(2) == (0x1A01, 0)
    assert od_names.GAIN_TRANSIMPEDANCE[7] == (0x2121, 8)
    with pytest.raises(ValueError):
        od_names.AXIS_STATUSWORD.of(5)
