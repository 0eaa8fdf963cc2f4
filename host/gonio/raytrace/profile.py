"""A translation-invariant profile: what `gonio raytrace PROFILE.json` traces.

The profile is invariant along the sample's x axis and periodic along y with the period
`period_mm`; its cross-section lives in the (y, z) plane (DESIGN.md 3: z the front
normal, y up), points given as [y, z] in mm.  Elements:

    {"type": "mirror", "polyline": [[y, z], ...], "reflectance": r}
    {"type": "mirror", "arc": {"centre": [y, z], "radius": R, "from_deg": a0, "to_deg": a1},
     "reflectance_left": r1, "reflectance_right": r2}
    {"type": "interface", "polyline": [...], "n_left": 1.5, "n_right": 1.0}
    {"type": "prism", "polygon": [[y, z], ...], "n": 1.5}

"Left" is the left of the path from the first point to the last (an arc runs
counter-clockwise from from_deg to to_deg, angles from +y toward +z, so its left is the
inside of the circle).  A mirror's reflectance is angle-independent (metal); an interface
separates two clear media of the given indices; a prism is a closed polygon of index n in
air (an interface with n inside, whatever the polygon's winding).  Dielectrics must not
touch or nest: each segment knows its two media locally, no medium is tracked.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np

MIRROR, INTERFACE = 0, 1


class ProfileError(ValueError):
    """A profile file that cannot be traced; says which element and what was expected."""


@dataclasses.dataclass
class Profile:
    name: str
    period: float                  # mm, along y
    # straight segments: start (L, 2), vector to the end (L, 2), kind, per-side properties
    line_start: np.ndarray
    line_vec: np.ndarray
    line_kind: np.ndarray
    line_left: np.ndarray          # reflectance (mirror) or index (interface) on the left
    line_right: np.ndarray
    # arcs: centre (A, 2), radius, start angle, counter-clockwise span (rad), kind, sides
    arc_centre: np.ndarray
    arc_radius: np.ndarray
    arc_start: np.ndarray
    arc_span: np.ndarray
    arc_kind: np.ndarray
    arc_left: np.ndarray
    arc_right: np.ndarray
    z_top: float                   # rays start on z_top and leave through z_top or z_bottom
    z_bottom: float

    @property
    def n_lines(self) -> int:
        return len(self.line_kind)


def _number(where: str, value, *, low=None, high=None, positive=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProfileError(f"{where}: expected a finite number, got {value!r}")
    v = float(value)
    if positive and v <= 0:
        raise ProfileError(f"{where}: expected a number > 0, got {v:g}")
    if low is not None and v < low or high is not None and v > high:
        raise ProfileError(f"{where}: expected a number in [{low:g}, {high:g}], got {v:g}")
    return v


def _points(where: str, value, minimum: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) < minimum:
        raise ProfileError(f"{where}: expected a list of at least {minimum} points [y, z] (mm)")
    out = []
    for i, p in enumerate(value):
        if not isinstance(p, list) or len(p) != 2:
            raise ProfileError(f"{where}[{i}]: expected a point [y, z] (mm), got {p!r}")
        out.append([_number(f"{where}[{i}]", c) for c in p])
    return np.array(out, dtype=float)


def _sides(where: str, el: dict, kind: int) -> tuple[float, float]:
    if kind == MIRROR:
        if "reflectance" in el:
            r = _number(f"{where}.reflectance", el["reflectance"], low=0.0, high=1.0)
            return r, r
        if "reflectance_left" in el and "reflectance_right" in el:
            return (_number(f"{where}.reflectance_left", el["reflectance_left"], low=0.0, high=1.0),
                    _number(f"{where}.reflectance_right", el["reflectance_right"], low=0.0, high=1.0))
        raise ProfileError(f"{where}: a mirror needs 'reflectance' (0..1) or both 'reflectance_left' and "
                           f"'reflectance_right'")
    if "n_left" not in el or "n_right" not in el:
        raise ProfileError(f"{where}: an interface needs 'n_left' and 'n_right' (refractive indices >= 1)")
    return (_number(f"{where}.n_left", el["n_left"], low=1.0, high=10.0),
            _number(f"{where}.n_right", el["n_right"], low=1.0, high=10.0))


def profile_from_dict(data: dict, source: str = "profile") -> Profile:
    if not isinstance(data, dict):
        raise ProfileError(f"{source}: expected a JSON object with 'period_mm' and 'elements'")
    if "period_mm" not in data:
        raise ProfileError(f"{source}: no 'period_mm' (the profile's period along y, mm)")
    period = _number(f"{source}: period_mm", data["period_mm"], positive=True)
    elements = data.get("elements")
    if not isinstance(elements, list) or not elements:
        raise ProfileError(f"{source}: expected 'elements', a non-empty list of mirrors, interfaces and prisms")
    lines, arcs = [], []          # (start, vec, kind, left, right), (centre, r, a0, span, kind, left, right)
    for i, el in enumerate(elements):
        where = f"{source}: elements[{i}]"
        if not isinstance(el, dict) or el.get("type") not in ("mirror", "interface", "prism"):
            raise ProfileError(f"{where}: expected an object with type 'mirror', 'interface' or 'prism'")
        if el["type"] == "prism":
            poly = _points(f"{where}.polygon", el.get("polygon"), 3)
            n = _number(f"{where}.n", el.get("n"), low=1.0, high=10.0)
            area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
            if abs(area) < 1e-12:
                raise ProfileError(f"{where}.polygon: the polygon encloses no area")
            ccw = area > 0             # counter-clockwise: the inside is on the left of every edge
            closed = np.vstack([poly, poly[:1]])
            for a, b in zip(closed[:-1], closed[1:]):
                lines.append((a, b - a, INTERFACE, n if ccw else 1.0, 1.0 if ccw else n))
            continue
        kind = MIRROR if el["type"] == "mirror" else INTERFACE
        left, right = _sides(where, el, kind)
        if ("polyline" in el) == ("arc" in el):
            raise ProfileError(f"{where}: expected exactly one of 'polyline' or 'arc'")
        if "polyline" in el:
            pts = _points(f"{where}.polyline", el["polyline"], 2)
            for a, b in zip(pts[:-1], pts[1:]):
                if np.hypot(*(b - a)) < 1e-12:
                    raise ProfileError(f"{where}.polyline: two consecutive points coincide")
                lines.append((a, b - a, kind, left, right))
        else:
            arc = el["arc"]
            if not isinstance(arc, dict):
                raise ProfileError(f"{where}.arc: expected {{'centre': [y, z], 'radius': R, 'from_deg': a0, "
                                   f"'to_deg': a1}}")
            c = _points(f"{where}.arc.centre", [arc.get("centre")], 1)[0]
            r = _number(f"{where}.arc.radius", arc.get("radius"), positive=True)
            a0 = _number(f"{where}.arc.from_deg", arc.get("from_deg"))
            a1 = _number(f"{where}.arc.to_deg", arc.get("to_deg"))
            span = a1 - a0
            if not 0 < span <= 360:
                raise ProfileError(f"{where}.arc: expected from_deg < to_deg <= from_deg + 360 (counter-clockwise), "
                                   f"got {a0:g} .. {a1:g}")
            arcs.append((c, r, math.radians(a0), math.radians(span), kind, left, right))
    zs = [p[1] for a, v, *_ in lines for p in (a, a + v)] + [c[1] + s * r for c, r, *_ in arcs for s in (-1, 1)]
    margin = 1e-3 * period
    ln = list(zip(*lines)) if lines else [np.zeros((0, 2))] * 2 + [[]] * 3
    ar = list(zip(*arcs)) if arcs else [np.zeros((0, 2))] + [[]] * 6
    return Profile(name=str(data.get("name", source)), period=period,
                   line_start=np.array(ln[0], float).reshape(-1, 2), line_vec=np.array(ln[1], float).reshape(-1, 2),
                   line_kind=np.array(ln[2], int), line_left=np.array(ln[3], float),
                   line_right=np.array(ln[4], float),
                   arc_centre=np.array(ar[0], float).reshape(-1, 2), arc_radius=np.array(ar[1], float),
                   arc_start=np.array(ar[2], float), arc_span=np.array(ar[3], float), arc_kind=np.array(ar[4], int),
                   arc_left=np.array(ar[5], float), arc_right=np.array(ar[6], float),
                   z_top=max(zs) + margin, z_bottom=min(zs) - margin)


def read_json(path) -> dict:
    """The JSON object of a profile or cell file, or a ProfileError naming the file."""
    path = pathlib.Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProfileError(f"{path}: cannot read the profile (expected a JSON object): {exc}") from exc
    return data


def read_profile(path) -> Profile:
    return profile_from_dict(read_json(path), str(path))
