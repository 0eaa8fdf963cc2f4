"""Study 1, acquisition throughput: the highest sample rate the simulated classic CAN bus
(1 Mbit/s, bit-exact frame lengths with stuffing, arbitration by identifier) carries
with zero lost samples over at least 10^6 consecutive samples, and the bus load there.

The rig is the physical simulator with a Lambertian sample, the detector in the
transmitted light (azimuth 180 deg) moving slowly in elevation so that detector,
reference and latched position all change from sample to sample (the bits of the data
decide the stuffing).  The host talks to it only through python-can and canopen, with
its heartbeat every 100 ms as a gonio host sends it, so the stream shares the bus as
it does in a measurement.  Per rate, free-running acquisition (0x2100:02) runs until
the wanted number of samples has arrived; then

  lost      sequence-byte and time-stamp gaps of the frames that arrived (A and B),
            plus the firmware's FIFO overflow counter (0x2100:05)
  load      bits on the bus (device and host) over the virtual time, from the
            simulator's bit-exact count
  bits      mean length of a stream frame (a sample of them, recomputed bit-exactly)

The host refuses rates above its worst-case-stuffing bound (gonio.driver.acquisition:
two 135-bit frames per sample within 90 % of the bus); this study goes past it with
plain canopen writes to see what the bus really carries.  A coarse scan of rates with
10^5 samples each finds the edge; the highest loss-free rate is then confirmed with
10^6 samples, and the first rate above it that loses samples is named.

    python -m bench.throughput [--quick]    -> bench/results/throughput.json, throughput.png
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import itertools
import sys
import threading
import time

import can
import canopen
import numpy as np

from bench.sdo_axes import EDS, NODE, axis_obj, enable, home, move
from bench.stamp import REPO, RESULTS, write_result

from gonio.driver.acquisition import BUS_BITRATE, BUS_SHARE, worst_case_frame_bits

COB_A, COB_B = 0x180 + NODE, 0x280 + NODE
SCAN_RATES = (2000, 2500, 3000, 3333, 3500, 3750, 4000, 4100, 4150, 4180, 4200, 4220, 4240, 4260, 4300, 4500, 5000)
_channels = itertools.count()


class StreamCheck:
    """Runs on the rig's delivery (every frame the host side receives): counts the
    stream frames and their gaps without keeping them."""

    def __init__(self, period_us: int, frame_bits):
        self.period = period_us
        self.frame_bits = frame_bits
        self.bits = 0                 # every frame the device sent while the stream ran
        self.first_ts = self.last_ts = None
        self.n_a = self.n_b = 0
        self.gaps_a = self.gaps_b = self.time_gaps = 0
        self.last_a = self.last_b = self.last_t = None
        self.sampled: list[tuple[int, bytes]] = []
        self.enough = threading.Event()
        self.want = 0

    def __call__(self, ts: float, can_id: int, data: bytes) -> None:
        if self.n_a < self.want:
            if self.first_ts is None and can_id == COB_A:
                self.first_ts = ts
            if self.first_ts is not None:
                self.bits += self.frame_bits(can_id, data)
                self.last_ts = ts
        if can_id == COB_A:
            seq, t = data[0], int.from_bytes(data[1:5], "little")
            if self.last_a is not None:
                if seq != (self.last_a + 1) & 0xFF:
                    self.gaps_a += 1
                if (t - self.last_t) % (1 << 32) != self.period:
                    self.time_gaps += 1
            self.last_a, self.last_t = seq, t
            self.n_a += 1
            if self.n_a % 97 == 0:
                self.sampled.append((can_id, bytes(data)))
            if self.n_a == self.want:
                self.enough.set()
        elif can_id == COB_B:
            seq = data[0]
            if self.last_b is not None and seq != (self.last_b + 1) & 0xFF:
                self.gaps_b += 1
            self.last_b = seq
            self.n_b += 1
            if self.n_b % 97 == 0:
                self.sampled.append((can_id, bytes(data)))


def prepare(node, scale) -> None:
    """Detector axes enabled and homed, azimuth 180 deg (behind the sample)."""
    for n in (3, 4):
        enable(node, n)
        home(node, n)
    move(node, 3, round(180.0 * scale[3]))
    move(node, 4, round(-80.0 * scale[4]))


def run_rate(rate_hz: int, n_samples: int, seed: int = 0) -> dict:
    bus = can.Bus(interface="gonio_sim", channel=f"bench-throughput-{next(_channels)}", sample="lambert", seed=seed)
    rig = bus.rig
    net = canopen.Network(bus)
    net.connect()
    try:
        node = canopen.RemoteNode(NODE, str(EDS))
        net.add_node(node)
        hb = net.send_periodic(0x700 + 1, [0x05], 0.1)   # the host's heartbeat, as gonio sends it
        node.nmt.state = "OPERATIONAL"
        node.sdo[0x2130][1].raw = 1
        scale = {n: node.sdo[0x2010 + n - 1][1].raw / node.sdo[0x2010 + n - 1][2].raw for n in (1, 2, 3, 4)}
        prepare(node, scale)
        node.sdo[0x2100][1].raw = rate_hz
        period = node.sdo[0x2100][8].raw
        node.sdo[0x2100][7].raw = 4
        # a slow elevation move that outlasts the run: the latched position changes all the time
        duration_s = n_samples * period * 1e-6
        node.sdo[axis_obj(4, 0x6081)].raw = max(1, round(160.0 / (duration_s + 2.0) * scale[4]))
        move(node, 4, round(80.0 * scale[4]), wait=False)
        check = StreamCheck(period, rig.sil.frame_bits)
        check.want = n_samples
        rig.add_listener(check)
        before = rig.bus_report()
        t_wall = time.perf_counter()
        node.sdo[0x2100][2].raw = 1
        if not check.enough.wait(60.0 + 0.5 * duration_s * 60):
            raise TimeoutError(f"{rate_hz} samples/s: only {check.n_a} of {n_samples} samples arrived")
        node.sdo[0x2100][2].raw = 0
        after = rig.bus_report()
        wall = time.perf_counter() - t_wall
        rig.remove_listener(check)
        overflows = node.sdo[0x2100][5].raw
        high_water = node.sdo[0x2100][6].raw
        fifo = node.sdo[0x2000][4].raw
        hb.stop()
        dt = check.last_ts - check.first_ts
        # the host's frames in that time: its heartbeat (SDO traffic stops while streaming)
        host_bits = rig.sil.frame_bits(0x701, bytes([0x05])) * dt / 0.1
        bits = check.bits + host_bits
        stream_bits = [rig.sil.frame_bits(c, d) for c, d in check.sampled]
        lost = check.gaps_a + check.gaps_b + check.time_gaps + overflows
        return {
            "rate_hz": rate_hz, "period_us": period, "actual_rate_hz": 1e6 / period,
            "samples": min(check.n_a, n_samples), "frames_b": check.n_b, "rig_seconds": round(dt, 3),
            "wall_seconds": round(wall, 2),
            "sequence_gaps_a": check.gaps_a, "sequence_gaps_b": check.gaps_b, "time_gaps": check.time_gaps,
            "fifo_overflows": overflows, "fifo_high_water": high_water, "fifo_capacity": fifo,
            "lost": lost, "bus_load": bits / (dt * BUS_BITRATE),
            "mean_stream_frame_bits": float(np.mean(stream_bits)),
            "max_stream_frame_bits_seen": int(np.max(stream_bits)),
            "error_frames": after["error_frames"] - before["error_frames"],
            "dropped_to_host": after["dropped_to_host"] - before["dropped_to_host"],
        }
    finally:
        net.disconnect()


def plot(rows, confirm, host_bound, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.2))
    r = np.array([x["actual_rate_hz"] for x in rows])
    load = np.array([x["bus_load"] for x in rows])
    lost = np.array([x["lost"] for x in rows])
    ax.plot(r, 100 * load, "o-", color="C0", label="bus load (bits on the bus / bit time)")
    ax.scatter(r[lost > 0], 100 * load[lost > 0], s=80, facecolors="none", edgecolors="C3", label="samples lost")
    ax.axvline(host_bound, color="0.4", ls="--", label=f"host bound {host_bound} /s (worst-case stuffing)")
    ax.axvline(2000, color="C2", ls=":", label="target 2000 /s")
    if confirm:
        ax.scatter([confirm["actual_rate_hz"]], [100 * confirm["bus_load"]], marker="*", s=180, color="C1",
                   zorder=5, label=f"{confirm['samples']:.0e} samples, none lost")
    ax.set_xlabel("sample rate (samples/s)")
    ax.set_ylabel("bus load (%)")
    ax.set_ylim(0, 105)
    ax.set_title("Sample stream on classic CAN at 1 Mbit/s (simulated, bit-exact)")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2e4 samples per scan rate, 2e5 for the confirmation")
    ap.add_argument("--scan-samples", type=int, default=100_000)
    ap.add_argument("--confirm-samples", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    n_scan = 20_000 if args.quick else args.scan_samples
    n_confirm = 200_000 if args.quick else args.confirm_samples
    host_bound = int(BUS_SHARE * BUS_BITRATE / (2 * worst_case_frame_bits(8)))
    rows, periods = [], set()
    for rate in SCAN_RATES:
        period = round(1e6 / rate)
        if period in periods:
            continue
        periods.add(period)
        r = run_rate(rate, n_scan)
        rows.append(r)
        print(f"{rate:5d}/s (period {r['period_us']} us): {r['samples']} samples, lost {r['lost']:6d} "
              f"(FIFO overflows {r['fifo_overflows']}, high water {r['fifo_high_water']}/{r['fifo_capacity']}), "
              f"bus load {100 * r['bus_load']:.1f} %, stream frame {r['mean_stream_frame_bits']:.1f} bits; "
              f"{r['wall_seconds']:.1f} s wall", flush=True)
    clean = [r for r in rows if r["lost"] == 0]
    first_loss = min((r for r in rows if r["lost"] > 0), key=lambda r: r["actual_rate_hz"], default=None)
    # confirm the highest loss-free rate with the long run; step down while it loses samples
    confirm, attempts = None, []
    for cand in sorted(clean, key=lambda r: -r["actual_rate_hz"]):
        c = run_rate(cand["rate_hz"], n_confirm)
        attempts.append(c)
        print(f"confirmation at {cand['rate_hz']}/s: {c['samples']} samples, lost {c['lost']}, "
              f"bus load {100 * c['bus_load']:.1f} %; {c['wall_seconds']:.1f} s wall", flush=True)
        if c["lost"] == 0:
            confirm = c
            break
        first_loss = c if first_loss is None or c["actual_rate_hz"] < first_loss["actual_rate_hz"] else first_loss
    at_2000 = next((r for r in rows if r["rate_hz"] == 2000), None)
    sustained = confirm["actual_rate_hz"] if confirm and confirm["lost"] == 0 else None
    met = bool(sustained is not None and sustained >= 2000 and confirm["samples"] >= 1_000_000)
    summary = {
        "highest_loss_free_rate_hz": sustained, "confirmed_samples": confirm["samples"] if confirm else 0,
        "bus_load_at_that_rate": confirm["bus_load"] if confirm else None,
        "first_lossy_rate_hz": first_loss["actual_rate_hz"] if first_loss else None,
        "host_refuses_above_hz": host_bound, "bus_load_at_2000_hz": at_2000["bus_load"] if at_2000 else None,
        "mean_stream_frame_bits": float(np.mean([r["mean_stream_frame_bits"] for r in rows])),
        "worst_case_frame_bits": worst_case_frame_bits(8),
    }
    png = RESULTS / "throughput.png"
    RESULTS.mkdir(parents=True, exist_ok=True)
    plot(rows, confirm, host_bound, png)
    out = write_result("throughput", {
        "title": "Acquisition throughput over classic CAN at 1 Mbit/s",
        "target": ">= 2000 samples/s sustained with zero lost samples in >= 10^6 samples",
        "target_met": met, "quick": bool(args.quick), "scan_samples": n_scan, "rows": rows, "confirmation": confirm,
        "confirmation_attempts": attempts,
        "summary": summary, "plot": png.name,
        "configuration": "physical simulator, sample lambert, seed 0, free-running acquisition, detector at azimuth "
                         "180 deg moving in elevation, host heartbeat every 100 ms"})
    print(f"wrote {out.relative_to(REPO)} and {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
