"""Plans: what to measure, as data.

A Sweep moves one axis at constant velocity between two angles while sampling, with
the other axes standing at given angles, a gain mode and the shutter state.  A Plan is
a list of sweeps plus the incidences they belong to.  Its rig time is estimated from
the axes' kinematics the way the executor and the firmware move (docs/protocol.md
"Sweeps"): the axes that stand still and the swept one, to its run-up point before
the start (gonio.driver.kinematics), are positioned at once (profile moves,
gonio.driver.axes.move_together); then the swept axis crosses the window at v and runs
out as far beyond the end.

A plan is saved as JSON (format gonio-plan/1: `gonio plan -o`, Plan.save) and read back
strictly (Plan.load): a malformed file is refused naming the file, the sweep and what is
wrong, before any rig sees it.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

FORMAT = "gonio-plan/1"
WRITTEN_BY = "a plan is the JSON that `gonio plan ... -o plan.json` writes"
KINDS = ("measure", "dark", "reference", "calibration")
SDO_OVERHEAD_S = 0.004     # a sweep's set-up: about fifteen SDO round trips of ~0.26 ms
MOVE_OVERHEAD_S = 0.0015   # a positioning move's handshake (per axis; the handshakes are SDOs, one after another)


class PlanError(ValueError):
    """A plan that is malformed (refused by Plan.from_json naming the file and the sweep) or
    that the rig cannot run (outside an axis's limits, faster than it can go: validate)."""


@dataclasses.dataclass(frozen=True)
class Sweep:
    axis: int                          # 1..4; detector sweeps use 4 (elevation) or 3 (azimuth)
    start_deg: float
    end_deg: float
    velocity_deg_s: float
    rate_hz: int = 2000
    kind: str = "measure"
    fixed_deg: tuple[tuple[int, float], ...] = ()  # (axis, angle) of the axes that stand still
    gain_stage: int | None = None      # None: auto-ranging
    shutter_open: bool = True
    incidence: int | None = None       # index into Plan.incidences
    tag: str = ""                      # what made it: "prescan", "fine", "dark@stage3", ...

    def __post_init__(self):
        if self.axis not in (1, 2, 3, 4):
            raise ValueError(f"sweep axis {self.axis}: expected 1..4")
        if self.start_deg == self.end_deg:
            raise ValueError(f"sweep of axis {self.axis} from {self.start_deg} to itself")
        if not self.velocity_deg_s > 0:
            raise ValueError(f"sweep velocity {self.velocity_deg_s} deg/s: expected > 0")
        if not 1 <= self.rate_hz <= 8000:
            raise ValueError(f"sample rate {self.rate_hz} Hz: expected 1..8000")
        if self.kind not in KINDS:
            raise ValueError(f"sweep kind {self.kind!r}: expected one of {KINDS}")
        if self.gain_stage is not None and not 0 <= self.gain_stage <= 7:
            raise ValueError(f"gain stage {self.gain_stage}: expected 0..7 or None (auto)")
        if any(a == self.axis for a, _ in self.fixed_deg):
            raise ValueError(f"axis {self.axis} is both swept and fixed")

    @property
    def fixed(self) -> dict[int, float]:
        return dict(self.fixed_deg)

    @property
    def samples(self) -> int:
        return int(abs(self.end_deg - self.start_deg) / self.velocity_deg_s * self.rate_hz)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["fixed_deg"] = [list(p) for p in self.fixed_deg]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Sweep":
        d = dict(d)
        d["fixed_deg"] = tuple((int(a), float(v)) for a, v in d.get("fixed_deg", ()))
        return cls(**d)


@dataclasses.dataclass
class Plan:
    sweeps: list[Sweep]
    incidences: list[tuple[float, float]] = dataclasses.field(default_factory=list)  # (theta_in, phi_in) deg
    strategy: str = ""
    parameters: dict = dataclasses.field(default_factory=dict)

    def __add__(self, other: "Plan") -> "Plan":
        return Plan(self.sweeps + other.sweeps, self.incidences or other.incidences, self.strategy, self.parameters)

    def to_json(self) -> str:
        return json.dumps({"format": FORMAT, "strategy": self.strategy, "parameters": self.parameters,
                           "incidences": [list(i) for i in self.incidences],
                           "sweeps": [s.to_dict() for s in self.sweeps]}, indent=1)

    @classmethod
    def from_json(cls, text: str, source: str = "plan") -> "Plan":
        """A plan from its JSON, checked as data: a malformed one is refused (PlanError)
        naming `source` (the file), the sweep and what is wrong.  Whether the rig can run
        it is checked on the rig (validate)."""
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise PlanError(f"{source}: not JSON ({e}); {WRITTEN_BY}") from e
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            fmt = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise PlanError(f"{source}: format {fmt!r}, expected {FORMAT!r} (gonio plan -o plan.json)")
        incs = d.get("incidences")
        if not isinstance(incs, list) or not incs or not all(
                isinstance(i, list) and len(i) == 2 and all(isinstance(v, (int, float)) for v in i) for i in incs):
            raise PlanError(f"{source}: 'incidences' is {incs!r}; expected a list of [theta_in, phi_in] "
                            f"pairs in degrees")
        sweeps = d.get("sweeps")
        if not isinstance(sweeps, list) or not sweeps:
            raise PlanError(f"{source}: 'sweeps' is {sweeps!r}; expected a list of sweeps")
        return cls([_sweep_from_json(sd, i, source) for i, sd in enumerate(sweeps)],
                   [(float(t), float(p)) for t, p in incs], str(d.get("strategy", "")), d.get("parameters") or {})

    def save(self, path) -> None:
        """The plan as JSON at `path`, replaced atomically (storage/safe_write.py)."""
        from ..storage.safe_write import write_text
        write_text(path, self.to_json())

    @classmethod
    def load(cls, path) -> "Plan":
        """A saved plan (Plan.save, gonio plan -o), checked as from_json checks it."""
        try:
            text = Path(path).read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise PlanError(f"{path}: cannot read it as a text file ({e}); {WRITTEN_BY}") from e
        return cls.from_json(text, str(path))

    def describe(self, kinematics=None) -> str:
        lines = [f"plan '{self.strategy}': {len(self.sweeps)} sweeps, {sum(s.samples for s in self.sweeps)} samples, "
                 f"incidences {self.incidences}"]
        if kinematics:
            c = estimate_cost(self, kinematics)
            lines.append(f"rig time {c.total_s:.1f} s ({c.acquiring_s:.1f} s acquiring, {c.moving_s:.1f} s moving)")
        lines.append(" #  kind        axis   from      to    deg/s    Hz  gain  fixed")
        for i, s in enumerate(self.sweeps):
            fixed = " ".join(f"{a}:{v:.3f}" for a, v in s.fixed_deg)
            lines.append(f"{i:3d} {s.kind:<10} {s.axis:>3} {s.start_deg:8.3f} {s.end_deg:8.3f} {s.velocity_deg_s:7.2f} "
                         f"{s.rate_hz:5d}  {'auto' if s.gain_stage is None else s.gain_stage:>4}  {fixed} {s.tag}")
        return "\n".join(lines)


_SWEEP_FIELDS = frozenset(f.name for f in dataclasses.fields(Sweep))
_REQUIRED_SWEEP_FIELDS = frozenset(f.name for f in dataclasses.fields(Sweep)
                                  if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)


def _sweep_from_json(sd, i: int, source: str) -> Sweep:
    """Sweep i of a plan's JSON; PlanError naming the source, the sweep and what is wrong."""
    if not isinstance(sd, dict):
        raise PlanError(f"{source}: sweep {i} is {sd!r}, not an object")
    unknown, missing = sorted(set(sd) - _SWEEP_FIELDS), sorted(_REQUIRED_SWEEP_FIELDS - set(sd))
    if unknown or missing:
        raise PlanError(f"{source}: sweep {i} " + "; ".join(
            ([f"has unknown fields {unknown}"] if unknown else []) + ([f"lacks {missing}"] if missing else [])))
    try:
        return Sweep.from_dict(sd)
    except (TypeError, ValueError) as e:
        raise PlanError(f"{source}: sweep {i}: {e}") from e


def validate(plan: Plan, kinematics: dict) -> None:
    """Refuses, before anything moves, a plan with a sweep or position the rig cannot do."""
    for i, s in enumerate(plan.sweeps):
        for axis, deg in s.fixed_deg:
            lim = kinematics[axis].limits_deg
            if lim and not lim[0] <= deg <= lim[1]:
                raise PlanError(f"sweep {i} ({s.tag or s.kind}): axis {axis} at {deg:.3f} deg is outside its "
                                f"limits {lim[0]:.1f}..{lim[1]:.1f} deg")
        k = kinematics[s.axis]
        if s.velocity_deg_s > k.max_velocity_deg_s:
            raise PlanError(f"sweep {i} ({s.tag or s.kind}): {s.velocity_deg_s} deg/s is faster than axis {s.axis} "
                            f"goes ({k.max_velocity_deg_s:.1f} deg/s)")
        if k.limits_deg:
            sign = 1.0 if s.end_deg > s.start_deg else -1.0
            r = k.run_up_deg(s.velocity_deg_s)
            lo, hi = sorted((s.start_deg - sign * r, s.end_deg + sign * r))
            if lo < k.limits_deg[0] or hi > k.limits_deg[1]:
                raise PlanError(f"sweep {i} ({s.tag or s.kind}): axis {s.axis} from {s.start_deg:.3f} to "
                                f"{s.end_deg:.3f} deg needs {lo:.3f}..{hi:.3f} deg with its run-up and run-out, "
                                f"outside the limits {k.limits_deg[0]:.1f}..{k.limits_deg[1]:.1f} deg")


@dataclasses.dataclass
class Cost:
    total_s: float
    acquiring_s: float
    moving_s: float
    per_sweep_s: list[float]


def estimate_cost(plan: Plan, kinematics: dict, start_deg: dict[int, float] | None = None) -> Cost:
    """Rig time of a plan; kinematics maps axis -> driver.kinematics.Kinematics."""
    pos = dict(start_deg or {})
    total = acquiring = moving = 0.0
    per = []
    for s in plan.sweeps:
        k = kinematics[s.axis]
        v = min(s.velocity_deg_s, k.max_velocity_deg_s)
        sign = 1.0 if s.end_deg > s.start_deg else -1.0
        r = k.run_up_deg(v)
        pre, post = s.start_deg - sign * r, s.end_deg + sign * r
        # the standing axes and the swept one (to its run-up point) move at once, each at
        # its profile velocity: the positioning takes as long as the longest move
        moves = []
        for axis, deg in (*s.fixed_deg, (s.axis, pre)):
            if axis in pos and pos[axis] != deg:
                kin = kinematics[axis]
                moves.append(kin.move_time_s(deg - pos[axis], kin.profile_velocity_deg_s or None))
            pos[axis] = deg
        dt = max(moves, default=0.0) + MOVE_OVERHEAD_S * len(moves)
        t = SDO_OVERHEAD_S + dt
        moving += dt
        span = abs(post - pre)
        # the sweep's own move brakes with the acceleration, as the firmware does
        sweep_t = dataclasses.replace(k, deceleration_deg_s2=k.acceleration_deg_s2).move_time_s(span, v)
        t += sweep_t
        acquiring += abs(s.end_deg - s.start_deg) / v
        moving += sweep_t - abs(s.end_deg - s.start_deg) / v
        pos[s.axis] = post
        per.append(t)
        total += t
    return Cost(total, acquiring, moving, per)
