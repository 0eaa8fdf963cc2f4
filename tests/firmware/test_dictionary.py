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


# writable entries whose only valid write is their default, so the round trip cannot
# tell a write from an ignored one; each is exercised where its effect shows
DEFAULT_ONLY = {
    (0x1003, 0): "only 0 may be written: the test fills the history first, so the write is seen to clear it",
    (0x2140, 5): "1 starts a sweep, which needs an enabled axis and moves it (test_stream, test_sdo_aborts)",
}
RANGES = {datatypes.BOOLEAN: (0, 1), datatypes.INTEGER8: (-2**7, 2**7 - 1), datatypes.UNSIGNED8: (0, 2**8 - 1),
          datatypes.INTEGER16: (-2**15, 2**15 - 1), datatypes.UNSIGNED16: (0, 2**16 - 1),
          datatypes.INTEGER24: (-2**23, 2**23 - 1), datatypes.UNSIGNED24: (0, 2**24 - 1),
          datatypes.INTEGER32: (-2**31, 2**31 - 1), datatypes.UNSIGNED32: (0, 2**32 - 1)}


def _local_key(var):
    local = 0x6000 + (var.index - 0x6000) % 0x800 if 0x6000 <= var.index < 0x8000 else var.index
    return local, var.subindex


def _test_value(var):
    """A valid value different from the default (None: not written here), and the value to
    write back after the read where the test value would start something (None: none)."""
    key = _local_key(var)
    special = {
        (0x1003, 0): (0, None),             # only 0 (clears the history)
        (0x1016, 1): ((1 << 16) | 250, None),
        (0x6040, 0): (0x0006, None),        # shutdown: ready to switch on, no power, no motion
        (0x6060, 0): (3, None),             # profile velocity (the axis is not enabled)
        (0x6098, 0): (35, None),
        (0x605A, 0): (2, None),
        (0x607D, 1): (var.default - 1, None),  # the limits widen: min down, max up
        (0x607D, 2): (var.default + 1, None),
        (0x2100, 2): (1, 0),                # start free-running acquisition, then stop it
        (0x2130, 1): (1, 0),                # open the shutter (the interlock is closed), then close it
        (0x2140, 5): (0, None),             # abort (nothing to abort): see DEFAULT_ONLY
        (0x2120, 4): (7000000, None),       # down threshold keeps > 10x up
        (0x2120, 5): (600000, None),
        (0x2150, 5): (1, None),             # clear the counters
    }
    if key in special:
        return special[key]
    if var.index in range(0x1400, 0x1C00):
        return None, None  # PDO parameters: their own procedure, tested below
    d = var.default
    lo, hi = RANGES.get(var.data_type, (None, None))
    lo = var.min if var.min is not None else lo
    hi = var.max if var.max is not None else hi
    if hi is not None and d + 1 <= hi:
        return d + 1, None
    if lo is not None and d - 1 >= lo:
        return d - 1, None
    return d, None


def test_every_writable_entry_round_trips(rig):
    net, node, _ = rig
    node.nmt.state = "OPERATIONAL"  # acquisition starts only there
    # an interlock opening and closing leaves EMCY 0x9000 in the history (0x1003), so that
    # writing 0 to 0x1003:00 (its one valid value, the default) visibly clears it
    sil = net.bus.rig.sil
    sil.set_inputs(interlock_closed=False, lamp_ready=True)
    net.bus.rig.run_while_busy()
    sil.set_inputs(interlock_closed=True, lamp_ready=True)
    net.bus.rig.run_while_busy()
    assert node.sdo[0x1003][0].raw >= 1, "the interlock opening left no entry in the error history"
    written = 0
    for var in entries(node.object_dictionary):
        if not var.writable:
            continue
        value, restore = _test_value(var)
        if value is None:
            continue
        where = f"0x{var.index:04X}:{var.subindex:02X} {var.name}"
        if _local_key(var) not in DEFAULT_ONLY:
            assert value != var.default, f"{where}: the test value {value!r} is the default: it proves nothing"
        try:
            node.sdo.download(var.index, var.subindex, var.encode_raw(value))
        except canopen.SdoAbortedError as e:
            pytest.fail(f"{where}: writing {value!r} aborted with 0x{e.code:08X}")
        written += 1
        if var.readable:
            back = var.decode_raw(node.sdo.upload(var.index, var.subindex))
            expect = 0 if (var.index, var.subindex) == (0x1003, 0) else value
            assert back == expect, f"{where}: wrote {value!r}, read back {back!r}"
        if restore is not None:
            node.sdo.download(var.index, var.subindex, var.encode_raw(restore))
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
