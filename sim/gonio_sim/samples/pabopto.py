"""A tabulated sample from pab-opto measurement files (REFERENCE.md 5), one file per
incidence (and side):

    #sample_name "name"
    #format: theta phi DSF          (or BSDF; DSF = BSDF * |cos theta_out|)
    #intheta 30                     (or "#incident_angle 30 0"; with "#inphi 0")
    #upphi 90                       (phi of the sample's up direction; ours is 90)
    theta_out phi_out value         (degrees)

Other '#' lines are ignored.  Interpolation (REFERENCE.md 2): linear inside triangles of
a Delaunay triangulation on the sphere, built per side in the stereographic projection
from the opposite pole (circles stay circles, so the planar Delaunay triangulation is the
spherical one).  The points within 30 deg of the equator are mirrored to the other side
first, so the triangulation covers the whole side and the grazing band keeps the last measured values.
Between incidences the BRTF is interpolated linearly in theta_in, the material taken as
isotropic (x_out turned about the normal by the difference in phi_in); outside the
measured incidences the nearest one is used.  tau_dh and rho_dh are the interpolant's
exact integrals, by a 7-point rule on 16 sub-triangles of every triangle (~1e-7).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from .base import Sample


class PabOptoError(ValueError):
    """A pab-opto file is malformed."""


# degree-5 rule on the reference triangle (barycentric coordinates, weights summing to 1)
_A, _B = (6 - math.sqrt(15)) / 21, (6 + math.sqrt(15)) / 21
_TRI_BARY = np.array([[1 / 3, 1 / 3, 1 / 3],
                      [_A, _A, 1 - 2 * _A], [_A, 1 - 2 * _A, _A], [1 - 2 * _A, _A, _A],
                      [_B, _B, 1 - 2 * _B], [_B, 1 - 2 * _B, _B], [1 - 2 * _B, _B, _B]])
_TRI_W = np.array([9 / 40] + [(155 - math.sqrt(15)) / 1200] * 3 + [(155 + math.sqrt(15)) / 1200] * 3)


def _sub_bary(levels: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature points (barycentric) and weights of _TRI on a levels x levels subdivision."""
    pts, wts = [], []
    n = levels
    for i in range(n):
        for j in range(n - i):
            corners = [np.array([i, j, n - i - j]), np.array([i + 1, j, n - i - j - 1]), np.array([i, j + 1, n - i - j - 1])]
            tris = [corners]
            if i + j < n - 1:
                tris.append([np.array([i + 1, j, n - i - j - 1]), np.array([i + 1, j + 1, n - i - j - 2]),
                             np.array([i, j + 1, n - i - j - 1])])
            for c in tris:
                c = np.array(c, dtype=float) / n
                pts.append(_TRI_BARY @ c)
                wts.append(_TRI_W / n**2)
    return np.vstack(pts), np.concatenate(wts)


_SUB_BARY, _SUB_W = _sub_bary()


class PabOptoFile:
    """One parsed file: incidence (degrees, our frame) and data per direction."""

    def __init__(self, path):
        self.path = Path(path)
        self.sample_name = None
        fmt = theta_in = phi_in = None
        upphi = 90.0
        rows = []
        try:
            text = self.path.read_text()
        except OSError as e:
            raise PabOptoError(f"{path}: cannot read the pab-opto file: {e}") from e
        for lineno, raw in enumerate(text.splitlines(), 1):
            line = raw.strip()
            where = f"{path}:{lineno}"
            if not line:
                continue
            if line.startswith("#"):
                key, _, rest = line[1:].partition(" ")
                key = key.strip().lower()
                rest = rest.strip()
                try:
                    if key == "format:":
                        toks = rest.split()
                        if len(toks) != 3 or [t.lower() for t in toks[:2]] != ["theta", "phi"] or \
                                toks[2].upper() not in ("DSF", "BSDF"):
                            raise PabOptoError(f"{where}: format {rest!r}: expected 'theta phi DSF' or 'theta phi BSDF'")
                        fmt = toks[2].upper()
                    elif key == "format":
                        raise PabOptoError(f"{where}: '#format' needs its colon: '#format: theta phi DSF'")
                    elif key == "intheta":
                        theta_in = float(rest.split()[0])
                    elif key == "inphi":
                        phi_in = float(rest.split()[0])
                    elif key == "incident_angle":
                        toks = rest.split()
                        theta_in = float(toks[0])
                        if len(toks) > 1:
                            phi_in = float(toks[1])
                    elif key == "upphi":
                        upphi = float(rest.split()[0])
                    elif key == "sample_name":
                        self.sample_name = rest.strip('"')
                except (ValueError, IndexError) as e:
                    if isinstance(e, PabOptoError):
                        raise
                    raise PabOptoError(f"{where}: header {line!r}: expected a number after #{key}") from e
                continue
            toks = re.split(r"[\s,]+", line)
            if len(toks) != 3:
                raise PabOptoError(f"{where}: {line!r}: expected three numbers 'theta_out phi_out value'")
            try:
                t, p, v = (float(x) for x in toks)
            except ValueError as e:
                raise PabOptoError(f"{where}: {line!r}: expected three numbers 'theta_out phi_out value'") from e
            if not (0.0 <= t <= 180.0) or not math.isfinite(p) or not math.isfinite(v) or v < 0:
                raise PabOptoError(f"{where}: {line!r}: expected theta_out in 0..180 deg and a finite value >= 0")
            rows.append((t, p, v))
        if fmt is None:
            raise PabOptoError(f"{path}: no '#format: theta phi DSF|BSDF' header")
        if theta_in is None:
            raise PabOptoError(f"{path}: no incidence: expected '#intheta DEG' or '#incident_angle DEG PHI'")
        if not 0.0 <= theta_in < 90.0:
            raise PabOptoError(f"{path}: incidence theta {theta_in} deg: expected 0 <= theta_in < 90")
        if len(rows) < 4:
            raise PabOptoError(f"{path}: {len(rows)} data lines: expected at least 4")
        data = np.array(rows)
        self.format = fmt
        self.theta_in_deg = theta_in
        self.phi_in_deg = ((phi_in or 0.0) - upphi + 90.0) % 360.0
        self.theta_out_deg = data[:, 0]
        self.phi_out_deg = (data[:, 1] - upphi + 90.0) % 360.0
        value = data[:, 2]
        if fmt == "DSF":
            c = np.abs(np.cos(np.deg2rad(self.theta_out_deg)))
            if np.any((c < 1e-9) & (value > 0)):
                raise PabOptoError(f"{path}: DSF values at theta_out = 90 deg: a BSDF cannot be derived there")
            value = np.where(c < 1e-9, 0.0, value / np.maximum(c, 1e-300))
        self.brtf_values = value


class _Side:
    """Interpolant of one incidence on one hemisphere (sign -1: transmission)."""

    def __init__(self, dirs, values, sign: int, where: str):
        keep = sign * dirs[:, 2] >= 0
        dirs, values = dirs[keep], values[keep]
        self.sign = sign
        self.empty = len(dirs) < 3
        if self.empty:
            return
        off = (np.abs(dirs[:, 2]) > 1e-9) & (np.abs(dirs[:, 2]) < 0.5)   # mirror the band near the equator
        mir = dirs[off] * np.array([1.0, 1.0, -1.0])
        allp = np.vstack([dirs, mir])
        self.values = np.concatenate([values, values[off]])
        self.pts = self._project(allp)
        self.nearest = cKDTree(self.pts)
        try:
            self.tri = Delaunay(self.pts)
        except Exception as e:
            raise PabOptoError(f"{where}: the directions cannot be triangulated ({e}); expected distinct directions "
                               f"spread over the hemisphere") from e

    def _project(self, v):
        # from the pole opposite this side: this side's pole -> 0, equator -> unit circle
        return v[..., :2] / (1.0 + self.sign * v[..., 2:3])

    def __call__(self, v) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        out = np.zeros(v.shape[:-1])
        if self.empty:
            return out
        on = self.sign * v[..., 2] > 0
        p = self._project(v[on])
        simplex = self.tri.find_simplex(p)
        inside = simplex >= 0
        t = self.tri.transform[simplex[inside]]
        bary2 = np.einsum("nij,nj->ni", t[:, :2, :], p[inside] - t[:, 2, :])
        bary = np.concatenate([bary2, 1.0 - bary2.sum(axis=1, keepdims=True)], axis=1)
        val = np.zeros(len(p))
        val[inside] = np.sum(bary * self.values[self.tri.simplices[simplex[inside]]], axis=1)
        if np.any(~inside):  # outside the data's hull: the nearest measured value
            val[~inside] = self.values[self.nearest.query(p[~inside])[1]]
        out[on] = val
        return out

    def flux(self) -> float:
        """Exact integral of the interpolant times |cos theta| over this side."""
        if self.empty:
            return 0.0
        corners = self.pts[self.tri.simplices]                      # (T, 3, 2)
        vals = self.values[self.tri.simplices]                      # (T, 3)
        p = np.einsum("qk,tkd->tqd", _SUB_BARY, corners)            # (T, Q, 2)
        f = np.einsum("qk,tk->tq", _SUB_BARY, vals)
        r2 = np.sum(p**2, axis=-1)
        weight = np.maximum(0.0, (1.0 - r2) / (1.0 + r2)) * 4.0 / (1.0 + r2) ** 2   # |cos| * area factor
        e1 = corners[:, 1] - corners[:, 0]
        e2 = corners[:, 2] - corners[:, 0]
        area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        return float(np.sum(area[:, None] * _SUB_W[None, :] * f * weight))


class _Incidence:
    def __init__(self, files: list[PabOptoFile]):
        f0 = files[0]
        self.theta_in_deg, self.phi_in_deg = f0.theta_in_deg, f0.phi_in_deg
        th = np.concatenate([np.deg2rad(f.theta_out_deg) for f in files])
        ph = np.concatenate([np.deg2rad(f.phi_out_deg) for f in files])
        val = np.concatenate([f.brtf_values for f in files])
        dirs = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
        where = ", ".join(str(f.path) for f in files)
        self.back = _Side(dirs, val, -1, where)
        self.front = _Side(dirs, val, +1, where)
        self.tau, self.rho = self.back.flux(), self.front.flux()

    def __call__(self, x_out_rotated):
        return self.back(x_out_rotated) + self.front(x_out_rotated)


class Tabulated(Sample):
    """A sample defined by pab-opto files."""

    def __init__(self, paths):
        files = []
        for p in paths:
            p = Path(p)
            if p.is_dir():
                found = sorted(p.glob("*.dat"))
                if not found:
                    raise PabOptoError(f"{p}: no *.dat pab-opto files in this directory")
                files += [PabOptoFile(f) for f in found]
            else:
                files.append(PabOptoFile(p))
        if not files:
            raise PabOptoError("pab-opto sample: no files given; expected pabopto:FILE[,FILE...] or pabopto:DIR")
        groups: dict[float, list[PabOptoFile]] = {}
        for f in files:
            groups.setdefault(round(f.theta_in_deg, 6), []).append(f)
        for th, fs in groups.items():
            if len({round(f.phi_in_deg, 6) for f in fs}) > 1:
                raise PabOptoError(f"incidence theta_in = {th} deg: files {[str(f.path) for f in fs]} disagree on "
                                   f"phi_in; expected one phi_in per theta_in")
        self.incidences = [_Incidence(groups[k]) for k in sorted(groups)]
        self.thetas = np.array([inc.theta_in_deg for inc in self.incidences])
        names = {f.sample_name for f in files if f.sample_name}
        self.name = names.pop() if len(names) == 1 else "pabopto"

    def _bracket(self, theta_in_deg: float):
        """[(incidence, weight), ...] for linear interpolation in theta_in."""
        t = self.thetas
        if theta_in_deg <= t[0] or len(t) == 1:
            return [(self.incidences[0], 1.0)]
        if theta_in_deg >= t[-1]:
            return [(self.incidences[-1], 1.0)]
        k = int(np.searchsorted(t, theta_in_deg)) - 1
        u = (theta_in_deg - t[k]) / (t[k + 1] - t[k])
        return [(self.incidences[k], 1.0 - u), (self.incidences[k + 1], u)]

    def _brtf_front(self, x_in, x_out):
        x_in, x_out = np.broadcast_arrays(np.asarray(x_in, dtype=float), np.asarray(x_out, dtype=float))
        flat_in, flat_out = x_in.reshape(-1, 3), x_out.reshape(-1, 3)
        theta = np.degrees(np.arccos(np.clip(flat_in[:, 2], -1.0, 1.0)))
        phi = np.degrees(np.arctan2(flat_in[:, 1], flat_in[:, 0]))
        out = np.zeros(len(flat_in))
        # group by incidence (usually one) to keep the triangulation lookups vectorised
        keys = np.round(np.stack([theta, phi], axis=1), 9)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        for g, (th, ph) in enumerate(uniq):
            sel = inv.ravel() == g
            for inc, w in self._bracket(th):
                rot = math.radians(inc.phi_in_deg - ph)
                c, s = math.cos(rot), math.sin(rot)
                v = flat_out[sel]
                vr = np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=-1)
                out[sel] += w * inc(vr)
        return out.reshape(x_in.shape[:-1])

    def _smooth_front(self, x_in, x_out):
        return self._brtf_front(x_in, x_out)

    def _flux_front(self, x_in):
        theta = math.degrees(math.acos(min(1.0, float(np.asarray(x_in)[2]))))
        tau = rho = 0.0
        for inc, w in self._bracket(theta):
            tau += w * inc.tau
            rho += w * inc.rho
        return tau, rho


def load_pabopto(spec: str) -> Tabulated:
    """`pabopto:FILE[,FILE...]` or `pabopto:DIR` to a sample."""
    rest = spec.split(":", 1)[1] if spec.lower().startswith("pabopto:") else spec
    return Tabulated([p for p in rest.split(",") if p.strip()])
