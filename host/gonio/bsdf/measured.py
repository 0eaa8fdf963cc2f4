"""A sample's BSDF made from its reduced measurement alone (no fitted model): what the
data-driven Klems (bsdf/klems.py) and tensor-tree exports are written from.

    bsdf = MeasuredBSDF.from_run(run)                 # run: gonio.brtf.ReducedRun
    bsdf.components            # {"Transmission Front": "measured", "Transmission Back":
                               #  "reciprocity from Transmission Front", ...}
    bsdf.hemispherical(c, theta_in_deg, phi_in_deg)  -> (value, sigma)
    bsdf.flux_points(c, theta_in_deg, phi_in_deg)    -> FluxPoints (x_out, flux, cell_sr, deltas)
    bsdf.brtf(c, theta_in_deg, phi_in_deg, x_out)    -> (M,) 1/sr

Components carry WINDOW's names; "Front" is the face measured as "front"
(IncidenceBRTF.face).  Every direction is in the *lit face's* sample frame (gonio
convention, DESIGN.md 3): z the lit face's outward normal, x_in toward the source
(z > 0), transmission leaving at z < 0, reflection at z > 0; the back face's frame is
the front frame turned 180 deg about y, (x, y, z)_back = (-x, y, -z)_front.  The XML
writers map to WINDOW / Radiance frames with export/klems_basis.py's component maps.

At a measured incidence (one per IncidenceBRTF holding that hemisphere's TauBudget):

* Each merged reduced point carries a flux, BRTF x cos(alpha) x its Voronoi cell
  clipped to the measured region (gonio.sphere), scaled so that the measured region
  sums to TauBudget.value - missing_estimate; the missing-band estimate goes to cells
  of a 1-deg grid outside the measured region, each weighted by the BRTF of its
  nearest measured point (the band model M0 of sphere/missing_band.py: the BRTF held
  beyond the edge).  So flux.sum() + delta fluxes == TauBudget.value.
* A delta is a peak as narrow as the instrument's kernel at the forward direction
  (straight-through -x_in in transmission, the mirror direction in reflection): within
  DELTA_CONE_DEG of it, the flux above the background (the median BRTF of the ring
  DELTA_CONE_DEG..2 DELTA_CONE_DEG) when the peak stands PEAK_CONTRAST times above that
  background and the excess's rms radius about its centroid is below DELTA_MAX_RMS_DEG
  (the beam kernel is ~0.5 deg; a diffusing lobe 3 deg wide is not a delta).  It
  becomes one direction (the centroid) with its whole flux; its points keep the
  background.  A honeycomb's ring and a lamella's bands stay as points.

Between measured incidences (the rule, docs/exports.md "Data-driven Klems"):

* the hemispherical value from gonio.bsdf.theta_in.interpolate_theta_in over the
  measured incidences of the same phi_in (even in theta_in at normal incidence,
  PCHIP, its interpolation error in the sigma);
* the distribution a blend of the two neighbouring measured incidences in theta_in,
  each moved so that its forward peak lands where the target incidence puts it --
  turned about z by the difference in phi_in, then about the axis normal to the
  plane of incidence by the difference in theta_in (transmission: x_in onto the
  target's x_in, so -x_in onto -x_in'; reflection: the other way, so the mirror
  direction onto the target's) -- the BRTF carried with the directions, weighted
  linearly in theta_in, then scaled to the interpolated hemispherical value; a moved
  point that crosses the horizon is dropped before the scaling.  Beyond the last
  measured incidence (and below the first when 0 was not measured) the nearest one's
  distribution, moved the same way.
* the move, per pair of neighbouring measured incidences: that turn (Move "turn": a
  lobe that turns with the beam), or the polar warp (Move "warp": each direction keeps
  its azimuth about the normal, relative to the plane of incidence, and its polar angle
  about the normal is mapped piecewise linearly, [0, a] -> [0, b] and [a, 90] -> [b, 90]
  with a, b the two incidences' theta_in, so the forward direction lands on the
  target's and a ring about the normal -- a honeycomb's -- stays a ring, at the right
  polar angle; each point keeps its flux, its cell's solid angle mapped; from normal
  incidence what lies on the pole goes round the ring at b).  Which one: each of the
  two moved onto the other's incidence (not onto normal incidence, where the warp is
  the turn) with either move, its share of flux in the wrong cells of a 5-deg grid
  (misplaced_share) summed; the warp where it is lower, else the turn; the turn with
  one measured incidence.  MeasuredBSDF.moves and the notes record the choice and the
  figures; move="turn" or "warp" forces one.
* phi_in: with one phi_in measured the sample is taken as isotropic (the summary and
  the file say so) and the distribution is turned by phi_i - phi_measured; with
  several, the same blend between the two nearest in phi_in (periodic, linear
  weights), normal incidence belonging to every phi_in.

Components without their own data: "Transmission Back" from reciprocity of
"Transmission Front", f_Tb(x_in_b, x_out_b) = f_Tf(F x_out_b, F x_in_b) with F the
back-to-front frame map (a straight-through delta keeps its weight: Tb's at
(theta, phi) is Tf's at (theta, -phi)); "Reflection Back" is absent unless
assume_symmetric, which takes the back face for the front face (each in its own frame).
"""
from __future__ import annotations

import dataclasses
import functools

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ..brtf import IncidenceBRTF, ReducedRun
from ..geometry.directions import REFLECTION, TRANSMISSION, unit_vectors_from_angles_deg
from ..sphere.directions import from_hemisphere_frame, to_hemisphere_frame
from ..sphere.hemisphere import EmptyHemisphereError, prepare_hemisphere
from ..sphere.integrate import integrate_incidence
from ..sphere.interpolate import interpolate
from ..sphere.locate import locate_directions
from ..sphere.voronoi import voronoi_solid_angles_sr
from .disk_square import disk_to_square, square_to_disk
from .theta_in import interpolate_theta_in

COMPONENTS = ("Transmission Front", "Reflection Front", "Transmission Back", "Reflection Back")

DELTA_CONE_DEG = 2.0        # a delta's flux is collected within this angle of the forward direction
DELTA_MAX_RMS_DEG = 1.0     # ... if its excess is this narrow (rms radius about its centroid)
PEAK_CONTRAST = 20.0        # ... and its peak this many times the background around it
DELTA_MIN_SHARE = 1e-3      # ... and it carries at least this share of the hemisphere's flux
MISSING_GRID_DEG = 1.0      # cells of the unmeasured region that receive the missing-band estimate
LOOKUP_GRID = 512           # squares per side of a measured incidence's lookup grid (brtf_lookup)
GAP_GRID_DEG = 1.0          # cells of the horizon wedge a move uncovers (2 deg: patches 3-8 % off a 0.5-deg grid)
RECIPROCITY_GRID_DEG = 2.0  # outgoing cells of a component obtained by reciprocity
NO_FLUX = 1e-9              # a hemispherical value this small is no light at all
MOVES = ("auto", "turn", "warp")   # MeasuredBSDF(move=): chosen per interval by the data, or forced
_SAME_DEG = 1e-6
_NORMAL_DEG = 1e-6

# back-face frame <-> front-face frame (the map is its own inverse)
BACK_TO_FRONT = np.array([-1.0, 1.0, -1.0])


@dataclasses.dataclass
class FluxPoints:
    """The distribution of one incidence as fluxes: x_out (N, 3) unit vectors in the lit
    face's frame, flux (N,) fractions of the incident flux, cell_sr (N,) each point's
    solid angle, deltas [(direction (3,), flux)]; total() is the hemispherical value."""

    x_out: np.ndarray
    flux: np.ndarray
    cell_sr: np.ndarray
    deltas: list

    def total(self) -> float:
        return float(self.flux.sum() + sum(f for _, f in self.deltas))


def split_component(component: str) -> tuple[str, str]:
    """(side, face) of a WINDOW component name: ("transmission", "front") etc."""
    if component not in COMPONENTS:
        raise ValueError(f"unknown component {component!r}; expected one of {', '.join(COMPONENTS)}")
    kind, face = component.split()
    return (TRANSMISSION if kind == "Transmission" else REFLECTION), face.lower()


def forward_local(x_in: np.ndarray) -> np.ndarray:
    """The forward direction (straight-through in transmission, mirror in reflection) in
    the hemisphere frame of sphere/directions.py: the same vector for both sides."""
    return np.array([-x_in[0], -x_in[1], x_in[2]])


def move_rotation(theta_from_deg, phi_from_deg, theta_to_deg, phi_to_deg, side: str) -> Rotation:
    """The rotation that moves a distribution measured at (theta_from, phi_from) so that
    its forward peak lands where (theta_to, phi_to) puts it: about z by the difference in
    phi, then about the axis normal to the target's plane of incidence by the difference
    in theta (negative for reflection, whose peak moves the other way from x_in)."""
    dphi = np.radians(np.asarray(phi_to_deg, float) - np.asarray(phi_from_deg, float))
    dth = np.radians(np.asarray(theta_to_deg, float) - np.asarray(theta_from_deg, float))
    if side == REFLECTION:
        dth = -dth
    p = np.radians(np.asarray(phi_to_deg, float))
    dphi, dth, p = np.broadcast_arrays(dphi, dth, p)
    rz = Rotation.from_rotvec(np.stack([np.zeros_like(dphi), np.zeros_like(dphi), dphi], axis=-1))
    axis = np.stack([-np.sin(p), np.cos(p), np.zeros_like(p)], axis=-1)
    ra = Rotation.from_rotvec(axis * dth[..., None])
    return ra * rz


class MeasuredIncidence:
    """One measured incidence of one component, as fluxes ready to be moved and blended."""

    def __init__(self, inc: IncidenceBRTF, side: str):
        budget = inc.tau if side == TRANSMISSION else inc.rho
        if budget is None:
            raise ValueError(f"incidence theta_in {inc.theta_in_deg:g} has no {side} TauBudget")
        self.theta_in_deg, self.phi_in_deg, self.side = float(inc.theta_in_deg), float(inc.phi_in_deg), side
        self.value, self.sigma = float(budget.value), float(budget.sigma)
        self.x_in = unit_vectors_from_angles_deg(self.theta_in_deg, self.phi_in_deg)
        hemi = prepare_hemisphere(inc.theta_out_deg, inc.phi_out_deg, inc.brtf, inc.sigma, side)
        tri = hemi.require_triangulation()
        v = tri.vertices
        f = np.array(hemi.merged.values, dtype=float)
        psi = voronoi_solid_angles_sr(tri, "measured")
        w = psi * v[:, 2]
        deltas_local, f = _split_delta(v, f, np.asarray(hemi.merged.sigmas, float), w, forward_local(self.x_in))
        measured = float(w @ f) + sum(d for _, d in deltas_local)
        missing = float(budget.missing_estimate)
        if not measured > 0 and abs(self.value) <= NO_FLUX:
            measured, missing = 1.0, 0.0            # a hemisphere with no light (a Lambert's rho = 0): all zero
        elif not measured > 0:
            raise ValueError(f"theta_in {self.theta_in_deg:g} deg, {side}: the measured points carry no flux "
                             f"(sum {measured:g}); expected a positive hemispherical sum")
        cells_v, cells_sr, cells_f = _missing_cells(tri, f)
        if len(cells_sr) == 0 or missing == 0.0:
            scale = self.value / measured
            cells_v, cells_sr, cells_f = np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        else:
            scale = (self.value - missing) / measured
            wc = cells_f * cells_v[:, 2] * cells_sr
            if not wc.sum() > 0:
                wc = cells_v[:, 2] * cells_sr
            cells_f = (missing * wc / wc.sum()) / (cells_v[:, 2] * cells_sr)
        self.scale = scale                        # value / what the Voronoi cells sum to (~1)
        self.tri = tri
        self.tri_values = f * scale
        self.local = np.concatenate([v, cells_v])  # hemisphere frame
        self.brtf_values = np.concatenate([f * scale, cells_f])
        self.cell_sr = np.concatenate([psi, cells_sr])
        self.n_measured = len(v)
        self.deltas = [(from_hemisphere_frame(d[None], side)[0], flux * scale) for d, flux in deltas_local]
        self.x_out = from_hemisphere_frame(self.local, side)
        self._tree = cKDTree(self.local)

    def flux_points(self) -> FluxPoints:
        flux = self.brtf_values * self.local[:, 2] * self.cell_sr
        return FluxPoints(self.x_out.copy(), flux, self.cell_sr.copy(), [(d.copy(), f) for d, f in self.deltas])

    @functools.cached_property
    def _lookup_grid(self) -> np.ndarray:
        """brtf_local at the centres of LOOKUP_GRID x LOOKUP_GRID squares (_lookup_disk's
        map of the hemisphere frame), made once."""
        n = LOOKUP_GRID
        u = (np.arange(n) + 0.5) / n
        dx, dy = square_to_disk(*np.meshgrid(u, u, indexing="ij"))
        rho = np.hypot(dx, dy)
        alpha = rho * (np.pi / 2)
        s = np.where(rho > 0, np.sin(alpha) / np.maximum(rho, 1e-300), 0.0)
        q = np.stack([dx * s, dy * s, np.cos(alpha)], axis=-1).reshape(-1, 3)
        return self.brtf_local(q / np.linalg.norm(q, axis=1)[:, None]).reshape(n, n)

    def brtf_lookup(self, q: np.ndarray) -> np.ndarray:
        """brtf_local at hemisphere-frame directions q (M, 3), bilinear between its values
        on the squares of _lookup_grid: O(1) a direction against a point location each.
        The grid is Radiance's concentric square-to-disk map over the azimuthal-
        equidistant disk (radius alpha / 90 deg), so its squares are ~90/(LOOKUP_GRID/2)
        deg wide everywhere -- up to the horizon, where a move brings a measured
        incidence's grazing rim into the middle of another -- and a tensor tree's cell
        average of sub-samples sees the interpolant, not the grid (the ttree-data export;
        point values stay with brtf_local)."""
        g = self._lookup_grid
        n = g.shape[0]
        r = np.hypot(q[:, 0], q[:, 1])
        alpha = np.arctan2(r, q[:, 2])
        k = np.where(r > 0, alpha / (np.pi / 2) / np.maximum(r, 1e-300), 0.0)
        sx, sy = disk_to_square(q[:, 0] * k, q[:, 1] * k)
        fx = np.clip(sx * n - 0.5, 0.0, n - 1.0)
        fy = np.clip(sy * n - 0.5, 0.0, n - 1.0)
        ix = np.minimum(fx.astype(int), n - 2)
        iy = np.minimum(fy.astype(int), n - 2)
        tx, ty = fx - ix, fy - iy
        return ((1 - tx) * (1 - ty) * g[ix, iy] + tx * (1 - ty) * g[ix + 1, iy]
                + (1 - tx) * ty * g[ix, iy + 1] + tx * ty * g[ix + 1, iy + 1])

    def brtf_local(self, q: np.ndarray) -> np.ndarray:
        """The interpolated BRTF at hemisphere-frame directions q (M, 3): linear on the
        measured triangles, the nearest point (a missing-region cell) outside them."""
        out = np.zeros(len(q))
        if len(q) == 0:
            return out
        val = interpolate(self.tri, self.tri_values, q, "linear")
        inside = ~np.ma.getmaskarray(val)
        out[inside] = val.data[inside]
        if np.any(~inside):
            _, j = self._tree.query(q[~inside])
            out[~inside] = self.brtf_values[j]
        return out


def _on_side(v, side) -> np.ndarray:
    return (v[..., 2] <= 0) if side == TRANSMISSION else (v[..., 2] >= 0)


def moved_brtf(m: MeasuredIncidence, rot: Rotation, x_out, lookup: bool = False) -> np.ndarray:
    """The BRTF of measured incidence m moved by rot, at lit-frame directions x_out (M, 3)
    on m's side: f_m(R^-1 x), and where R^-1 x lies beyond the horizon (the part of the
    moved hemisphere no measured direction reaches) f_m at its mirror image in the
    sample plane -- the BRTF continued evenly across the horizon."""
    back = rot.inv().apply(np.atleast_2d(x_out))
    beyond = ~_on_side(back, m.side)
    back[beyond, 2] = -back[beyond, 2]
    q = to_hemisphere_frame(_onto_side(back, m.side), m.side)
    return m.brtf_lookup(q) if lookup else m.brtf_local(q)


def moved_distribution(m: MeasuredIncidence, rot: Rotation, dtheta_deg: float):
    """(x (N, 3), BRTF (N,), cell_sr (N,), deltas) of m moved by rot: its points that stay
    on their side, and MISSING_GRID_DEG cells of the wedge at the horizon that the move
    uncovers (within |dtheta| of it), valued by moved_brtf."""
    x = rot.apply(m.x_out)
    keep = _on_side(x, m.side)
    xs, fs, ss = [x[keep]], [m.brtf_values[keep]], [m.cell_sr[keep]]
    if abs(dtheta_deg) > _SAME_DEG:
        start = max(0.0, np.floor(90.0 - abs(dtheta_deg)) - GAP_GRID_DEG)
        local, sr = cells_outside(start, GAP_GRID_DEG,
                                  lambda q: ~_on_side(rot.inv().apply(from_hemisphere_frame(q, m.side)), m.side))
        if len(sr):
            cells = from_hemisphere_frame(local, m.side)
            xs.append(cells)
            fs.append(moved_brtf(m, rot, cells))
            ss.append(sr)
    deltas = []
    for d, f in m.deltas:
        dd = rot.apply(d)
        if _on_side(dd, m.side):
            deltas.append((dd, f))
    return np.concatenate(xs), np.concatenate(fs), np.concatenate(ss), deltas


def warp_polar_deg(alpha_deg, a_deg: float, b_deg: float):
    """(alpha', d alpha'/d alpha) of the polar warp: the monotone piecewise-linear map of
    [0, 90] deg (the angle from the hemisphere frame's pole) onto itself with a -> b."""
    alpha = np.asarray(alpha_deg, float)
    lo_slope = b_deg / a_deg if a_deg > _SAME_DEG else 0.0       # from the pole: an empty segment
    hi_slope = (90.0 - b_deg) / (90.0 - a_deg)
    low = alpha <= a_deg
    out = np.where(low, alpha * lo_slope, b_deg + (alpha - a_deg) * hi_slope)
    return out, np.where(low, lo_slope, hi_slope)


WARP_RING_POINTS = 180      # a point at the pole warped off it is spread over a ring of this many


@dataclasses.dataclass(frozen=True)
class Move:
    """How a measured incidence's distribution is moved to another incidence (the module
    docstring): kind "turn" (a rotation: a lobe that turns with the beam) or "warp" (the
    polar warp: azimuth about the normal kept, the polar angle mapped so that the forward
    direction's goes from the measured incidence's to the target's -- a ring about the
    normal keeps being one)."""

    kind: str
    theta_from_deg: float
    phi_from_deg: float
    theta_to_deg: float
    phi_to_deg: float
    side: str

    @property
    def _warps(self) -> bool:
        # onto normal incidence the warp would fold a cap onto the pole; there the
        # forward direction is the pole and the turn moves it there as well
        return self.kind == "warp" and self.theta_to_deg > _NORMAL_DEG

    @functools.cached_property
    def rotation(self) -> Rotation:
        return move_rotation(self.theta_from_deg, self.phi_from_deg, self.theta_to_deg, self.phi_to_deg, self.side)

    def distribution(self, m: "MeasuredIncidence"):
        """(x (N, 3), BRTF (N,), cell_sr (N,), deltas) of m moved (moved_distribution for
        the turn; the warp carries each point's flux, its cell's solid angle mapped)."""
        if not self._warps:
            return moved_distribution(m, self.rotation, self.theta_to_deg - self.theta_from_deg)
        flux = m.brtf_values * m.local[:, 2] * m.cell_sr
        q, sr, flux = self._warp_points(m.local, m.cell_sr, flux)
        f = flux / np.maximum(q[:, 2] * sr, 1e-300)
        deltas = []
        for d, fd in m.deltas:
            dl = to_hemisphere_frame(d[None], m.side)
            if self.theta_from_deg <= _SAME_DEG and dl[0, 2] > np.cos(np.radians(DELTA_CONE_DEG)):
                dl = np.array([[0.0, 0.0, 1.0]])    # normal incidence's delta is on the pole (its centroid a hair off)
            dq, _, dflux = self._warp_points(dl, np.zeros(1), np.array([fd]))
            deltas += [(x, float(g)) for x, g in zip(from_hemisphere_frame(dq, m.side), dflux)]
        return from_hemisphere_frame(q, m.side), f, sr, deltas

    def _warp_points(self, local, sr, flux):
        a, b = self.theta_from_deg, self.theta_to_deg
        alpha = np.degrees(np.arccos(np.clip(local[:, 2], -1.0, 1.0)))
        az = np.arctan2(local[:, 1], local[:, 0]) + np.radians(self.phi_to_deg - self.phi_from_deg)
        alpha2, slope = warp_polar_deg(alpha, a, b)
        s1, s2 = np.sin(np.radians(alpha)), np.sin(np.radians(alpha2))
        ratio = np.where(s1 > 1e-12, s2 / np.maximum(s1, 1e-300), slope)
        sr2 = sr * slope * ratio
        pole = s1 <= 1e-12
        if a <= _SAME_DEG and np.any(pole):
            # from normal incidence the pole is the forward direction and has no azimuth:
            # what lies on it goes round the ring at the target's polar angle (a spot of a
            # ring sample at normal incidence is its ring collapsed)
            k = WARP_RING_POINTS
            rp = np.arccos(np.clip(1.0 - sr[pole] / (2 * np.pi), -1.0, 1.0))
            ring_sr = 2 * np.pi * (np.cos(np.radians(b)) - np.cos(np.radians(b) + rp * (90.0 - b) / 90.0)) / k
            n_pole = int(pole.sum())
            az = np.concatenate([az[~pole], np.tile(np.arange(k) * 2 * np.pi / k, n_pole)])
            alpha2 = np.concatenate([alpha2[~pole], np.full(k * n_pole, b)])
            sr2 = np.concatenate([sr2[~pole], np.repeat(ring_sr, k)])
            flux = np.concatenate([flux[~pole], np.repeat(flux[pole] / k, k)])
        t = np.radians(alpha2)
        q = np.stack([np.sin(t) * np.cos(az), np.sin(t) * np.sin(az), np.cos(t)], axis=1)
        return q, sr2, flux

    def brtf(self, m: "MeasuredIncidence", x_out, lookup: bool = False) -> np.ndarray:
        """The moved BRTF at lit-frame directions x_out (M, 3) on m's side (moved_brtf for
        the turn; the warp's the measured BRTF at the preimage times the ratio of cos x
        solid angle that keeps each cell's flux; zero where nothing maps); lookup: from
        the measured incidence's lookup grid (MeasuredIncidence.brtf_lookup)."""
        if not self._warps:
            return moved_brtf(m, self.rotation, x_out, lookup)
        a, b = self.theta_from_deg, self.theta_to_deg
        q = to_hemisphere_frame(_onto_side(np.atleast_2d(np.asarray(x_out, float)), m.side), m.side)
        alpha2 = np.degrees(np.arccos(np.clip(q[:, 2], -1.0, 1.0)))
        az = np.arctan2(q[:, 1], q[:, 0]) - np.radians(self.phi_to_deg - self.phi_from_deg)
        alpha, _ = warp_polar_deg(alpha2, b, a)
        _, slope = warp_polar_deg(alpha, a, b)
        t = np.radians(alpha)
        y = np.stack([np.sin(t) * np.cos(az), np.sin(t) * np.sin(az), np.cos(t)], axis=1)
        s1, s2 = np.sin(t), np.sin(np.radians(alpha2))
        ratio = np.where(s2 > 1e-12, s1 / np.maximum(s2, 1e-300), 1.0 / np.maximum(slope, 1e-300))
        jac = np.cos(t) * ratio / np.maximum(np.cos(np.radians(alpha2)) * slope, 1e-300)
        out = (m.brtf_lookup(y) if lookup else m.brtf_local(y)) * jac
        if a <= _SAME_DEG:
            out[alpha2 < b] = 0.0              # inside the ring the pole went round: no preimage
        return out


def _bin_index(local: np.ndarray, step_deg: float = 5.0) -> np.ndarray:
    """Cell index of hemisphere-frame vectors on rings step_deg wide centred on multiples
    of step_deg (a cap about the pole), about step_deg wide in azimuth, an even number
    of cells centred on azimuth 0: measured incidences sit on round angles, and a forward
    direction on a cell's edge would be binned by rounding."""
    alpha = np.degrees(np.arccos(np.clip(local[:, 2], -1.0, 1.0)))
    ring = np.floor(alpha / step_deg + 0.5).astype(int)
    n = 2 * np.ceil(180.0 * np.sin(np.radians(ring * step_deg)) / step_deg).astype(int)
    n = np.maximum(n, 1)
    phi = np.arctan2(local[:, 1], local[:, 0]) % (2 * np.pi)
    return ring * 100000 + np.floor(phi * n / (2 * np.pi) + 0.5).astype(int) % n


def misplaced_share(x_a, flux_a, x_b, flux_b, side: str) -> float:
    """Half the L1 distance between two distributions (lit-frame directions, fluxes) binned
    on _bin_index's cells, each normalised: the share of flux in the wrong cells."""
    ia = _bin_index(to_hemisphere_frame(_onto_side(x_a, side), side))
    ib = _bin_index(to_hemisphere_frame(_onto_side(x_b, side), side))
    keys, inv = np.unique(np.concatenate([ia, ib]), return_inverse=True)
    fa = np.bincount(inv[:len(ia)], weights=flux_a, minlength=len(keys))
    fb = np.bincount(inv[len(ia):], weights=flux_b, minlength=len(keys))
    sa, sb = fa.sum(), fb.sum()
    if not (sa > 0 and sb > 0):
        return 0.0
    return float(0.5 * np.abs(fa / sa - fb / sb).sum())


def _moved_fluxes(m: "MeasuredIncidence", move: Move):
    x, f, sr, deltas = move.distribution(m)
    xs = [x] + [d[None] for d, _ in deltas]
    fl = [f * np.abs(x[:, 2]) * sr] + [np.array([fd]) for _, fd in deltas]
    return np.concatenate(xs), np.concatenate(fl)


def _measured_fluxes(m: "MeasuredIncidence"):
    fp = m.flux_points()
    return (np.concatenate([fp.x_out] + [d[None] for d, _ in fp.deltas]),
            np.concatenate([fp.flux] + [np.array([fd]) for _, fd in fp.deltas]))


def move_scores(a: "MeasuredIncidence", b: "MeasuredIncidence") -> dict[str, float]:
    """{kind: misplaced_share} of each move of a onto b's incidence against b's measured
    distribution, plus b onto a's where that incidence is not normal (the warp onto
    normal incidence is the turn)."""
    scores = {}
    for kind in ("turn", "warp"):
        s = 0.0
        for p, q in ((a, b), (b, a)):
            if q.theta_in_deg <= _NORMAL_DEG:
                continue
            move = Move(kind, p.theta_in_deg, p.phi_in_deg, q.theta_in_deg, q.phi_in_deg, p.side)
            s += misplaced_share(*_moved_fluxes(p, move), *_measured_fluxes(q), p.side)
        scores[kind] = s
    return scores


def _split_delta(v, f, s, w, fwd):
    """([(direction (3,), flux)], values with the delta's excess taken out) -- see the
    module docstring; v hemisphere-frame vectors, w = cell x cos per point."""
    ang = np.degrees(np.arccos(np.clip(v @ fwd, -1.0, 1.0)))
    cone = ang < DELTA_CONE_DEG
    ring = (ang >= DELTA_CONE_DEG) & (ang < 2 * DELTA_CONE_DEG)
    if np.count_nonzero(cone) < 3:
        return [], f
    bg = float(np.median(f[ring])) if np.count_nonzero(ring) >= 3 else 0.0
    peak = float(f[cone].max())
    noise = float(np.median(s[cone])) if len(s) else 0.0
    excess = (f[cone] - bg) * w[cone]
    total = float(excess.sum())
    if not (peak > PEAK_CONTRAST * max(abs(bg), noise, 1e-300) and total > DELTA_MIN_SHARE * float(w @ f)):
        return [], f
    pos = np.maximum(excess, 0.0)
    c = pos @ v[cone]
    c /= np.linalg.norm(c)
    rms = np.sqrt(pos @ np.arccos(np.clip(v[cone] @ c, -1.0, 1.0)) ** 2 / pos.sum())
    if np.degrees(rms) > DELTA_MAX_RMS_DEG:
        return [], f
    f = f.copy()
    f[cone] = bg
    return [(c, total)], f


def _ring_cells(alpha_from_deg: float, step_deg: float):
    """Cells of the hemisphere frame from alpha_from to 90 deg: rings step_deg wide, about
    step_deg wide in azimuth: (centres (K, 3), solid angles (K,))."""
    edges = np.arange(np.floor(alpha_from_deg / step_deg) * step_deg, 90.0 + 1e-9, step_deg)
    edges = np.clip(edges, 0.0, 90.0)
    cen, sr = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mid = np.radians(0.5 * (lo + hi))
        n = max(4, int(np.ceil(360.0 * np.sin(mid) / step_deg)))
        ph = (np.arange(n) + 0.5) * 2 * np.pi / n
        cen.append(np.stack([np.sin(mid) * np.cos(ph), np.sin(mid) * np.sin(ph), np.full(n, np.cos(mid))], axis=1))
        sr.append(np.full(n, (np.cos(np.radians(lo)) - np.cos(np.radians(hi))) * 2 * np.pi / n))
    return np.concatenate(cen), np.concatenate(sr)


_SUB = 4   # sub-points per cell edge for the share of a cell outside a region


@functools.lru_cache(maxsize=64)
def _sub_cells(alpha_from_deg: float, step_deg: float):
    """The _SUB x _SUB sub-cells of _ring_cells(alpha_from, step): (centres, solid angles,
    index of the coarse cell of each)."""
    cen, sr = _ring_cells(alpha_from_deg, step_deg / _SUB)
    alpha = np.degrees(np.arccos(np.clip(cen[:, 2], -1.0, 1.0)))
    phi = np.arctan2(cen[:, 1], cen[:, 0]) % (2 * np.pi)
    lo = np.floor(alpha_from_deg / step_deg) * step_deg
    ring = np.floor((alpha - lo) / step_deg + 1e-9).astype(int)
    mid = np.radians(lo + (ring + 0.5) * step_deg)
    n = np.maximum(4, np.ceil(360.0 * np.sin(mid) / step_deg)).astype(int)
    cell = np.unique(ring * 100000 + np.floor(phi * n / (2 * np.pi)).astype(int), return_inverse=True)[1]
    return cen, sr, cell


def cells_outside(alpha_from_deg: float, step_deg: float, outside) -> tuple[np.ndarray, np.ndarray]:
    """Cells of _ring_cells(alpha_from, step) that lie (partly) where outside(v) (a mask
    of hemisphere-frame vectors (M, 3)) holds: (centroids of their outside parts (K, 3),
    the outside parts' solid angles (K,)), from _SUB x _SUB sub-cells each -- so a
    region's edge through the middle of a ring of cells counts half of each."""
    cen, sr, cell = _sub_cells(round(float(alpha_from_deg), 6), float(step_deg))
    out = outside(cen)
    if not np.any(out):
        return np.zeros((0, 3)), np.zeros(0)
    _, inv = np.unique(cell[out], return_inverse=True)
    w = sr[out]
    area = np.bincount(inv, weights=w)
    c = np.stack([np.bincount(inv, weights=w * cen[out, k]) for k in range(3)], axis=1)
    c /= np.linalg.norm(c, axis=1)[:, None]
    return c, area


def _missing_cells(tri, f):
    """Cells outside the measured region (hemisphere frame) with the BRTF of their nearest
    measured point: (centres, solid angles, values)."""
    pole_inside = locate_directions(tri, np.array([[0.0, 0.0, 1.0]]), 0.0)[0][0] >= 0
    bverts = np.unique(tri.boundary_edges) if len(tri.boundary_edges) else np.arange(len(tri.vertices))
    alpha_b = np.degrees(np.arccos(np.clip(tri.vertices[bverts, 2], -1.0, 1.0)))
    start = max(0.0, float(alpha_b.min()) - 5.0) if pole_inside else 0.0
    cen, sr = cells_outside(start, MISSING_GRID_DEG, lambda q: locate_directions(tri, q, 0.0)[0] < 0)
    if len(cen) == 0:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    _, j = cKDTree(tri.vertices).query(cen)
    return cen, sr, f[j]


class MeasuredBSDF:
    """The four WINDOW components of a sample from its reduced run (module docstring)."""

    def __init__(self, run: ReducedRun, *, assume_symmetric: bool = False, move: str = "auto"):
        if move not in MOVES:
            raise ValueError(f"move {move!r}: expected one of {', '.join(MOVES)}")
        self.sample_name = run.sample_name
        self.assume_symmetric = bool(assume_symmetric)
        self.reciprocity_grid_deg = RECIPROCITY_GRID_DEG
        self._measured: dict[str, list[MeasuredIncidence]] = {}
        self.notes: list[str] = []
        # an incidence without budgets (a run not integrated yet: synthetic runs, imports)
        # is integrated here, with no reference-beam sigmas
        incidences = [integrate_incidence(inc) if inc.tau is None and inc.rho is None else inc
                      for inc in run.incidences]
        for comp in COMPONENTS:
            side, face = split_component(comp)
            incs = []
            for inc in incidences:
                if inc.face != face or (inc.tau if side == TRANSMISSION else inc.rho) is None:
                    continue
                try:
                    incs.append(MeasuredIncidence(inc, side))
                except EmptyHemisphereError:
                    continue
            if incs:
                self._measured[comp] = sorted(incs, key=lambda m: (m.phi_in_deg, m.theta_in_deg))
        comps = {c: "measured" for c in self._measured}
        if "Transmission Back" not in comps and "Transmission Front" in comps:
            comps["Transmission Back"] = "reciprocity from Transmission Front"
        if "Reflection Back" not in comps and "Reflection Front" in comps and self.assume_symmetric:
            comps["Reflection Back"] = "assumed symmetric: Reflection Front (the back face taken for the front)"
            self._measured["Reflection Back"] = self._measured["Reflection Front"]
        self.components = {c: comps[c] for c in COMPONENTS if c in comps}
        for comp, incs in self._measured.items():
            if len({round(m.phi_in_deg, 6) for m in incs if m.theta_in_deg > _NORMAL_DEG}) <= 1:
                self.notes.append(f"{comp}: one phi_in measured: the sample is taken as isotropic (the "
                                  f"distribution turned by phi_in - phi_measured)")
        # per pair of neighbouring measured incidences: the move the data favour
        self.moves: dict[str, list[dict]] = {}
        self._move_of: dict[tuple, str] = {}
        for comp, incs in self._measured.items():
            self.moves[comp] = []
            for phi_g in sorted({round(m.phi_in_deg % 360.0, 6) for m in incs if m.theta_in_deg > _NORMAL_DEG}):
                members = sorted(self._group(comp, phi_g), key=lambda m: m.theta_in_deg)
                for a, b in zip(members[:-1], members[1:]):
                    if b.theta_in_deg - a.theta_in_deg < _SAME_DEG:
                        continue
                    scores = move_scores(a, b)
                    kind = ("warp" if scores["warp"] < scores["turn"] - 1e-9 else "turn") if move == "auto" else move
                    self._move_of[(comp, id(a), id(b))] = kind
                    self.moves[comp].append({"theta_in_deg": [a.theta_in_deg, b.theta_in_deg], "phi_in_deg": phi_g,
                                             "move": kind, "misplaced_share": scores})
                    self.notes.append(
                        f"{comp}: between theta_in {a.theta_in_deg:g} and {b.theta_in_deg:g} deg (phi_in {phi_g:g}) "
                        f"the distribution is moved by the {'polar warp' if kind == 'warp' else 'turn'}"
                        f"{'' if move == 'auto' else ' (asked for)'} (each "
                        f"measured incidence moved onto the other misplaces {scores['turn']:.3f} of the flux "
                        f"turned, {scores['warp']:.3f} warped)")

    @classmethod
    def from_run(cls, run: ReducedRun, *, assume_symmetric: bool = False, move: str = "auto") -> "MeasuredBSDF":
        return cls(run, assume_symmetric=assume_symmetric, move=move)

    # -- what was measured ---------------------------------------------------------------
    def measured_incidences(self, component: str) -> list[tuple[float, float, float, float]]:
        """[(theta_in, phi_in, value, sigma)] of the measured incidences of a component
        with its own data (empty for one obtained by reciprocity)."""
        self._require(component)
        return [(m.theta_in_deg, m.phi_in_deg, m.value, m.sigma) for m in self._measured.get(component, [])]

    def _require(self, component):
        split_component(component)
        if component not in self.components:
            raise ValueError(f"{component} cannot be had from this run (it has {', '.join(self.components)}); "
                             f"Reflection Back needs back-face data or assume_symmetric")

    # -- the rule between measured incidences --------------------------------------------
    def _group(self, component, phi_g) -> list[MeasuredIncidence]:
        return [m for m in self._measured[component]
                if m.theta_in_deg < _NORMAL_DEG or _phi_dist(m.phi_in_deg, phi_g) < _SAME_DEG]

    def _neighbours(self, component, theta, phi) -> list[tuple[MeasuredIncidence, float, str]]:
        """[(measured incidence, weight, move kind)] of an incidence: the interval's move
        between two measured incidences, the nearest interval's beyond them."""
        incs = self._measured[component]
        exact = [m for m in incs if abs(m.theta_in_deg - theta) < _SAME_DEG and
                 (theta < _NORMAL_DEG or _phi_dist(m.phi_in_deg, phi) < _SAME_DEG)]
        if exact:
            return [(m, 1.0 / len(exact), "turn") for m in exact]
        out = []
        for phi_g, wg in self._phi_groups(component, phi):
            members = sorted(self._group(component, phi_g), key=lambda m: m.theta_in_deg)
            lo = [m for m in members if m.theta_in_deg <= theta]
            hi = [m for m in members if m.theta_in_deg >= theta]
            if lo and hi:
                a, b = lo[-1], hi[0]
                if b.theta_in_deg - a.theta_in_deg < _SAME_DEG:
                    out.append((a, wg, "turn"))
                else:
                    u = (theta - a.theta_in_deg) / (b.theta_in_deg - a.theta_in_deg)
                    kind = self._move_of.get((component, id(a), id(b)), "turn")
                    out += [(a, wg * (1 - u), kind), (b, wg * u, kind)]
            else:
                near = lo[-1] if lo else hi[0]
                k = members.index(near)
                pair = (members[k - 1], near) if lo and k > 0 else (near, members[k + 1]) if k + 1 < len(members) \
                    else None
                kind = self._move_of.get((component, id(pair[0]), id(pair[1])), "turn") if pair else "turn"
                out.append((near, wg, kind))
        return [(m, w, kind) for m, w, kind in out if w > 0]

    def _phi_groups(self, component, phi) -> list[tuple[float, float]]:
        incs = self._measured[component]
        phis = sorted({round(m.phi_in_deg % 360.0, 6) for m in incs if m.theta_in_deg > _NORMAL_DEG})
        if len(phis) <= 1:
            return [(phis[0] if phis else incs[0].phi_in_deg, 1.0)]
        p = phi % 360.0
        ext = phis + [phis[0] + 360.0]
        for a, b in zip(ext[:-1], ext[1:]):
            for shift in (0.0, 360.0):
                if a <= p + shift <= b:
                    u = (p + shift - a) / (b - a)
                    return [(a % 360.0, 1 - u), (b % 360.0, u)]
        return [(phis[0], 1.0)]

    @functools.lru_cache(maxsize=4096)
    def _theta_rule(self, component, theta, phi) -> tuple[float, float]:
        incs = self._measured[component]
        exact = [m for m in incs if abs(m.theta_in_deg - theta) < _SAME_DEG and
                 (theta < _NORMAL_DEG or _phi_dist(m.phi_in_deg, phi) < _SAME_DEG)]
        if exact:
            return float(np.mean([m.value for m in exact])), float(np.mean([m.sigma for m in exact]))
        value = sigma = 0.0
        for phi_g, wg in self._phi_groups(component, phi):
            members = [m for m in incs if m.theta_in_deg < _NORMAL_DEG or _phi_dist(m.phi_in_deg, phi_g) < _SAME_DEG]
            v, s = interpolate_theta_in([m.theta_in_deg for m in members], [m.value for m in members],
                                        [m.sigma for m in members], theta)
            value += wg * float(v)
            sigma += wg * float(s)
        return value, sigma

    # -- the interface -------------------------------------------------------------------
    def hemispherical(self, component: str, theta_in_deg: float, phi_in_deg: float = 0.0) -> tuple[float, float]:
        """(tau_dh or rho_dh, one sigma) of an incidence: the measured TauBudget at a measured
        incidence, between them the theta_in rule (theta_in.py)."""
        self._require(component)
        theta, phi = _checked_incidence(theta_in_deg, phi_in_deg)
        if component in self._measured:
            return self._theta_rule(component, theta, phi)
        # reciprocity: integrate f_Tf(F x_out_b, F x_in_b) over the outgoing cells
        fp = self.flux_points(component, theta, phi)
        _, s = self._theta_rule("Transmission Front", theta, -phi % 360.0)
        v_f, _ = self._theta_rule("Transmission Front", theta, -phi % 360.0)
        value = fp.total()
        return value, (abs(value) * s / v_f if v_f else s)

    def flux_points(self, component: str, theta_in_deg: float, phi_in_deg: float = 0.0) -> FluxPoints:
        """The incidence's distribution as fluxes (FluxPoints); flux.sum() plus the delta
        fluxes equals hemispherical()."""
        self._require(component)
        theta, phi = _checked_incidence(theta_in_deg, phi_in_deg)
        if component not in self._measured:
            return self._reciprocal_flux_points(theta, phi)
        fp = self._blend(component, theta, phi)[0]
        return FluxPoints(fp.x_out.copy(), fp.flux.copy(), fp.cell_sr.copy(), [(d.copy(), f) for d, f in fp.deltas])

    def brtf(self, component: str, theta_in_deg: float, phi_in_deg: float, x_out, *,
             lookup: bool = False) -> np.ndarray:
        """The BRTF (1/sr) at x_out (M, 3), lit-face frame, consistent with flux_points:
        the blend of the moved neighbouring measured incidences, scaled alike.  Zero in
        the other hemisphere; deltas are not in it (flux_points carries them).  lookup:
        each measured incidence's BRTF from its lookup grid (brtf_lookup; for averages
        over many directions, e.g. a tensor tree's cells), not a point location each."""
        self._require(component)
        theta, phi = _checked_incidence(theta_in_deg, phi_in_deg)
        x_out = np.atleast_2d(np.asarray(x_out, dtype=float))
        if component not in self._measured:
            x_in_b = unit_vectors_from_angles_deg(theta, phi)
            xi = x_out * BACK_TO_FRONT
            xo = np.broadcast_to(x_in_b * BACK_TO_FRONT, x_out.shape)
            ok = xi[:, 2] > 0
            out = np.zeros(len(x_out))
            if np.any(ok):
                out[ok] = self.brtf_pairs("Transmission Front", xi[ok], xo[ok])
            return out
        _, parts, c = self._blend(component, theta, phi)
        side, _ = split_component(component)
        out = np.zeros(len(x_out))
        on_side = (x_out[:, 2] <= 0) if side == TRANSMISSION else (x_out[:, 2] >= 0)
        for m, w, move in parts:
            out[np.flatnonzero(on_side)] += c * w * move.brtf(m, x_out[on_side], lookup)
        return out

    def brtf_pairs(self, component: str, x_in, x_out) -> np.ndarray:
        """BRTF (M,) for pairs of directions x_in (M, 3), x_out (M, 3) in the lit face's
        frame, each pair its own incidence (the rule above; for reciprocity and checks)."""
        x_in = np.atleast_2d(np.asarray(x_in, float))
        x_out = np.atleast_2d(np.asarray(x_out, float))
        th = np.degrees(np.arctan2(np.hypot(x_in[:, 0], x_in[:, 1]), x_in[:, 2]))
        ph = np.degrees(np.arctan2(x_in[:, 1], x_in[:, 0])) % 360.0
        out = np.zeros(len(x_in))
        for k in range(len(x_in)):
            out[k] = self._brtf_one(component, round(float(th[k]), 9), round(float(ph[k]), 9), x_out[k])
        return out

    def _brtf_one(self, component, theta, phi, x):
        return float(self.brtf(component, theta, phi, x[None])[0])

    # -- building blocks -----------------------------------------------------------------
    def _isotropic_turn(self, component, theta, phi) -> float | None:
        """The phi_in at which an incidence's blend is made and then turned about z, or None.

        With one phi_in measured (the sample taken as isotropic) every move is the one to
        the measured phi_in followed by a turn about z by the difference (move_rotation:
        Ra(phi) Rz(dphi) = Rz(dphi) Ra(phi_m); the warp keeps azimuths relative to the
        plane of incidence), so the blend at (theta, phi) is the blend at (theta, phi_m)
        turned: one blend per theta_in instead of one per incident patch (a Klems matrix
        has 9 theta_in rings and 145 patches).  Only the horizon cells a move uncovers sit
        on the turned grid instead of their own; they partition the same wedge."""
        if theta < _NORMAL_DEG:
            return None
        incs = self._measured[component]
        phis = sorted({round(m.phi_in_deg % 360.0, 6) for m in incs if m.theta_in_deg > _NORMAL_DEG})
        if len(phis) > 1:
            return None
        phi_m = round(float(phis[0] if phis else incs[0].phi_in_deg) % 360.0, 9)
        return None if _phi_dist(phi, phi_m) < _SAME_DEG else phi_m

    def _parts(self, component, theta, phi) -> list:
        side, _ = split_component(component)
        return [(m, w, Move(kind, m.theta_in_deg, m.phi_in_deg, theta, phi, side))
                for m, w, kind in self._neighbours(component, theta, phi)]

    @functools.lru_cache(maxsize=512)
    def _blend(self, component, theta, phi):
        """(FluxPoints, [(MeasuredIncidence, weight, Move)], scale c) of an incidence."""
        phi_m = self._isotropic_turn(component, theta, phi)
        if phi_m is not None:
            base, _, c = self._blend(component, theta, phi_m)
            turn = Rotation.from_rotvec([0.0, 0.0, np.radians(phi - phi_m)])
            fp = FluxPoints(turn.apply(base.x_out), base.flux, base.cell_sr,
                            [(turn.apply(d), f) for d, f in base.deltas])
            return fp, self._parts(component, theta, phi), c
        side, _ = split_component(component)
        parts = []
        xs, fl, cs, ds = [], [], [], []
        for m, w, kind in self._neighbours(component, theta, phi):
            move = Move(kind, m.theta_in_deg, m.phi_in_deg, theta, phi, side)
            x, f, sr, deltas = move.distribution(m)
            xs.append(x)
            fl.append(w * f * np.abs(x[:, 2]) * sr)
            cs.append(sr)
            ds += [(d, w * fd) for d, fd in deltas]
            parts.append((m, w, move))
        total = float(sum(a.sum() for a in fl) + sum(f for _, f in ds))
        value, _ = self._theta_rule(component, theta, phi)
        if not total > 0 and abs(value) <= NO_FLUX:
            total = 1.0                              # no light either way
        elif not total > 0:
            raise ValueError(f"{component} at theta_in {theta:g}, phi_in {phi:g}: the moved neighbouring "
                             f"incidences carry no flux ({total:g}); expected a positive sum")
        c = value / total
        fp = FluxPoints(np.concatenate(xs), c * np.concatenate(fl), np.concatenate(cs),
                        [(d, c * f) for d, f in ds])
        return fp, parts, c

    def _reciprocal_flux_points(self, theta, phi) -> FluxPoints:
        """Transmission Back by reciprocity: f_Tb(x_in_b, x_out_b) = f_Tf(F x_out_b, F x_in_b)
        on cells of reciprocity_grid_deg (RECIPROCITY_GRID_DEG) of the outgoing hemisphere:
        each cell's front incidence is a blend of its own, so the first call costs a
        blend per cell (minutes at 2 deg); the Klems export transposes Tf instead."""
        local, sr = _ring_cells(0.0, self.reciprocity_grid_deg)
        x_out_b = from_hemisphere_frame(local, TRANSMISSION)
        x_in_b = unit_vectors_from_angles_deg(theta, phi)
        f = self._reciprocal_brtf(x_in_b, x_out_b)
        flux = f * local[:, 2] * sr
        deltas = []
        # straight-through deltas keep their weight: Tb's at (theta, phi) is Tf's at (theta, -phi)
        fp_f = self._blend("Transmission Front", theta, round((-phi) % 360.0, 9))[0]
        straight_f = -unit_vectors_from_angles_deg(theta, -phi % 360.0)
        for d, w in fp_f.deltas:
            if np.degrees(np.arccos(np.clip(d @ straight_f, -1, 1))) < DELTA_CONE_DEG:
                deltas.append((-x_in_b, w))
        return FluxPoints(x_out_b, flux, sr, deltas)

    def _reciprocal_brtf(self, x_in_b, x_out_b):
        """f_Tf(F x_out_b, F x_in_b) for one back incidence and many outgoing directions,
        grouped by the front incidence's neighbours so that each is interpolated once."""
        xi_f = x_out_b * BACK_TO_FRONT           # front incidences (z > 0)
        xo_f = x_in_b * BACK_TO_FRONT            # one front exit direction (z < 0)
        th = np.degrees(np.arctan2(np.hypot(xi_f[:, 0], xi_f[:, 1]), xi_f[:, 2]))
        ph = np.degrees(np.arctan2(xi_f[:, 1], xi_f[:, 0])) % 360.0
        out = np.zeros(len(xi_f))
        for k in range(len(xi_f)):
            if xi_f[k, 2] <= 0:
                continue
            t, p = round(float(th[k]), 6), round(float(ph[k]), 6)
            _, parts, c = self._blend_light("Transmission Front", t, p)
            out[k] = c * sum(w * move.brtf(m, xo_f[None])[0] for m, w, move in parts)
        return out

    @functools.lru_cache(maxsize=65536)
    def _blend_light(self, component, theta, phi):
        """The scale and moved parts of an incidence without building its FluxPoints:
        (None, parts, c), c from the moved points' hemisphere sum."""
        phi_m = self._isotropic_turn(component, theta, phi)
        if phi_m is not None:            # the same sum turned (_isotropic_turn)
            return None, self._parts(component, theta, phi), self._blend_light(component, theta, phi_m)[2]
        side, _ = split_component(component)
        parts, total = [], 0.0
        for m, w, kind in self._neighbours(component, theta, phi):
            move = Move(kind, m.theta_in_deg, m.phi_in_deg, theta, phi, side)
            x, f, sr, deltas = move.distribution(m)
            total += w * (float(np.sum(f * np.abs(x[:, 2]) * sr)) + sum(fd for _, fd in deltas))
            parts.append((m, w, move))
        value, _ = self._theta_rule(component, theta, phi)
        return None, parts, (value / total if total > 0 else 0.0)

    def summary(self) -> dict:
        """What each component is made of, for export summaries."""
        out = {"sample_name": self.sample_name, "components": dict(self.components), "notes": list(self.notes),
               "measured": {}, "moves": {c: [dict(r) for r in rows] for c, rows in self.moves.items()}}
        for comp in self.components:
            out["measured"][comp] = [{"theta_in_deg": t, "phi_in_deg": p, "value": v, "sigma": s}
                                     for t, p, v, s in self.measured_incidences(comp)]
        return out


def _onto_side(v, side):
    """Snap vectors a rounding error beyond the equator back onto it."""
    v = v.copy()
    if side == TRANSMISSION:
        v[:, 2] = np.minimum(v[:, 2], 0.0)
    else:
        v[:, 2] = np.maximum(v[:, 2], 0.0)
    return v / np.linalg.norm(v, axis=1)[:, None]


def _phi_dist(a, b) -> float:
    d = abs((a - b) % 360.0)
    return min(d, 360.0 - d)


def _checked_incidence(theta_in_deg, phi_in_deg) -> tuple[float, float]:
    t, p = float(theta_in_deg), float(phi_in_deg)
    if not (np.isfinite(t) and np.isfinite(p)) or not (0.0 <= t <= 90.0):
        raise ValueError(f"incidence theta_in {theta_in_deg!r}, phi_in {phi_in_deg!r}: expected theta_in in "
                         f"[0, 90] deg from the lit face's normal and a finite phi_in")
    return round(t, 9), round(p % 360.0, 9)
