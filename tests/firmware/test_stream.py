"""The sample stream: a 2000 samples/s sweep arrives complete and decodes from the
protocol description."""
import threading

import can

from gonio.stream import StreamLayout, decode

from ..support import enable, home

NODE = 0x10


class Collector(can.Listener):
    def __init__(self, cob_ids):
        self.frames = {c: [] for c in cob_ids}
        self.done = threading.Event()

    def on_message_received(self, msg):
        if msg.arbitration_id in self.frames:
            self.frames[msg.arbitration_id].append(bytes(msg.data))
        elif msg.arbitration_id == 0x480 + NODE and msg.data[0] in (5, 6):
            self.done.set()


def test_sweep_at_2000_samples_per_second_has_no_gaps(rig):
    net, node, _ = rig
    layout = StreamLayout.from_files(NODE)
    col = Collector(layout.cob_ids)
    net.notifier.add_listener(col)
    node.nmt.state = "OPERATIONAL"
    enable(node, 4)
    assert home(node, 4) == 0  # positions mean angles only after homing
    node.sdo[0x2100][1].raw = 2000
    sweep = node.sdo[0x2140]
    sweep[1].raw, sweep[2].raw, sweep[3].raw, sweep[4].raw = 4, -64000, 64000, 24000  # 160 deg at 30 deg/s
    sweep[5].raw = 1
    assert col.done.wait(60)
    assert sweep[6].raw == 5
    kept = sweep[8].raw
    d = decode(layout, col.frames, period_us=node.sdo[0x2100][8].raw)
    assert len(d) == kept and kept >= 10600  # 128000 increments at 24000/s, 2000/s: 10667
    assert d.lost == 0 and d.unpaired == 0
    assert set((d.seq[1:] - d.seq[:-1]).astype("uint8").tolist()) == {1}
    assert set((d.time_us[1:] - d.time_us[:-1]).tolist()) == {500}
    pos = d.fields["latched_position"]
    steps = set((pos[1:] - pos[:-1]).tolist())
    assert steps <= {11, 12, 13}, f"increments between samples {steps}: velocity not constant"
    assert pos.min() >= -64000 and pos.max() <= 64000
    assert node.sdo[0x2100][5].raw == 0, "FIFO overflowed"
