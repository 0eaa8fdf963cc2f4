"""Decoding of the sample stream from its one description.

Which TPDOs carry a sample, and which bytes hold what, comes from the default
mapping of those TPDOs in protocol/gonio.eds (or the mapping read from the device)
plus the roles and bit fields in protocol/sample_stream.toml -- never from constants
written here.  Frames of consecutive samples may interleave on the bus; frames of one
COB-ID keep their order, so A and B are paired by walking both in order and matching
the sequence byte.  Decoding is vectorised over whole sweeps.
"""
from __future__ import annotations

import configparser
import dataclasses
import tomllib
from pathlib import Path

import numpy as np

from .od_names import TPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_TPDO, TPDO_MAPPING_PARAMETER_HIGHEST_SUB
from .protocol_files import EDS_PATH, STREAM_PATH

# CiA 301 data types that can be mapped into the stream: code -> (bytes, signed)
_MAPPABLE = {0x01: (1, False), 0x02: (1, True), 0x03: (2, True), 0x04: (4, True), 0x05: (1, False),
             0x06: (2, False), 0x07: (4, False), 0x10: (3, True), 0x16: (3, False)}


def _flag_bits(stream_path: Path = STREAM_PATH) -> dict[str, int]:
    desc = tomllib.loads(Path(stream_path).read_text())["gain_and_flags"]
    return {k: ((1 << int(v["bits"])) - 1) << int(v["lsb"]) for k, v in desc.items()}


# masks of the gain-and-flags byte, by name (from protocol/sample_stream.toml)
FLAG_BITS = _flag_bits()


class StreamLayoutError(ValueError):
    """The EDS / stream description (or a device's mapping) cannot be decoded."""


@dataclasses.dataclass(frozen=True)
class Field:
    role: str          # e.g. "time_stamp" (from sample_stream.toml), or "0x2111:04" if it has none
    offset: int        # byte offset in the frame
    size: int          # bytes
    signed: bool


@dataclasses.dataclass(frozen=True)
class FrameLayout:
    cob_id: int
    fields: tuple[Field, ...]

    @property
    def length(self) -> int:
        return sum(f.size for f in self.fields)


@dataclasses.dataclass(frozen=True)
class StreamLayout:
    frames: tuple[FrameLayout, ...]
    pair_role: str
    bits: dict  # bit-field name of gain_and_flags -> (lsb, width)

    @classmethod
    def from_files(cls, node_id: int = 0x10, eds_path: Path = EDS_PATH, stream_path: Path = STREAM_PATH,
                   mappings: dict[int, list[int]] | None = None, cob_ids: dict[int, int] | None = None):
        """Layout from the EDS defaults; `mappings` (TPDO number -> mapping entries) and
        `cob_ids` override them with what was read from a device."""
        desc = tomllib.loads(Path(stream_path).read_text())
        eds = configparser.RawConfigParser(inline_comment_prefixes=(";",))
        eds.optionxform = str
        eds.read(eds_path)
        record = int(desc["stream"]["record"])
        role_of = {int(sub): role for role, sub in desc["fields"].items()}

        def entry_type(index: int, sub: int) -> int:
            sec = f"{index:04X}sub{sub:X}"
            if not eds.has_section(sec):
                sec = f"{index:04X}"
            if not eds.has_section(sec):
                raise StreamLayoutError(f"mapped object 0x{index:04X}:{sub:02X} is not in {eds_path}")
            return int(eds.get(sec, "DataType"), 0)

        def default(index: int, sub: int) -> int:
            v = eds.get(f"{index:04X}sub{sub:X}", "DefaultValue").upper().replace(" ", "")
            if "$NODEID" in v:
                return int(v.replace("$NODEID", "").strip("+"), 0) + node_id
            return int(v, 0)

        frames = []
        for tpdo in desc["stream"]["frames"]:
            n = int(tpdo.removeprefix("TPDO"))
            if mappings and n in mappings:
                entries = mappings[n]
            else:
                mapping = TPDO_MAPPING_PARAMETER_HIGHEST_SUB.of(n)   # sub 0 the count, 1.. the entries
                entries = [default(mapping.index, k) for k in range(1, default(*mapping) + 1)]
            cob = (cob_ids[n] if cob_ids and n in cob_ids
                   else default(*TPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_TPDO.of(n)))
            if cob & 0x80000000:
                raise StreamLayoutError(f"{tpdo} (COB-ID 0x{cob:08X}) is disabled; the stream needs it")
            fields, off = [], 0
            for e in entries:
                index, sub, bits = e >> 16, (e >> 8) & 0xFF, e & 0xFF
                dtype = entry_type(index, sub)
                if dtype not in _MAPPABLE:
                    raise StreamLayoutError(f"0x{index:04X}:{sub:02X} has data type 0x{dtype:04X}, not decodable")
                size, signed = _MAPPABLE[dtype]
                if bits != 8 * size:
                    raise StreamLayoutError(f"0x{index:04X}:{sub:02X} is mapped with {bits} bits, "
                                            f"its type has {8 * size}")
                role = role_of.get(sub) if index == record else f"0x{index:04X}:{sub:02X}"
                fields.append(Field(role, off, size, signed))
                off += size
            if off > 8:
                raise StreamLayoutError(f"{tpdo} maps {off} bytes, more than a CAN frame")
            frames.append(FrameLayout(cob & 0x7FF, tuple(fields)))
        pair = desc["stream"]["pair_by"]
        for fl in frames:
            if pair not in [f.role for f in fl.fields]:
                raise StreamLayoutError(f"frame 0x{fl.cob_id:03X} does not carry the pairing field {pair!r}")
        bits = {k: (int(v["lsb"]), int(v["bits"])) for k, v in desc["gain_and_flags"].items()}
        return cls(tuple(frames), pair, bits)

    @property
    def cob_ids(self) -> tuple[int, ...]:
        return tuple(f.cob_id for f in self.frames)


def _column(raw: np.ndarray, f: Field) -> np.ndarray:
    """Little-endian integers of one field from an (N, 8) uint8 array."""
    v = np.zeros(len(raw), dtype=np.int64)
    for k in range(f.size):
        v |= raw[:, f.offset + k].astype(np.int64) << (8 * k)
    if f.signed:
        sign = np.int64(1) << (8 * f.size - 1)
        v = (v ^ sign) - sign
    return v


def _frames_array(frames: list[bytes]) -> np.ndarray:
    a = np.zeros((len(frames), 8), dtype=np.uint8)
    for i, d in enumerate(frames):
        a[i, :len(d)] = np.frombuffer(d, dtype=np.uint8)
    return a


def _pair(seq_a: np.ndarray, seq_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices (ia, ib) of the frames A and B of the same samples, in order."""
    if len(seq_a) == len(seq_b) and np.array_equal(seq_a, seq_b):
        idx = np.arange(len(seq_a))
        return idx, idx
    ia, ib, out_a, out_b = 0, 0, [], []
    while ia < len(seq_a) and ib < len(seq_b):
        d = (int(seq_b[ib]) - int(seq_a[ia])) % 256
        if d == 0:
            out_a.append(ia)
            out_b.append(ib)
            ia += 1
            ib += 1
        elif d < 128:
            ia += 1  # frame B of this sample was lost
        else:
            ib += 1  # frame A of this sample was lost
    return np.array(out_a, dtype=np.intp), np.array(out_b, dtype=np.intp)


@dataclasses.dataclass
class DecodedStream:
    """Samples of one stream segment (e.g. one sweep), in order."""

    seq: np.ndarray          # uint8 sequence
    time_us: np.ndarray      # int64, device clock unwrapped (relative to its first wrap)
    fields: dict             # role -> int64 array (detector_raw, reference_raw, latched_position, ...)
    flags: dict              # bit-field name -> int array (gain_stage, saturated, ...)
    lost: int                # samples missing according to the sequence and the time stamps
    unpaired: int            # frames whose partner never arrived

    def __len__(self) -> int:
        return len(self.seq)


def decode(layout: StreamLayout, frames_by_cob: dict[int, list[bytes]], period_us: int | None = None,
           time_origin_us: int | None = None) -> DecodedStream:
    """Decodes the stream frames collected per COB-ID (each list in arrival order)."""
    if len(layout.frames) < 1:
        raise StreamLayoutError("the stream has no frames")
    arrays = [_frames_array(frames_by_cob.get(fl.cob_id, [])) for fl in layout.frames]
    pair_fields = [next(f for f in fl.fields if f.role == layout.pair_role) for fl in layout.frames]
    seqs = [_column(a, pf) for a, pf in zip(arrays, pair_fields)]
    idx = [np.arange(len(seqs[0]))]
    for k in range(1, len(arrays)):
        i0, ik = _pair(seqs[0][idx[0]], seqs[k])
        idx = [ix[i0] for ix in idx] + [ik]
    n_frames = sum(len(a) for a in arrays)
    n = len(idx[0])
    columns: dict[str, np.ndarray] = {}
    for a, fl, ix in zip(arrays, layout.frames, idx):
        rows = a[ix]
        for f in fl.fields:
            if f.role not in columns:
                columns[f.role] = _column(rows, f)
    seq = columns.pop(layout.pair_role).astype(np.uint8) if n else np.zeros(0, np.uint8)
    flags = {}
    gf = columns.get("gain_and_flags")
    if gf is not None:
        for name, (lsb, width) in layout.bits.items():
            flags[name] = (gf >> lsb) & ((1 << width) - 1)
    t = columns.pop("time_stamp", None)
    time_us = np.zeros(n, dtype=np.int64)
    lost = 0
    if t is not None and n:
        steps = np.diff(t) % (1 << 32)
        time_us = np.concatenate([[t[0]], t[0] + np.cumsum(steps)]).astype(np.int64)
        if time_origin_us is not None:
            time_us += time_origin_us - (time_origin_us % (1 << 32))
    if n > 1:
        dseq = (np.diff(seq.astype(np.int64)) % 256) - 1
        if period_us:
            # the time stamps tell gaps of 256 and more, which the sequence byte cannot
            dt_gap = np.rint(np.diff(time_us) / period_us).astype(np.int64) - 1
            lost = int(np.maximum(dseq, dt_gap).sum())
        else:
            lost = int(dseq.sum())
    return DecodedStream(seq, time_us, columns, flags, lost, n_frames - n * len(layout.frames))
