"""The lamp's warm-up, judged by the host from the reference detector through the
firmware, against the simulator's lamp (gonio_sim.lamp_supply and gonio_sim.lamp): the
host must call the lamp settled when the true beam power's drift over the window falls
below the rate, and never while it is above."""
from __future__ import annotations

import numpy as np
import pytest

from gonio.lab.config import WarmupCriterion
from gonio.lab.lamp_warmup import LampNotSettled, WarmupMonitor, drift_pct_per_min, watch_warmup
from gonio.lab.lines import LabLines
from gonio_sim.lamp import Lamp

from .lab_rig import connect, sim_lab_config

RATE_HZ = 10


def true_settle_time_s(power, t_on_s: float, criterion: WarmupCriterion) -> float:
    """First instant (on the 10 Hz sample grid) at which the true power's relative
    least-squares slope over the window is below the rate: the simulator's truth."""
    t = np.arange(t_on_s, t_on_s + criterion.timeout_s, 1.0 / RATE_HZ)
    p = np.array([power(round(x * 1e6)) for x in t])
    n = round(criterion.window_s * RATE_HZ) + 1
    for k in range(n, len(t)):
        tw, pw = t[k - n:k], p[k - n:k]
        if pw.min() > 0 and abs(drift_pct_per_min(tw, pw)) < criterion.drift_pct_per_min:
            return float(t[k - 1])
    raise AssertionError("the simulated lamp never settles within the timeout")


def test_the_host_calls_the_lamp_settled_when_the_true_warm_up_drift_falls_below_the_rate():
    dev = connect("sim?sample=empty&lamp_drift_pct=0&arc_jump_pct=0")
    try:
        rig, cfg = dev.simulated_rig, sim_lab_config()
        with LabLines(cfg, ["lamp_relay"], device=dev, outputs={"lamp_relay": False}) as lines:
            rig.advance(1.0)
            assert rig.lab.supply.factor(rig.now_us) == 0.0, "relay open: the lamp must be dark"
            lines.set("lamp_relay", True)
        t_on = rig.lab.supply.on_since_us / 1e6
        seen = []
        done = watch_warmup(dev, cfg.warmup, progress=seen.append, rate_hz=RATE_HZ)
        settled_at = done.t_s
        truth = true_settle_time_s(rig.lab.supply.factor, t_on, cfg.warmup)
        # the verdict is taken every second of samples; the ADC's offset, noise and the
        # reference amplifier's lag leave it within a few seconds of the truth's
        assert done.settled and abs(done.drift_pct_per_min) < cfg.warmup.drift_pct_per_min
        assert abs(settled_at - truth) <= 3.0, (settled_at, truth)
        unsettled = [p for p in seen if p.drift_pct_per_min is not None and not p.settled]
        assert unsettled and all(abs(p.drift_pct_per_min) >= cfg.warmup.drift_pct_per_min for p in unsettled)
        assert all(p.drift_pct_per_min is None for p in seen if p.elapsed_s < cfg.warmup.window_s)
        assert rig.lab.supply.ready(rig.now_us) and rig.inputs["lamp_ready"], "lamp-ready not reported to the board"
    finally:
        dev.close()


def test_a_wandering_lamp_is_settled_exactly_where_its_true_drift_rate_is_below_the_rate():
    # the simulator's lamp drifts as a sum of sinusoids (periods 90..1200 s); over a 10 s
    # window the slope is its derivative at the window's centre, known analytically
    lamp = Lamp(seed=4, drift_pct=2.0, jump_pct=0.0, flicker_pct=0.0)
    crit = WarmupCriterion(drift_pct_per_min=0.5, window_s=10.0, timeout_s=1200.0)
    monitor = WarmupMonitor(crit)
    agree = {"settled": 0, "unsettled": 0}
    for k in range(0, 12000):
        t = np.arange(k * 0.1, (k + 1) * 0.1, 0.1)[:1]
        v = monitor.add(t, [lamp.slow_factor(round(t[0] * 1e6))])
        if v.drift_pct_per_min is None:
            continue
        centre_us = (t[0] - crit.window_s / 2) * 1e6
        rate = 6000.0 * sum(a * w * 1e6 * np.cos(w * centre_us + ph) for a, w, ph in
                            zip(lamp._amp, lamp._omega, lamp._phase)) / lamp.slow_factor(round(centre_us))
        if abs(rate) > 1.1 * crit.drift_pct_per_min:
            assert not v.settled, (t[0], rate, v)
            agree["unsettled"] += 1
        elif abs(rate) < 0.9 * crit.drift_pct_per_min:
            assert v.settled, (t[0], rate, v)
            agree["settled"] += 1
    assert min(agree.values()) > 100, agree


def test_watch_warmup_gives_up_at_its_timeout_with_the_drift_it_saw():
    dev = connect("sim?sample=empty&seed=4")     # the default lamp: 2 % drift over minutes
    try:
        crit = WarmupCriterion(drift_pct_per_min=1e-4, window_s=10.0, timeout_s=30.0)
        with pytest.raises(LampNotSettled, match=r"not settled after 0.5 min: lamp warm-up .* drift [+-]\d"):
            watch_warmup(dev, crit)
        assert dev.read(0x2130, 2) == 0, "the shutter is left open after the watch"
    finally:
        dev.close()


def test_the_monitor_gives_no_verdict_before_a_window_is_full():
    m = WarmupMonitor(WarmupCriterion(0.1, 120.0, 600.0))
    v = m.add(np.arange(0, 119.0, 0.1), np.full(1190, 1000.0))
    assert v.drift_pct_per_min is None and not v.settled
    v = m.add(np.arange(119.0, 121.0, 0.1), np.full(20, 1000.0))
    assert v.settled and v.drift_pct_per_min == 0.0
