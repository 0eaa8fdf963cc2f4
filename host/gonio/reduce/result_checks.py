"""What a result says about itself, beside its numbers (docs/reliability.md): a run that
did not finish, incidences planned but not measured, a hemisphere measured over too small
a part, a tau_dh or rho_dh that no sample can have.  `gonio reduce` and `gonio integrate`
print these as warnings and list them in --json; none of them stops the command, since
what was measured is still worth reducing -- but nobody should read a number from an
unfinished run without being told.

The run's completeness comes from its raw file (storage/raw.py): `plan` holds the plan as
planned until the run ends, when it is replaced by the plan as executed and plan_status
becomes "executed"; any other status ("planned", "interrupted") is a run that stopped.  The reduction stores the
warnings in the reduced file's metadata ("incomplete"), so a reduced file says it too.
"""
from __future__ import annotations

from collections import Counter

from ..brtf import IncidenceBRTF, TauBudget
from ..storage.raw import RawRun

# A finished run covers 0.96 (a 30-deg uniform grid) to 0.9995 of each hemisphere's
# projected solid angle (docs/benchmarks.md); below this much, tau_dh is mostly the
# estimate of the band not measured, not a measurement.
LOW_COVERAGE = 0.9
# tau_dh, rho_dh or their sum above 1 by more than this many sigma is no sample's (energy
# conservation, REFERENCE.md 1 [2.60]); a perfect diffuser's tau_dh = 1 stays inside.
NON_PHYSICAL_SIGMAS = 3.0


def _describe_event(event: dict) -> str:
    """An event of the raw file in words: its error, emergency or warning."""
    for key in ("stopped", "error", "fault", "emcy", "warning"):
        if key in event:
            return f"{key}: {event[key]}"
    return ", ".join(f"{k} {v}" for k, v in event.items())


def run_completeness(run: RawRun) -> list[str]:
    """Warnings about a raw run that did not finish: its plan status and last event, the
    incidences planned but not measured, the last one measured if it was cut short.
    Empty for a finished run (and for a file that records no plan status)."""
    status = run.attr("plan_status")
    if status in (None, "executed"):
        return []
    plan = run.attr("plan") or {}
    planned = plan.get("incidences") or []
    faces = run.attr("incidence_faces") or ["front"] * len(planned)
    want = Counter(s.get("incidence") for s in plan.get("sweeps", []) if s.get("kind", "measure") == "measure")
    have = {int(g.split("_")[1]): len(run.sweeps(g)) for g in run.incidences()}
    have = {k: n for k, n in have.items() if n}

    def name(k: int) -> str:
        group = f"incidence_{k:02d}"
        if group in run.f:           # as measured (an incidence chosen during the run is in no plan)
            a = run.f[group].attrs
            face, theta, phi = a.get("face", "front"), a.get("theta_in_deg"), a.get("phi_in_deg")
        elif k < len(planned):
            face, (theta, phi) = (faces[k] if k < len(faces) else "front"), planned[k]
        else:
            return f"incidence {k}"
        return f"incidence {k} ({face} face, theta_in {float(theta):g} deg, phi_in {float(phi):g} deg)"

    events = run.attr("events") or []
    last = f"; the last event: {_describe_event(events[-1])}" if events else ""
    out = [f"the run did not finish (plan_status {status!r}: the raw file holds the plan as planned, not as "
           f"executed){last}"]
    missing = [k for k in range(len(planned)) if k not in have]
    if missing:
        out.append(f"{len(missing)} of the {len(planned)} planned incidences were not measured: "
                   + "; ".join(name(k) for k in missing))
    if have:
        k = max(have)
        if have[k] < want.get(k, 0):
            out.append(f"{name(k)} stopped after {have[k]} of its {want[k]} planned sweeps")
        else:
            out.append(f"{name(k)} was the last measured: its {have[k]} sweeps may lack what the run would have "
                       f"added after them (a strategy's later passes, the peak block)")
    if any("incidence_choice" in e for e in events):
        out.append("incidences chosen as the run went (--theta-in auto): those it would have added are not known")
    return out


def _too_high(value: float, sigma: float) -> bool:
    return value - 1.0 > NON_PHYSICAL_SIGMAS * sigma


def incidence_warnings(inc: IncidenceBRTF) -> list[str]:
    """Warnings about one incidence's hemispherical values: a coverage below LOW_COVERAGE,
    tau_dh, rho_dh or tau_dh + rho_dh above 1 beyond NON_PHYSICAL_SIGMAS sigma."""
    where = f"{inc.face + ' face, ' if inc.face != 'front' else ''}theta_in {inc.theta_in_deg:g} deg"
    out = []
    for name, b in (("tau_dh", inc.tau), ("rho_dh", inc.rho)):
        if b is None:
            continue
        if b.coverage < LOW_COVERAGE:
            out.append(f"{where}: {name} from {100 * b.coverage:.0f} % of the hemisphere (below "
                       f"{100 * LOW_COVERAGE:.0f} %): the rest is estimated, not measured "
                       f"({name} = {b.value:.5f} +- {b.sigma:.5f})")
        if _too_high(b.value, b.sigma):
            out.append(f"{where}: {name} = {b.value:.6g} +- {b.sigma:.3g} is non-physical (above 1 by "
                       f"{(b.value - 1) / b.sigma if b.sigma > 0 else float('inf'):.1f} sigma): no sample gives "
                       f"out more light than falls on it")
    if inc.tau is not None and inc.rho is not None and not (_too_high(inc.tau.value, inc.tau.sigma)
                                                            or _too_high(inc.rho.value, inc.rho.sigma)):
        total, sigma = inc.tau.value + inc.rho.value, inc.tau.sigma + inc.rho.sigma   # sigmas added: correlated
        if _too_high(total, sigma):
            out.append(f"{where}: tau_dh + rho_dh = {total:.6g} +- {sigma:.3g} is non-physical (above 1 by "
                       f"{(total - 1) / sigma if sigma > 0 else float('inf'):.1f} sigma): energy is not conserved")
    return out


def non_physical(b: TauBudget | None) -> bool:
    """Whether a hemispherical value is above 1 beyond NON_PHYSICAL_SIGMAS sigma."""
    return b is not None and _too_high(b.value, b.sigma)
