#!/usr/bin/env python3
"""Generate the firmware's object-dictionary tables and emergency codes, the host's
names for both, and the dictionary and emergency parts of docs/protocol.md, from
protocol/gonio.eds and protocol/emcy.toml, the single sources of truth.

    gen_od.py c OUTDIR             writes OUTDIR/od_gen.h, OUTDIR/od_gen.c, OUTDIR/emcy_gen.h
    gen_od.py py FILE.py           writes the host's names (host/gonio/od_names.py)
    gen_od.py check-py FILE.py     exits 1 if that file is stale
    gen_od.py docs FILE.md         rewrites the generated blocks of FILE.md
    gen_od.py check-docs FILE.md   exits 1 if those blocks are stale

Only the standard library is used, so the firmware builds without the project's
virtual environment.  The C side never repeats an index, type, limit or default:
code refers to entries through the ODE_* identifiers and g_od fields emitted here;
the host refers to them through the names of od_names.py, derived the same way.
"""
from __future__ import annotations

import configparser
import dataclasses
import hashlib
import re
import sys
import tomllib
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
EDS_PATH = HERE / "gonio.eds"
STREAM_PATH = HERE / "sample_stream.toml"
EMCY_PATH = HERE / "emcy.toml"

AXIS_FIRST, AXIS_LAST, AXIS_STRIDE, AXIS_COUNT = 0x6000, 0x7FFF, 0x800, 4

# CiA 301 data types the firmware supports: code -> (C type, size in bytes, signed)
TYPES = {
    0x01: ("uint8_t", 1, False),   # BOOLEAN
    0x02: ("int8_t", 1, True),
    0x03: ("int16_t", 2, True),
    0x04: ("int32_t", 4, True),
    0x05: ("uint8_t", 1, False),
    0x06: ("uint16_t", 2, False),
    0x07: ("uint32_t", 4, False),
    0x08: ("float", 4, True),      # REAL32
    0x10: ("int32_t", 3, True),    # INTEGER24, stored in 32 bits, 3 bytes on the bus
    0x16: ("uint32_t", 3, False),  # UNSIGNED24
}
STRING_TYPES = {0x09, 0x0A, 0x0F}  # VISIBLE_STRING, OCTET_STRING, DOMAIN

ACCESS = {"ro": "OD_A_R", "wo": "OD_A_W", "rw": "OD_A_R | OD_A_W", "rwr": "OD_A_R | OD_A_W",
          "rww": "OD_A_R | OD_A_W", "const": "OD_A_R | OD_A_CONST"}


class EdsError(Exception):
    """The EDS does not describe something the firmware can build."""


def slug(name: str) -> str:
    s = re.sub(r"[^0-9a-zA-Z]+", "_", name).strip("_").lower()
    if not s or s[0].isdigit():
        s = "x" + s
    return s


@dataclasses.dataclass
class Entry:
    index: int
    sub: int
    name: str
    dtype: int
    access: str
    default: str | None
    pdo: bool
    low: str | None
    high: str | None
    description: str
    unit: str
    obj: "Obj" = None
    field: str = ""       # C lvalue inside g_od, e.g. axis[0].statusword
    ident: str = ""       # ODE_* enum name


@dataclasses.dataclass
class Obj:
    index: int
    name: str
    otype: int            # 7 VAR, 8 ARRAY, 9 RECORD, 2 DOMAIN
    description: str
    entries: list


def parse_eds(path: Path = EDS_PATH) -> tuple[configparser.RawConfigParser, list[Obj]]:
    cp = configparser.RawConfigParser(inline_comment_prefixes=(";",))
    cp.optionxform = str
    with open(path, encoding="ascii") as f:
        cp.read_file(f)
    objs: dict[int, Obj] = {}

    def entry(section: str, index: int, sub: int) -> Entry:
        get = lambda k, d=None: cp.get(section, k, fallback=d)
        try:
            dtype = int(get("DataType"), 0)
            access = get("AccessType").lower()
        except (TypeError, ValueError) as e:
            raise EdsError(f"[{section}]: DataType/AccessType missing or malformed") from e
        if dtype not in TYPES and dtype not in STRING_TYPES:
            raise EdsError(f"[{section}]: data type 0x{dtype:04X} is not supported by the firmware")
        if access not in ACCESS:
            raise EdsError(f"[{section}]: AccessType {access!r} is not one of {sorted(ACCESS)}")
        return Entry(index, sub, get("ParameterName"), dtype, access, get("DefaultValue"),
                     bool(int(get("PDOMapping", "0"), 0)), get("LowLimit"), get("HighLimit"),
                     get("Description", ""), get("Unit", ""))

    for section in cp.sections():
        if re.fullmatch(r"[0-9A-Fa-f]{4}", section):
            index = int(section, 16)
            otype = int(cp.get(section, "ObjectType", fallback="0x7"), 0)
            o = Obj(index, cp.get(section, "ParameterName"), otype,
                    cp.get(section, "Description", fallback=""), [])
            if otype in (0x7, 0x2):
                o.entries.append(entry(section, index, 0))
            objs[index] = o
    for section in cp.sections():
        m = re.fullmatch(r"([0-9A-Fa-f]{4})sub([0-9A-Fa-f]+)", section)
        if m:
            index, sub = int(m.group(1), 16), int(m.group(2), 16)
            if index not in objs:
                raise EdsError(f"[{section}] has no parent object [{m.group(1)}]")
            objs[index].entries.append(entry(section, index, sub))
    out = sorted(objs.values(), key=lambda o: o.index)
    for o in out:
        o.entries.sort(key=lambda e: e.sub)
        for e in o.entries:
            e.obj = o
        if o.otype in (0x8, 0x9):
            subs = [e.sub for e in o.entries]
            if subs != list(range(len(subs))):
                raise EdsError(f"object 0x{o.index:04X}: sub-indices {subs} are not 0..n")
    return cp, out


def axis_of(index: int) -> int | None:
    if AXIS_FIRST <= index <= AXIS_LAST:
        return (index - AXIS_FIRST) // AXIS_STRIDE
    return None


def local_name(o: Obj) -> str:
    """Name of an axis object without its 'Axis n ' prefix."""
    return re.sub(r"^Axis \d+ ", "", o.name)


FAMILY_RE = re.compile(r"^(?P<pre>.*?)\b(?P<num>\d+)\b(?P<post>.*)$")


def int_value(text: str, node_id_rel_ok: bool, what: str) -> tuple[int, bool]:
    t = text.replace(" ", "")
    rel = False
    if "$NODEID" in t.upper():
        if not node_id_rel_ok:
            raise EdsError(f"{what}: $NODEID only allowed in defaults")
        rel = True
        t = re.sub(r"\+?\$NODEID\+?", "", t, flags=re.I)
    return int(t, 0), rel


class EmcyTableError(EdsError):
    """emcy.toml does not describe a set of emergency codes."""


EMCY_FIELDS = {"code": int, "c_name": str, "summary": str, "detail": str, "info": str, "fatal": bool}


@dataclasses.dataclass(frozen=True)
class Emcy:
    """One row of emcy.toml: an emergency code, or a code per axis."""
    code: int
    c_name: str
    summary: str
    detail: str
    info: str
    fatal: bool
    axes: int = 0         # 0: one code; n: code + axis index 0..n-1

    def codes(self) -> list[tuple[int, str]]:
        """(code, summary) of every code the row stands for."""
        if not self.axes:
            return [(self.code, self.summary)]
        return [(self.code + k, self.summary.format(axis=k + 1)) for k in range(self.axes)]


def parse_emcy(path: Path = EMCY_PATH) -> list[Emcy]:
    try:
        rows = tomllib.loads(path.read_text()).get("emcy", [])
    except tomllib.TOMLDecodeError as e:
        raise EmcyTableError(str(e)) from e
    out, codes, names = [], {}, set()
    for i, row in enumerate(rows):
        what = f"[[emcy]] {i + 1} ({row.get('c_name', '?')})"
        missing, extra = set(EMCY_FIELDS) - set(row), set(row) - set(EMCY_FIELDS) - {"axes"}
        if missing or extra:
            raise EmcyTableError(f"{what}: " + "; ".join(
                ([f"missing {sorted(missing)}"] if missing else []) + ([f"unknown {sorted(extra)}"] if extra else [])))
        for k, t in EMCY_FIELDS.items():
            if type(row[k]) is not t:
                raise EmcyTableError(f"{what}: {k} = {row[k]!r} is not a {t.__name__}")
        axes = row.get("axes", 0)
        if type(axes) is not int or not 0 <= axes <= 16:
            raise EmcyTableError(f"{what}: axes = {axes!r} is not a number of axes")
        if ("{axis}" in row["summary"]) != bool(axes):
            raise EmcyTableError(f"{what}: the summary names {{axis}} if and only if the code is per axis")
        if not re.fullmatch(r"EMCY_[A-Z0-9_]+", row["c_name"]) or row["c_name"] in names:
            raise EmcyTableError(f"{what}: c_name must be a new EMCY_* identifier")
        names.add(row["c_name"])
        e = Emcy(row["code"], row["c_name"], row["summary"], row["detail"], row["info"], row["fatal"], axes)
        for c, _ in e.codes():
            if not 0 <= c <= 0xFFFF:
                raise EmcyTableError(f"{what}: code 0x{c:X} is not a 16-bit error code")
            if c in codes:
                raise EmcyTableError(f"{what}: code 0x{c:04X} is also {codes[c]}")
            codes[c] = e.c_name
        out.append(e)
    return sorted(out, key=lambda e: e.code)


class Model:
    """Everything the generators and the docs need, derived from the EDS and emcy.toml."""

    def __init__(self, eds_path: Path = EDS_PATH, stream_path: Path = STREAM_PATH, emcy_path: Path = EMCY_PATH):
        self.eds_bytes = eds_path.read_bytes()
        self.cp, self.objs = parse_eds(eds_path)
        self.stream = tomllib.loads(stream_path.read_text())
        self.emcy = parse_emcy(emcy_path)
        self.entries: list[Entry] = [e for o in self.objs for e in o.entries]
        self._check_axes()
        self._assign_fields()
        self._check_stream()
        self._derive_sizes()

    # -- structure -----------------------------------------------------------------
    def _check_axes(self):
        blocks = [[o for o in self.objs if axis_of(o.index) == a] for a in range(AXIS_COUNT)]
        ref = [(o.index, local_name(o), tuple((e.sub, e.dtype) for e in o.entries)) for o in blocks[0]]
        for a in range(1, AXIS_COUNT):
            got = [(o.index - a * AXIS_STRIDE, local_name(o), tuple((e.sub, e.dtype) for e in o.entries))
                   for o in blocks[a]]
            if got != ref:
                raise EdsError(f"axis {a + 1} objects differ from axis 1 in index, name or type")
        self.axis_objs = blocks[0]
        self.axis_entry_stride = sum(len(o.entries) for o in blocks[0])

    def _assign_fields(self):
        """Give every entry a C storage location and an enum identifier."""
        families: dict[tuple, list[Obj]] = {}
        for o in self.objs:
            if axis_of(o.index) is not None:
                continue
            m = FAMILY_RE.match(o.name)
            if m:
                families.setdefault((m["pre"], m["post"], layout_key(o)), []).append(o)
        self.family_of: dict[int, tuple[str, int, int]] = {}   # index -> (array name, position, count)
        for (pre, post, _), members in families.items():
            nums = [int(FAMILY_RE.match(o.name)["num"]) for o in members]
            if len(members) > 1 and nums == list(range(1, len(members) + 1)):
                name = slug(f"{pre} {post}")
                for i, o in enumerate(members):
                    self.family_of[o.index] = (name, i, len(members))
        for o in self.objs:
            a = axis_of(o.index)
            if a is not None:            # axis[a].<name>
                base, nm = f"axis[{a}].", slug(local_name(o))
                ident_obj = f"AXIS{a + 1}_{nm.upper()}"
            elif o.index in self.family_of:   # <family>[i] (records only)
                if o.otype != 0x9:
                    raise EdsError(f"0x{o.index:04X}: numbered families must be RECORDs")
                name, i, _ = self.family_of[o.index]
                base, nm = f"{name}[{i}]", None
                ident_obj = slug(o.name).upper()
            else:
                base, nm = "", slug(o.name)
                ident_obj = nm.upper()
            for e in o.entries:
                if o.otype in (0x7, 0x2):
                    e.field, e.ident = base + nm, f"ODE_{ident_obj}"
                elif o.otype == 0x8:
                    e.field = f"{base}{nm}_count" if e.sub == 0 else f"{base}{nm}[{e.sub - 1}]"
                    e.ident = f"ODE_{ident_obj}_{e.sub}" if e.sub else f"ODE_{ident_obj}_COUNT"
                else:
                    fname = "highest_sub" if e.sub == 0 else slug(e.name)
                    e.field = (f"{base}.{fname}" if nm is None else f"{base}{nm}.{fname}")
                    e.ident = f"ODE_{ident_obj}_{fname.upper()}"
        seen = {}
        for e in self.entries:
            if e.ident in seen:
                raise EdsError(f"0x{e.index:04X}:{e.sub} and 0x{seen[e.ident].index:04X}:"
                               f"{seen[e.ident].sub} both map to {e.ident}; rename one")
            seen[e.ident] = e

    def _check_stream(self):
        s = self.stream["stream"]
        rec = int(s["record"])
        for tpdo in s["frames"]:
            n = int(tpdo.removeprefix("TPDO"))
            maps = self.default_mapping(0x1A00 + n - 1)
            for idx, sub, bits in maps:
                if idx != rec:
                    raise EdsError(f"{tpdo} default mapping holds 0x{idx:04X}, not the sample record")
        roles = self.stream["fields"]
        pair = roles[s["pair_by"]]
        for tpdo in s["frames"]:
            subs = [sub for _, sub, _ in self.default_mapping(0x1A00 + int(tpdo[4:]) - 1)]
            if pair not in subs:
                raise EdsError(f"{tpdo} must carry the pairing field {s['pair_by']}")

    def _entry(self, index: int, sub: int) -> Entry:
        for e in self.entries:
            if (e.index, e.sub) == (index, sub):
                return e
        raise EdsError(f"0x{index:04X}:{sub:02X} is missing; the firmware sizes its buffers from it")

    def _derive_sizes(self):
        """Sizes the C code builds buffers and loops with, taken from the objects that
        report them (so that the device cannot say one thing and do another)."""
        fifo = self._entry(0x2000, 4)
        if fifo.access != "const" or fifo.default is None:
            raise EdsError("0x2000:04 Sample FIFO capacity must be a const with a default")
        self.fifo_capacity = int_value(fifo.default, False, "0x2000:04 DefaultValue")[0]
        if self.fifo_capacity < 2 or self.fifo_capacity & (self.fifo_capacity - 1) \
                or self.fifo_capacity > 0xFFFF:
            raise EdsError(f"0x2000:04 Sample FIFO capacity {self.fifo_capacity}: "
                           "the ring needs a power of two that its UNSIGNED16 high-water mark can count")
        # one entry per amplifier stage in each per-stage array
        counts = {}
        for index in (0x2121, 0x2122, 0x2123):
            o = next((o for o in self.objs if o.index == index), None)
            if o is None or o.otype != 0x8:
                raise EdsError(f"0x{index:04X} must be an ARRAY with one entry per gain stage")
            counts[index] = len(o.entries) - 1
        if len(set(counts.values())) != 1:
            raise EdsError(f"the per-stage arrays disagree on the number of gain stages: "
                           + ", ".join(f"0x{i:04X} has {n}" for i, n in counts.items()))
        self.gain_stages = counts[0x2123]
        manual = self._entry(0x2120, 2)
        if manual.high is None or int_value(manual.high, False, "0x2120:02 HighLimit")[0] != self.gain_stages - 1:
            raise EdsError(f"0x2120:02 Manual stage HighLimit must be {self.gain_stages - 1} "
                           f"(stages 0..{self.gain_stages - 1})")
        bits = self.stream["gain_and_flags"]["gain_stage"]["bits"]
        if self.gain_stages > 1 << bits:
            raise EdsError(f"{self.gain_stages} gain stages do not fit the stream's {bits}-bit gain_stage field")

    def default_mapping(self, map_index: int) -> list[tuple[int, int, int]]:
        o = next(o for o in self.objs if o.index == map_index)
        count = int(o.entries[0].default, 0)
        out = []
        for e in o.entries[1:count + 1]:
            v = int(e.default, 0)
            out.append((v >> 16, (v >> 8) & 0xFF, v & 0xFF))
        return out

    def file_version(self) -> int:
        return (int(self.cp.get("FileInfo", "FileVersion"), 0) << 16) | int(
            self.cp.get("FileInfo", "FileRevision"), 0)


def layout_key(o: Obj) -> tuple:
    return tuple((e.sub, e.dtype, e.name) for e in o.entries) + (o.otype,)


# ------------------------------------------------------------------------------------
# C generation
# ------------------------------------------------------------------------------------

def c_struct_fields(m: Model, objs: list[Obj], indent: str) -> list[str]:
    lines = []
    done_families = set()
    for o in objs:
        if o.index in m.family_of and axis_of(o.index) is None:
            name, i, count = m.family_of[o.index]
            if name in done_families:
                continue
            done_families.add(name)
            lines.append(f"{indent}struct {{")
            lines += record_fields(o, indent + "    ")
            lines.append(f"{indent}}} {name}[{count}];   /* 0x{o.index:04X}.. {o.name} .. */")
            continue
        nm = slug(local_name(o)) if axis_of(o.index) is not None else slug(o.name)
        if o.otype in (0x7, 0x2) and o.entries[0].dtype in STRING_TYPES:
            lines.append(f"{indent}/* 0x{o.index:04X} {o.name}: constant bytes, see g_od_entries */")
        elif o.otype in (0x7, 0x2):
            lines.append(f"{indent}{scalar_decl(o.entries[0], nm)}   /* 0x{o.index:04X} */")
        elif o.otype == 0x8:
            e1 = o.entries[1]
            lines.append(f"{indent}uint8_t {nm}_count;   /* 0x{o.index:04X}:00 */")
            lines.append(f"{indent}{scalar_decl(e1, nm, len(o.entries) - 1)}   /* 0x{o.index:04X}:01.. */")
        else:
            lines.append(f"{indent}struct {{   /* 0x{o.index:04X} {o.name} */")
            lines += record_fields(o, indent + "    ")
            lines.append(f"{indent}}} {nm};")
    return lines


def record_fields(o: Obj, indent: str) -> list[str]:
    out = []
    for e in o.entries:
        fname = "highest_sub" if e.sub == 0 else slug(e.name)
        out.append(f"{indent}{scalar_decl(e, fname)}")
    return out


def scalar_decl(e: Entry, name: str, count: int | None = None) -> str:
    arr = f"[{count}]" if count else ""
    if e.dtype in STRING_TYPES:
        return f"const uint8_t *{name}{arr};"
    return f"{TYPES[e.dtype][0]} {name}{arr};"


def c_literal_default(e: Entry) -> tuple[str, bool]:
    """Default value as the int32 bit pattern stored in the entry table."""
    if e.default is None or e.dtype in STRING_TYPES:
        return "0", False
    if e.dtype == 0x08:
        import struct
        bits = struct.unpack("<i", struct.pack("<f", float(e.default)))[0]
        return str(bits), False
    v, rel = int_value(e.default, True, f"0x{e.index:04X}:{e.sub} DefaultValue")
    _, size, signed = TYPES[e.dtype]
    if size == 4 and not signed and v >= 1 << 31:
        v -= 1 << 32
    return (f"(int32_t){v}" if v < 0 else f"{v}"), rel


def c_limit(e: Entry, text: str | None, what: str) -> str | None:
    if text is None:
        return None
    v, _ = int_value(text, False, f"0x{e.index:04X}:{e.sub} {what}")
    if not -(1 << 31) <= v < (1 << 31):
        raise EdsError(f"0x{e.index:04X}:{e.sub} {what} {text} does not fit the firmware's int32 limits")
    return str(v)


def gen_c(m: Model, outdir: Path) -> None:
    outdir.mkdir(parents=True, exist_ok=True)
    digest = hashlib.sha256(m.eds_bytes).digest()
    blob = zlib.compress(m.eds_bytes, 9)
    banner = (f"/* Generated by protocol/gen_od.py from protocol/gonio.eds\n"
              f" * (sha256 {digest.hex()}). Do not edit: change the EDS and rebuild. */\n")
    h = [banner, "#ifndef OD_GEN_H", "#define OD_GEN_H", "", "#include <stdint.h>", ""]
    h.append(f"#define OD_ENTRY_COUNT {len(m.entries)}u")
    h.append(f"#define OD_AXIS_COUNT {AXIS_COUNT}u")
    h.append(f"#define OD_AXIS_INDEX_STRIDE 0x{AXIS_STRIDE:X}u")
    h.append(f"#define OD_AXIS_ENTRY_STRIDE {m.axis_entry_stride}u")
    h.append(f"#define OD_DICTIONARY_VERSION 0x{m.file_version():08X}u")
    h.append(f"#define OD_EDS_BLOB_LEN {len(blob)}u")
    h.append(f"#define OD_SAMPLE_FIFO_CAPACITY {m.fifo_capacity}u   /* 0x2000:04, a power of two */")
    h.append(f"#define OD_GAIN_STAGE_COUNT {m.gain_stages}u   /* entries of 0x2121..0x2123; 0x2120:02 up to "
             f"{m.gain_stages - 1} */")
    h.append("")
    # sample-stream bit fields from protocol/sample_stream.toml
    h.append("/* Sample-stream layout, from protocol/sample_stream.toml */")
    for name, spec in m.stream["gain_and_flags"].items():
        mask = ((1 << spec["bits"]) - 1) << spec["lsb"]
        h.append(f"#define SAMPLE_{name.upper()}_SHIFT {spec['lsb']}u")
        h.append(f"#define SAMPLE_{name.upper()}_MASK 0x{mask:02X}u")
    for n, tpdo in enumerate(m.stream["stream"]["frames"]):
        h.append(f"#define SAMPLE_STREAM_TPDO_{'AB'[n]} {int(tpdo[4:]) - 1}u   /* {tpdo} */")
    h.append("")
    # storage struct
    h.append("/* One CiA 402 axis: objects at 0x6000 + OD_AXIS_INDEX_STRIDE * n */")
    h.append("typedef struct {")
    h += c_struct_fields(m, m.axis_objs, "    ")
    h.append("} od_axis_t;")
    h.append("")
    h.append("/* Every value of the dictionary, in RAM */")
    h.append("typedef struct {")
    h += c_struct_fields(m, [o for o in m.objs if axis_of(o.index) is None], "    ")
    h.append(f"    od_axis_t axis[{AXIS_COUNT}];")
    h.append("} od_data_t;")
    h.append("")
    h.append("/* Entry identifiers: positions in g_od_entries (sorted by index, sub-index) */")
    h.append("enum od_entry_id {")
    for i, e in enumerate(m.entries):
        h.append(f"    {e.ident} = {i},   /* 0x{e.index:04X}:{e.sub:02X} {e.name} */")
    h.append("};")
    h.append("#define ODE_AXIS(n, NAME) ((uint16_t)(ODE_AXIS1_##NAME + (n) * OD_AXIS_ENTRY_STRIDE))")
    h.append("")
    h.append("/* Object indices, for services that address whole objects */")
    for o in m.objs:
        if axis_of(o.index) not in (None, 0):
            continue
        nm = (f"AXIS_{slug(local_name(o)).upper()}" if axis_of(o.index) == 0 else slug(o.name).upper())
        h.append(f"#define ODX_{nm} 0x{o.index:04X}u")
    h += ["", "#endif", ""]
    (outdir / "od_gen.h").write_text("\n".join(h))

    c = [banner, '#include "od.h"', '#include "od_gen.h"', "", "od_data_t g_od;", ""]
    c.append(f"const uint8_t g_od_digest[32] = {{{', '.join(f'0x{b:02X}' for b in digest)}}};")
    c.append("const uint8_t g_od_eds_blob[OD_EDS_BLOB_LEN] = {")
    for i in range(0, len(blob), 16):
        c.append("    " + ", ".join(f"0x{b:02X}" for b in blob[i:i + 16]) + ",")
    c.append("};")
    strings = {}
    for e in m.entries:
        if e.dtype == 0x09 and e.default is not None:
            strings[e.ident] = e.default
    for ident, text in strings.items():
        esc = text.replace("\\", "\\\\").replace('"', '\\"')
        c.append(f'static const char k_{ident.lower()}[] = "{esc}";')
    c.append("")
    c.append("const od_entry_t g_od_entries[OD_ENTRY_COUNT] = {")
    for e in m.entries:
        attrs = [ACCESS[e.access]]
        if e.pdo:
            attrs.append("OD_A_TPDO" if e.access in ("ro", "const") else "OD_A_TPDO | OD_A_RPDO")
        lo, hi = c_limit(e, e.low, "LowLimit"), c_limit(e, e.high, "HighLimit")
        if lo is not None or hi is not None:
            attrs.append("OD_A_LIMITS")
        default, rel = c_literal_default(e)
        if rel:
            attrs.append("OD_A_NODEID")
        if e.dtype in STRING_TYPES:
            if e.dtype == 0x09:
                data, size = f"(void *)k_{e.ident.lower()}", len(e.default or "")
            elif e.index == 0x1021:
                data, size = "(void *)g_od_eds_blob", "OD_EDS_BLOB_LEN"
            elif e.index == 0x2001:
                data, size = "(void *)g_od_digest", 32
            else:
                raise EdsError(f"0x{e.index:04X}: the firmware has no storage for this "
                               f"{'DOMAIN' if e.dtype == 0x0F else 'string'}")
        else:
            data, size = f"&g_od.{e.field}", TYPES[e.dtype][1]
        lo = lo if lo is not None else ("INT32_MIN" if TYPES.get(e.dtype, ("", 0, True))[2] else "0")
        hi = hi if hi is not None else "INT32_MAX"
        c.append(f"    {{0x{e.index:04X}u, 0x{e.sub:02X}u, 0x{e.dtype:02X}u, {' | '.join(attrs)}, "
                 f"{size}{'u' if isinstance(size, int) else ''}, {data}, {default}, {lo}, {hi}}},   /* {e.ident} */")
    c.append("};")
    c.append("")
    (outdir / "od_gen.c").write_text("\n".join(c))
    (outdir / "emcy_gen.h").write_text(emcy_header(m))


def emcy_header(m: Model) -> str:
    h = ["/* Generated by protocol/gen_od.py from protocol/emcy.toml. Do not edit: change emcy.toml and rebuild. */",
         "#ifndef EMCY_GEN_H", "#define EMCY_GEN_H", "", "/* Emergency codes the firmware sends */"]
    for e in m.emcy:
        what = (f"+ axis index 0..{e.axes - 1}: {e.summary.format(axis='n+1')}" if e.axes else e.summary)
        h.append(f"#define {e.c_name} 0x{e.code:04X}u   /* {what} */")
    h += ["", "#endif", ""]
    return "\n".join(h)


# ------------------------------------------------------------------------------------
# The host's names
# ------------------------------------------------------------------------------------

PY_HEADER = '''"""Names of the controller's dictionary entries and emergency codes, for the host.

Generated by protocol/gen_od.py from gonio.eds and emcy.toml; do not edit: change those
and run `make docs` (`make check-docs` fails while this file is stale).

An entry is read and written as `device.read(*GAIN_MODE)`, `device.write(*GAIN_MODE, 1)`.
The names come from the EDS ParameterNames as the C identifiers (ODE_*) do.  An object
that exists once per member of a numbered family -- per axis (CiA 402, axis n at
0x6000 + 0x800*(n-1)), per PDO, per axis scale -- has one NumberedEntry for all members,
without the member's number: AXIS_STATUSWORD.of(n) is axis n's statusword.
An ARRAY's elements are a tuple (sub-index k at position k-1) beside its NAME_COUNT.
"""
from __future__ import annotations

from typing import NamedTuple


class Entry(NamedTuple):
    """One entry of the dictionary."""
    index: int
    sub: int


class NumberedEntry(NamedTuple):
    """The entry `sub` that every member of a numbered family has; member n (1..count)
    holds it in object first + stride*(n-1)."""
    first: int
    sub: int
    stride: int
    count: int

    def of(self, n: int) -> Entry:
        if not 1 <= n <= self.count:
            raise ValueError(f"member {n} of 0x{self.first:04X}..: expected 1..{self.count}")
        return Entry(self.first + self.stride * (n - 1), self.sub)


class EmergencyCode(NamedTuple):
    """An emergency code the controller sends; fatal: a run cannot go on from it."""
    name: str
    code: int
    summary: str
    fatal: bool
'''


def host_names(m: Model) -> str:
    """The text of the host's od_names.py."""
    lines = [PY_HEADER]
    names: dict[str, str] = {}

    def claim(name: str, comment: str) -> None:
        if name in names:
            raise EdsError(f"{comment} and {names[name]} both map to the host name {name}; rename one")
        names[name] = comment

    def add(name: str, value: str, comment: str) -> None:
        claim(name, comment)
        lines.append(f"{name} = {value}   # {comment}")

    def family_members(o: Obj) -> tuple[str, int, int] | None:
        """(name prefix, stride, count) for the first member of a numbered family, else None."""
        a = axis_of(o.index)
        if a is not None:
            return (f"AXIS_{slug(local_name(o)).upper()}", AXIS_STRIDE, AXIS_COUNT) if a == 0 else None
        if o.index not in m.family_of:
            return None
        fam, i, count = m.family_of[o.index]
        if i:
            return None
        idx = sorted(x for x, f in m.family_of.items() if f[0] == fam)
        strides = {b - a for a, b in zip(idx, idx[1:])}
        if len(strides) != 1:
            raise EdsError(f"the family {fam} (0x{idx[0]:04X}..) is not evenly spaced; the host cannot number it")
        return fam.upper(), strides.pop(), count

    lines.append("\n# -- dictionary entries " + "-" * 66)
    for o in m.objs:
        numbered = family_members(o)
        if numbered is None and (axis_of(o.index) is not None or o.index in m.family_of):
            continue          # a later member of a family
        prefix = numbered[0] if numbered else slug(o.name).upper()

        def ref(sub: int) -> str:
            if numbered:
                return f"NumberedEntry(0x{o.index:04X}, {sub}, 0x{numbered[1]:X}, {numbered[2]})"
            return f"Entry(0x{o.index:04X}, {sub})"
        if numbered:
            where = f"0x{o.index:04X}+" + ("(n-1)" if numbered[1] == 1 else f"0x{numbered[1]:X}*(n-1)")
            title = re.sub(r"\b\d+\b", "n", o.name, count=1)
        else:
            where, title = f"0x{o.index:04X}", o.name
        if o.otype in (0x7, 0x2):
            add(prefix, ref(0), f"{where}:00 {title}")
        elif o.otype == 0x8:
            add(f"{prefix}_COUNT", ref(0), f"{where}:00 {title}: {o.entries[0].name}")
            claim(prefix, f"{where}:01..{o.entries[-1].sub:02X} {title}")
            lines.append(f"{prefix} = (   # {names[prefix]}")
            refs = [ref(e.sub) + "," for e in o.entries[1:]]
            per_line = 4 if numbered else 6
            for k in range(0, len(refs), per_line):
                lines.append("    " + " ".join(refs[k:k + per_line]))
            lines.append(")")
        else:
            for e in o.entries:
                fname = "HIGHEST_SUB" if e.sub == 0 else slug(e.name).upper()
                add(f"{prefix}_{fname}", ref(e.sub), f"{where}:{e.sub:02X} {title}: {e.name}")

    lines.append("\n# -- emergency codes (the first axis's for codes per axis) " + "-" * 32)
    for e in m.emcy:
        what = f"+ axis index 0..{e.axes - 1}: {e.summary.format(axis='n+1')}" if e.axes else e.summary
        add(e.c_name, f"0x{e.code:04X}", what)
    lines.append("")
    lines.append("EMERGENCY_CODES = {")
    for e in m.emcy:
        for code, summary in e.codes():
            lines.append(f"    0x{code:04X}: EmergencyCode({e.c_name!r}, 0x{code:04X}, {summary!r}, {e.fatal}),")
    lines.append("}")
    lines.append("")
    return "\n".join(lines)


def write_host_names(m: Model, path: Path, check: bool) -> int:
    new = host_names(m)
    if check:
        if not path.exists() or path.read_text() != new:
            print(f"{path}: the host's names are stale; run `make docs`", file=sys.stderr)
            return 1
        return 0
    path.write_text(new)
    return 0


# ------------------------------------------------------------------------------------
# Docs
# ------------------------------------------------------------------------------------

BEGIN = "<!-- BEGIN DICTIONARY: generated by protocol/gen_od.py from protocol/gonio.eds; do not edit -->"
END = "<!-- END DICTIONARY -->"
TYPE_NAMES = {0x01: "BOOLEAN", 0x02: "INTEGER8", 0x03: "INTEGER16", 0x04: "INTEGER32", 0x05: "UNSIGNED8",
              0x06: "UNSIGNED16", 0x07: "UNSIGNED32", 0x08: "REAL32", 0x09: "VISIBLE_STRING",
              0x0A: "OCTET_STRING", 0x0F: "DOMAIN", 0x10: "INTEGER24", 0x16: "UNSIGNED24"}


def docs_block(m: Model) -> str:
    rows = [BEGIN, "", f"Dictionary version {m.file_version() >> 16}.{m.file_version() & 0xFFFF}, "
            f"{len(m.objs)} objects, {len(m.entries)} entries. Axis objects are listed once, for axis 1; "
            f"axis n has them at index + 0x800*(n-1) with its own defaults and limits (shown for axis 1).", ""]
    rows.append("| Index:sub | Name | Type | Access | PDO | Default | Limits | Unit | Meaning |")
    rows.append("|---|---|---|---|---|---|---|---|---|")
    for o in m.objs:
        if axis_of(o.index) not in (None, 0):
            continue
        if o.otype in (0x8, 0x9):
            rows.append(f"| **0x{o.index:04X}** | **{o.name}** | {'ARRAY' if o.otype == 8 else 'RECORD'} "
                        f"| | | | | | {o.description} |")
        for e in o.entries:
            lim = f"{e.low or ''}..{e.high or ''}" if (e.low or e.high) else ""
            rows.append(f"| 0x{e.index:04X}:{e.sub:02X} | {e.name} | {TYPE_NAMES[e.dtype]} | {e.access} | "
                        f"{'yes' if e.pdo else ''} | {e.default if e.default is not None else ''} | {lim} | "
                        f"{e.unit} | {e.description if o.otype in (7, 2) and not e.description else e.description} |")
    rows += ["", END]
    return "\n".join(rows)


EMCY_BEGIN = "<!-- BEGIN EMERGENCIES: generated by protocol/gen_od.py from protocol/emcy.toml; do not edit -->"
EMCY_END = "<!-- END EMERGENCIES -->"


def emcy_docs_block(m: Model) -> str:
    rows = [EMCY_BEGIN, "", "| code | meaning | manufacturer bytes | stops a run |", "|---|---|---|---|"]
    for e in m.emcy:
        code = f"0x{e.code:04X} + n" if e.axes else f"0x{e.code:04X}"
        meaning = e.summary.format(axis="n+1") + (f": {e.detail}" if e.detail else "")
        rows.append(f"| {code} | {meaning} | {e.info} | {'yes' if e.fatal else 'no'} |")
    rows += ["", EMCY_END]
    return "\n".join(rows)


def write_docs(m: Model, md: Path, check: bool) -> int:
    text = md.read_text()
    new = text
    for begin, end, block, what in ((BEGIN, END, docs_block(m), "dictionary"),
                                    (EMCY_BEGIN, EMCY_END, emcy_docs_block(m), "emergency")):
        if begin not in new or end not in new:
            print(f"{md}: no generated-{what} markers", file=sys.stderr)
            return 1
        pre, rest = new.split(begin, 1)
        _, post = rest.split(end, 1)
        new = pre + block + post
    if check:
        if new != text:
            print(f"{md}: the generated tables are stale; run `make docs`", file=sys.stderr)
            return 1
        return 0
    md.write_text(new)
    return 0


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[1] not in ("c", "py", "check-py", "docs", "check-docs"):
        print(__doc__, file=sys.stderr)
        return 2
    try:
        m = Model()
    except (EdsError, configparser.Error, KeyError, ValueError) as e:
        source = EMCY_PATH if isinstance(e, EmcyTableError) else EDS_PATH
        print(f"gen_od.py: {source.name}: {e}", file=sys.stderr)
        return 1
    if argv[1] == "c":
        gen_c(m, Path(argv[2]))
        return 0
    if argv[1] in ("py", "check-py"):
        return write_host_names(m, Path(argv[2]), check=argv[1] == "check-py")
    return write_docs(m, Path(argv[2]), check=argv[1] == "check-docs")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
