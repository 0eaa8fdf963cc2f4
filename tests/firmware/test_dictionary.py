"""Every object of protocol/gonio.eds, uploaded through canopen: type, length and
default as the EDS declares them; every writable entry round-trips; the device's
stored EDS and digest are this EDS."""
import hashlib
import struct
import zlib

import canopen
import pytest
from canopen.objectdictionary import ODArray, ODRecord, ODVariable, datatypes

from gonio.protocol_files import EDS_PATH

# entries whose value is the device's live state rather than its EDS default, and why
LIVE = {
    (0x2131, 1): "interlock input (closed on the simulated rig)",
    (0x2131, 2): "lamp-ready input",
    (0x2160, 0): "device clock",
    (0x2020, 1): "switch inputs", (0x2020, 2): "switch inputs", (0x2020, 3): "switch inputs",
    (0x2020, 4): "switch inputs",
    (0x1021, 0): "stored EDS (checked below)",
    (0x2001, 0): "digest (checked below)",
}
for n in range(4):
    LIVE[(0x6041 + 0x800 * n, 0)] = "statusword: computed by the state machine"

SIZES = {datatypes.BOOLEAN: 1, datatypes.INTEGER8: 1, datatypes.UNSIGNED8: 1, datatypes.INTEGER16: 2,
         datatypes.UNSIGNED16: 2, datatypes.INTEGER24: 3, datatypes.UNSIGNED24: 3, datatypes.INTEGER32: 4,
         datatypes.UNSIGNED32: 4, datatypes.REAL32: 4}


def entries(od):
    for obj in od.values():
        if isinstance(obj, ODVariable):
            yield obj
        elif isinstance(obj, (ODRecord, ODArray)):
            yield from obj.values()


def test_every_readable_entry_has_the_eds_type_length_and_default(rig):
    net, node, _ = rig
    checked = 0
    for var in entries(node.object_dictionary):
        if var.access_type == "wo":
            continue
        raw = node.sdo.upload(var.index, var.subindex)
        where = f"0x{var.index:04X}:{var.subindex:02X} {var.name}"
        if var.data_type in SIZES:
            assert len(raw) == SIZES[var.data_type], f"{where}: {len(raw)} bytes for type 0x{var.data_type:02X}"
        if (var.index, var.subindex) in LIVE or var.default is None:
            continue
        value = var.decode_raw(raw)
        if var.data_type == datatypes.REAL32:
            assert value == pytest.approx(var.default, rel=1e-7), where
        else:
            assert value == var.default, f"{where}: device has {value!r}, the EDS default is {var.default!r}"
        checked += 1
    assert checked > 250


def _test_value(var):
    """A valid value different from the default where the object allows one."""
    local = 0x6000 + (var.index - 0x6000) % 0x800 if 0x6000 <= var.index < 0x8000 else var.index
    key = (local, var.subindex)
    special = {
        (0x1003, 0): 0,            # only 0 (clears the history)
        (0x1016, 1): (1 << 16) | 250,
        (0x6040, 0): 0x0000,       # disable voltage: harmless
        (0x6060, 0): 3,            # profile velocity
        (0x6098, 0): 35,
        (0x605A, 0): 2,
        (0x2100, 2): 0,            # stop acquisition
        (0x2130, 1): 0,            # close the shutter
        (0x2140, 5): 0,            # abort (nothing to abort)
        (0x2120, 4): 7000000,      # down threshold keeps > 10x up
        (0x2120, 5): 600000,
        (0x2150, 5): 1,            # clear the counters
    }
    if key in special:
        return special[key]
    if var.index in range(0x1400, 0x1C00):
        return None  # PDO parameters: their own procedure, tested below
    d = var.default
    if var.max is not None and d + 1 <= var.max:
        return d + 1
    if var.min is not None and d - 1 >= var.min:
        return d - 1
    return d


def test_every_writable_entry_round_trips(rig):
    net, node, _ = rig
    written = 0
    for var in entries(node.object_dictionary):
        if not var.writable:
            continue
        value = _test_value(var)
        if value is None:
            continue
        where = f"0x{var.index:04X}:{var.subindex:02X} {var.name}"
        try:
            node.sdo.download(var.index, var.subindex, var.encode_raw(value))
        except canopen.SdoAbortedError as e:
            pytest.fail(f"{where}: writing {value!r} aborted with 0x{e.code:08X}")
        written += 1
        if var.readable:
            back = var.decode_raw(node.sdo.upload(var.index, var.subindex))
            expect = 0 if (var.index, var.subindex) == (0x1003, 0) else value
            assert back == expect, f"{where}: wrote {value!r}, read back {back!r}"
    assert written > 60


def test_pdo_parameters_round_trip_through_the_mapping_procedure(rig):
    net, node, _ = rig
    node.tpdo.read()
    tpdo = node.tpdo[3]  # statuswords, disabled by default
    assert not tpdo.enabled
    tpdo.clear()
    tpdo.add_variable(0x6041)
    tpdo.add_variable(0x6064)
    tpdo.trans_type = 255
    tpdo.enabled = True
    tpdo.save()  # canopen's own CiA 301 procedure: invalidate, sub 0 = 0, entries, count, validate
    node.tpdo.read()
    assert node.tpdo[3].enabled
    assert [(v.index, v.subindex) for v in node.tpdo[3].map] == [(0x6041, 0), (0x6064, 0)]


def test_device_stores_this_eds_and_its_digest(rig):
    net, node, _ = rig
    eds = EDS_PATH.read_bytes()
    with node.sdo.open(0x1021, 0, "rb", block_transfer=True) as f:
        stored = f.read()
    assert zlib.decompress(stored) == eds
    assert node.sdo.upload(0x1022, 0) == b"\x80"
    assert node.sdo.upload(0x2001, 0) == hashlib.sha256(eds).digest()
    version = struct.unpack("<I", node.sdo.upload(0x2000, 1))[0]
    assert version == 0x00010000


def test_identity_matches_the_eds_device_info(rig):
    net, node, _ = rig
    info = node.object_dictionary.device_information
    assert node.sdo[0x1018][2].raw == info.product_number
    assert node.sdo[0x1018][3].raw == info.revision_number
    assert node.sdo[0x1008].raw == info.product_name
