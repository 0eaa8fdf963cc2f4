"""The settling flag covers every conversion whose averaging window overlaps the
amplifier's settling after a gain switch: a conversion averages its input over the
whole period before its time stamp, so at 500 samples/s (2 ms) the first sample after a
switch is still settling even for stages whose settling time (0x2123) is 0.5 ms."""
from gonio.stream import StreamLayout, decode

from ..support import NODE, SweepWatcher, axis_index, enable, home, move, sweep


def test_first_sample_after_every_switch_at_500_per_second_is_flagged(rig):
    net, node, _ = rig
    layout = StreamLayout.from_files(NODE)
    watcher = SweepWatcher(layout.cob_ids)
    net.notifier.add_listener(watcher)
    node.nmt.state = "OPERATIONAL"
    node.sdo[0x2130][1].raw = 1
    for n in (3, 4):
        enable(node, n)
        home(node, n)
    node.sdo[axis_index(3, 0x6040)].raw = 0x0F  # drop bit 4 after homing: a new set-point is an edge
    move(node, 3, 180 * 800)   # the test plant's beam: azimuth 180, elevation 0
    # through the beam (peak 1e-4 A on 1e-9 A): auto-ranging crosses five decades each way
    assert sweep(node, watcher, 4, -2400, 2400, 1600, rate=500) == 5
    period = node.sdo[0x2100][8].raw
    settling = [node.sdo[0x2123][k + 1].raw for k in range(8)]
    d = decode(layout, watcher.frames, period_us=period)
    stage, flagged, t = d.flags["gain_stage"], d.flags["settling"], d.time_us
    switches = [i for i in range(1, len(d)) if stage[i] != stage[i - 1]]
    assert len(switches) >= 8, f"only {len(switches)} gain switches in a sweep through the beam"
    for i in switches:
        # the switch happens right after conversion i-1 decided it
        j = i
        while j < len(d) and stage[j] == stage[i] and t[j] - t[i - 1] < settling[stage[i]] + period:
            assert flagged[j], (f"sample {j} at stage {stage[j]}, {t[j] - t[i - 1]} us after the switch: its "
                                f"window began before the {settling[stage[i]]} us settling time ended, "
                                f"yet it is not flagged")
            j += 1
        if j < len(d) and stage[j] == stage[i]:
            assert not flagged[j], f"sample {j}, {t[j] - t[i - 1]} us after the switch, is settled but flagged"
