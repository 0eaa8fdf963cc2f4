"""The optical current at any motor position, fast enough for 2000 conversions a second.

Evaluating the instrument average (instrument.py) costs about a millisecond per
direction, forty times the budget of one conversion.  But a measurement moves one axis
at a time (sweeps, moves, or none while the rig stands still), so the current is a
function of one motor position along a line of the other three.  This module tabulates
it per line on grids aligned to absolute motor positions, in chunks filled by one
vectorised evaluation when first needed, and interpolates with Catmull-Rom cubics:

  smooth parts     every 128 increments (0.16 deg on the 800/deg axes), 64 per chunk;
  singular parts   every 8 increments (0.01 deg), 1024 per chunk; a chunk with no delta,
                   ring or band within reach is stored as empty.

The smooth part varies on scales of degrees (its narrowest feature, the polymer's lobe,
is 3 deg wide), the singular part on the beam kernel's 0.1-0.2 deg edges, so the cubic
interpolation errors are ~1e-6 and ~3e-5 of the local value (measured by
tests/sim_physics/test_optics_tables.py).  Because the grids are aligned to motor positions,
a value depends only on the position and the line's orientation, not on the order in
which the rig got there.  When two axes move at once the current is evaluated directly
(slow: ~1 ms per conversion; the firmware's sweeps and the host's plans never do this
while acquiring).  A lamp state (arc jump) has its own tables.
"""
from __future__ import annotations

import collections

import numpy as np

from . import instrument
from .beam import Beam
from .geometry import RigGeometry
from .shadow import unblocked_fraction

SMOOTH_STEP, SMOOTH_CHUNK = 128, 64
SINGULAR_STEP, SINGULAR_CHUNK = 8, 1024
MAX_LINES = 48
DEFAULT_AXIS = 3          # the elevation, along which sweeps run


def evaluate(sample, geometry: RigGeometry, beam: Beam, steps, parts: str = "all", shadow: bool = True) -> np.ndarray:
    """I / Sigma (1/sr) at motor positions steps (J, 4); parts: 'all', 'smooth' or
    'singular'; with the detector head's shadow on the beam unless shadow=False."""
    steps = np.atleast_2d(np.asarray(steps, dtype=np.int64))
    f = geometry.frames(steps)
    x_in, d, eb, ab = f["x_in"], f["d"], f["beam_basis"], f["aperture_basis"]
    out = np.zeros(len(steps))
    if parts in ("all", "smooth") and sample.has_smooth:
        out += instrument.smooth_signal(sample, x_in, d, beam, eb, ab)
    if parts in ("all", "singular"):
        # group the points by incidence: along detector lines there is one
        keys = steps[:, :2]
        if np.all(keys == keys[0]):
            groups = [np.arange(len(steps))]
        else:
            _, inv = np.unique(keys, axis=0, return_inverse=True)
            groups = [np.flatnonzero(inv.ravel() == g) for g in range(inv.max() + 1)]
        for sel in groups:
            j = sel[0]
            out[sel] += instrument.singular_signal(sample, x_in[j], d[sel], beam, eb[j])
    if shadow:
        out *= unblocked_fraction(f["d_lab"], beam)
    return out


def _catmull_rom(f, k: int, t: float) -> float:
    a, b, c, d = f[k], f[k + 1], f[k + 2], f[k + 3]
    return b + 0.5 * t * (c - a + t * (2.0 * a - 5.0 * b + 4.0 * c - d + t * (3.0 * (b - c) + d - a)))


class _Line:
    __slots__ = ("axis", "fixed", "smooth", "singular")

    def __init__(self, axis: int, fixed: tuple):
        self.axis, self.fixed = axis, fixed
        self.smooth: dict[int, list] = {}
        self.singular: dict[int, list | None] = {}


class Optics:
    """Tabulated optical current (amperes at the nominal lamp power, shutter open)."""

    def __init__(self, sample, geometry: RigGeometry, beam: Beam, current_scale_a: float):
        self.sample, self.geometry = sample, geometry
        self.scale = float(current_scale_a)           # I = scale * (I / Sigma)
        self.beam = beam
        self._lines: collections.OrderedDict = collections.OrderedDict()
        self._line: _Line | None = None
        self._prev: tuple | None = None
        self.chunks_built = 0
        self.direct_evaluations = 0

    def set_beam(self, beam: Beam) -> None:
        """A new lamp state: the tables of the old one no longer apply."""
        self.beam = beam
        self._lines.clear()
        self._line = None

    # -- table building -----------------------------------------------------------------------
    def _fill(self, line: _Line, chunk: int, step: int, size: int, parts: str) -> list:
        first = chunk * size - 1
        pos = (np.arange(size + 3) + first) * step
        steps = np.empty((len(pos), 4), dtype=np.int64)
        a = line.axis
        others = [i for i in range(4) if i != a]
        for i, v in zip(others, line.fixed):
            steps[:, i] = v
        steps[:, a] = pos
        vals = evaluate(self.sample, self.geometry, self.beam, steps, parts) * self.scale
        self.chunks_built += 1
        return vals.tolist()

    def _line_for(self, steps: tuple) -> _Line | None:
        prev = self._prev
        moved = [i for i in range(4) if prev is not None and steps[i] != prev[i]]
        if len(moved) > 1:
            return None
        if moved:
            axis = moved[0]
        elif self._line is not None:
            axis = self._line.axis
        else:
            axis = DEFAULT_AXIS
        fixed = steps[:axis] + steps[axis + 1:]
        key = (axis, fixed)
        line = self._lines.get(key)
        if line is None:
            line = _Line(axis, fixed)
            self._lines[key] = line
            if len(self._lines) > MAX_LINES:
                self._lines.popitem(last=False)
        else:
            self._lines.move_to_end(key)
        return line

    # -- the fast path ----------------------------------------------------------------------------
    def current(self, steps: tuple) -> float:
        """Optical current in amperes at the motor positions `steps` (4 ints)."""
        line = self._line
        if line is None or (steps[:line.axis] + steps[line.axis + 1:]) != line.fixed:
            line = self._line_for(steps)
            self._line = line
            if line is None:                       # two axes moving: no table applies
                self._prev = steps
                self.direct_evaluations += 1
                return max(0.0, float(evaluate(self.sample, self.geometry, self.beam, [steps])[0]) * self.scale)
        self._prev = steps
        p = steps[line.axis]
        n, r = divmod(p, SMOOTH_STEP)
        c, k = divmod(n, SMOOTH_CHUNK)
        f = line.smooth.get(c)
        if f is None:
            f = line.smooth[c] = self._fill(line, c, SMOOTH_STEP, SMOOTH_CHUNK, "smooth")
        value = _catmull_rom(f, k, r / SMOOTH_STEP)
        n, r = divmod(p, SINGULAR_STEP)
        c, k = divmod(n, SINGULAR_CHUNK)
        g = line.singular.get(c, 0)
        if g == 0:
            g = self._fill(line, c, SINGULAR_STEP, SINGULAR_CHUNK, "singular")
            if not any(g):
                g = None
            line.singular[c] = g
        if g is not None:
            value += _catmull_rom(g, k, r / SINGULAR_STEP)
        return value if value > 0.0 else 0.0
