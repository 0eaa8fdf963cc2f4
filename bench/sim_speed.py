"""Simulator speed: wall seconds per minute of rig time while the rig sweeps at 2000
samples/s, firmware, bus and physical model included.

The rig is driven exactly as the host drives it, through python-can and canopen: NMT
start, homing of all four axes, the sample turned to phi_in = 90 deg (source "above",
which makes the lamella redirect) and swivelled to theta_in = 30 deg, then
elevation sweeps (object 0x2140) of -85..+85 deg at 30 deg/s, alternating in direction,
stepping the azimuth from -128 deg by -6.5 deg between them (inside the azimuth's
software limits of +-185 deg), so that the sweeps cross the lamella's band (azimuth
-133..-127 deg), the honeycomb's ring (radius 30 deg about azimuth -150 deg), the forward
lobes and, at -180 deg, the straight-through beam, until the requested rig time has
passed.  Only the sweeps and the moves between them are timed.  The sample stream (TPDO 1 and 2) is decoded
as the demo session does, so the bus work is the real one.

    python -m bench.sim_speed [--sample aerogel] [--rig-seconds 60] [--seed 0] [--repeats 3]

Each sample runs `repeats` times (fresh rig, same seed); the figure is the median.
Prints the figures and writes bench/results/sim_speed.json and sim_speed.png.  The time spent in
the plant's convert() is measured by wrapping it (about 0.2 us of overhead per call).
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import struct
import sys
import threading
import time
import can
import canopen

from bench.sdo_axes import EDS, NODE, enable, home, move
from bench.stamp import REPO, RESULTS, write_result

TARGET_S_PER_RIG_MINUTE = 10.0


class Stream(can.Listener):
    """Counts and decodes the stream frames; notes the end of each sweep."""

    def __init__(self):
        self.a = 0
        self.b = 0
        self.det_sum = 0
        self.done = threading.Event()

    def on_message_received(self, msg: can.Message) -> None:
        cid = msg.arbitration_id
        if cid == 0x180 + NODE:
            self.a += 1
            self.det_sum += int.from_bytes(msg.data[5:8], "little", signed=True)
        elif cid == 0x280 + NODE:
            self.b += 1
            struct.unpack_from("<B", msg.data, 0)
        elif cid == 0x480 + NODE and msg.data[0] in (5, 6):
            self.done.set()


class TimedConvert:
    """Wraps a plant's convert() and accumulates the wall time spent in it."""

    def __init__(self, plant):
        self.inner = plant.convert
        self.calls = 0
        self.seconds = 0.0
        plant.convert = self

    def __call__(self, *args):
        t0 = time.perf_counter()
        r = self.inner(*args)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return r


def run(sample: str | None, rig_seconds: float, seed: int, theta_in: float = 30.0) -> dict:
    opts = {} if sample in (None, "test") else {"sample": sample, "seed": seed}
    bus = can.Bus(interface="gonio_sim", channel="bench-speed", **opts)
    rig = bus.rig
    timer = TimedConvert(rig.plant)
    net = canopen.Network(bus)
    stream = Stream()
    net.listeners.append(stream)
    net.connect()
    try:
        node = canopen.RemoteNode(NODE, str(EDS))
        net.add_node(node)
        node.sdo[0x2130][1].raw = 1  # shutter open
        node.nmt.state = "OPERATIONAL"
        for n in (1, 2, 3, 4):
            enable(node, n)
            home(node, n)
        scale = {n: node.sdo[0x2010 + n - 1][1].raw / node.sdo[0x2010 + n - 1][2].raw for n in (1, 2, 3, 4)}
        node.sdo[0x2100][1].raw = 2000
        move(node, 1, round(90.0 * scale[1]))          # rotation 90 deg: phi_in = 180 - 90 = 90 deg
        move(node, 2, round(theta_in * scale[2]))
        move(node, 3, round(-128.0 * scale[3]))
        sw = node.sdo[0x2140]
        sw[1].raw = 4
        sw[4].raw = round(30.0 * scale[4])
        az, direction, sweeps = -128.0, 1, 0
        rig0, wall0 = rig.now_us, time.perf_counter()
        calls0, conv0 = timer.calls, timer.seconds
        while (rig.now_us - rig0) < rig_seconds * 1e6:
            e1, e2 = (-85.0, 85.0) if direction > 0 else (85.0, -85.0)
            sw[2].raw, sw[3].raw = round(e1 * scale[4]), round(e2 * scale[4])
            stream.done.clear()
            sw[5].raw = 1
            if not stream.done.wait(120):
                raise TimeoutError("a sweep did not finish")
            sweeps += 1
            direction = -direction
            az = az - 6.5 if az - 6.5 >= -180.0 else -128.0
            move(node, 3, round(az * scale[3]))
        wall = time.perf_counter() - wall0
        rig_s = (rig.now_us - rig0) / 1e6
        calls = timer.calls - calls0
        conv_s = timer.seconds - conv0
        return {
            "sample": sample or "test-signal plant",
            "seed": seed,
            "theta_in_deg": theta_in,
            "phi_in_deg": 90.0,
            "rig_seconds": round(rig_s, 3),
            "wall_seconds": round(wall, 3),
            "wall_seconds_per_rig_minute": round(wall / rig_s * 60.0, 3),
            "sweeps": sweeps,
            "conversions": calls,
            "stream_frames": stream.a + stream.b,
            "convert_us_per_call": round(conv_s / max(calls, 1) * 1e6, 2),
            "convert_seconds_per_rig_minute": round(conv_s / rig_s * 60.0, 3),
        }
    finally:
        net.disconnect()


def plot(rows, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(7, 4))
    names = [r["sample"] for r in rows]
    y = [r["wall_seconds_per_rig_minute"] for r in rows]
    conv = [r["convert_seconds_per_rig_minute"] for r in rows]
    x = np.arange(len(rows))
    ax.bar(x, y, color="C0", label="wall time (median of the runs)")
    ax.bar(x, conv, color="C1", width=0.5, label="of which the plant's convert()")
    ax.axhline(TARGET_S_PER_RIG_MINUTE, color="C3", ls="--", label="target 10 s per rig minute")
    ax.set_xticks(x, names, rotation=20)
    ax.set_ylabel("wall seconds per minute of rig time")
    ax.set_title("Simulator speed at 2000 samples/s (firmware, bus, optics, electronics)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", action="append",
                    help="sample(s) to run (default: all; 'test' = test-signal plant)")
    ap.add_argument("--rig-seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--theta-in", type=float, default=30.0, help="sample swivel during the sweeps (deg)")
    ap.add_argument("--quick", action="store_true", help="20 s of rig time, one run per sample")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    if args.quick:
        args.rig_seconds, args.repeats = 20.0, 1
    samples = args.sample or ["test", "empty", "lambert", "aerogel", "polymer", "honeycomb", "lamella", "clear"]
    rows = []
    for s in samples:
        runs = [run(s, args.rig_seconds, args.seed, args.theta_in) for _ in range(max(1, args.repeats))]
        runs.sort(key=lambda r: r["wall_seconds_per_rig_minute"])
        r = dict(runs[len(runs) // 2])
        r["runs_wall_seconds_per_rig_minute"] = [x["wall_seconds_per_rig_minute"] for x in runs]
        rows.append(r)
        print(f"{r['sample']:>18}: {r['wall_seconds_per_rig_minute']:6.2f} s wall per rig minute (median of "
              f"{len(runs)}: {r['runs_wall_seconds_per_rig_minute']}; {r['rig_seconds']:.1f} s rig, {r['sweeps']} "
              f"sweeps, {r['conversions']} conversions); convert() {r['convert_us_per_call']:.1f} us per call "
              f"= {r['convert_seconds_per_rig_minute']:.2f} s per rig minute", flush=True)
    if not args.no_write:
        png = RESULTS / "sim_speed.png"
        RESULTS.mkdir(parents=True, exist_ok=True)
        plot(rows, png)
        worst = max(r["wall_seconds_per_rig_minute"] for r in rows)
        out = write_result("sim_speed", {
            "title": "Simulator speed: wall time per minute of rig time at 2000 samples/s",
            "target": "<= 10 s wall per rig minute at 2000 samples/s", "target_met": bool(worst <= TARGET_S_PER_RIG_MINUTE),
            "quick": bool(args.quick), "rig_seconds": args.rig_seconds, "repeats": args.repeats,
            "summary": {"worst_wall_seconds_per_rig_minute": worst,
                        "worst_sample": max(rows, key=lambda r: r["wall_seconds_per_rig_minute"])["sample"]},
            "runs": rows, "plot": png.name})
        print(f"written {out.relative_to(REPO)} and {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
