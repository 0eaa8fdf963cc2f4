"""pab-opto measurement files: writing ours (one file per incidence and side, as Radiance's
pabopto2bsdf reads them) and importing those of other goniophotometers.

A file (REFERENCE.md 5; Radiance's pabopto2bsdf man page):

    #sample_name "name"
    #format: theta phi BSDF          (or DSF = BSDF |cos theta_out|; the colon is required)
    #intheta 30                      (or "#incident_angle 30 0")
    #inphi 0
    #upphi 90                        (our frame: "up" is phi = 90, no rotation)
    #colorimetry: CIE-Y
    theta_out phi_out value          (degrees; any order)

Header lines start with '#' and precede all data; lines pabopto2bsdf does not know are
ignored by it (we use that for provenance comments).

Faces: pab-opto files describe every direction in one frame, the front face's, and an
incidence from behind by theta_in > 90 (Radiance's bsdfrep.c new_input_direction:
input_orient = 1 - 2 (theta_in > 90); pabopto2bsdf refuses "input angles on both sides
of surface" in one run, so each face's files go to a run of their own).  A back-face
incidence of ours, in the back face's frame (gonio.brtf), is written in the front frame
-- theta -> 180 - theta, phi -> 180 - phi for the incidence and every point -- with a
"#face back" comment; on import a file with theta_in > 90 is a back-face incidence,
turned into the back face's frame the same way.  Radiance needs a theta_in = 0 file
and wants off-plane incident phi at least 1 deg away from multiples of 90; the writer
reports when a set of files breaks either.

Import: each file is checked line by line; a malformed file raises PabOptoFormatError
naming the file, the line and what was expected -- a number that is not finite, a value
negative beyond the noise or absurdly large (NEGATIVE_NOISE_PER_SR, MAX_PLAUSIBLE_PER_SR)
among them, before anything is computed.  pab-opto files carry no per-point
uncertainty, so the importer assigns sigma = sqrt((sigma_relative * value)^2 +
sigma_floor^2) and records that assumption in the run's metadata.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import re

import numpy as np

import gonio
from gonio.brtf import IncidenceBRTF, ReducedRun

from ..fit.per_incidence import side_points
from ..geometry.directions import other_face_angles_deg
from ..storage.safe_write import replaced_atomically

SIDE_CODES = {"transmission": "T", "reflection": "R"}
# the names write_pabopto gives its files (fnmatch): what `gonio export --format pabopto`
# will not write over in its directory without --force
WRITTEN_PATTERNS = ("*_[TR]_theta*_phi*.dat", "*_[TR]_back_theta*_phi*.dat")


class PabOptoFormatError(ValueError):
    """A pab-opto file that cannot be read; says which file, which line and what was expected."""

    def __init__(self, path, line: int | None, message: str):
        self.path, self.line = pathlib.Path(path), line
        where = f"{path}:{line}" if line is not None else f"{path}"
        super().__init__(f"{where}: {message}")


@dataclasses.dataclass
class PabOptoExport:
    paths: list[pathlib.Path]
    warnings: list[str]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", name).strip("_") or "sample"


def write_pabopto(run: ReducedRun, directory, *, value_format: str = "BSDF", sides=("transmission", "reflection"),
                  sample_name: str | None = None) -> PabOptoExport:
    """One pab-opto file per incidence and side of `run` in `directory`; returns the paths
    and warnings about what pabopto2bsdf would need (theta_in = 0, incident phi)."""
    if value_format not in ("BSDF", "DSF"):
        raise ValueError(f"value_format must be 'BSDF' or 'DSF', got {value_format!r}")
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    name = sample_name or run.sample_name or "sample"
    if '"' in name:
        raise ValueError(f"sample name {name!r} may not contain a double quote (the header quotes it)")
    paths, warnings = [], []
    for inc in run.incidences:
        back = inc.face == "back"
        # pab-opto's frame is the front face's (module docstring)
        t_in, p_in = other_face_angles_deg(inc.theta_in_deg, inc.phi_in_deg) if back else (inc.theta_in_deg,
                                                                                           inc.phi_in_deg)
        for side in sides:
            idx = side_points(inc, side)
            # pabopto2bsdf takes theta = 90 as the other side: keep clear of it after rounding
            graze = np.abs(inc.theta_out_deg[idx] - 90.0) < 1e-7
            if np.any(graze):
                warnings.append(f"incidence theta_in={inc.theta_in_deg:g}, {side}: {int(graze.sum())} points "
                                f"within 1e-7 deg of theta_out = 90 left out")
                idx = idx[~graze]
            if idx.size == 0:
                continue
            theta, phi, value = inc.theta_out_deg[idx], inc.phi_out_deg[idx] % 360.0, inc.brtf[idx]
            if back:
                theta, phi = other_face_angles_deg(theta, phi)
            if not (np.all(np.isfinite(value)) and np.all(np.isfinite(theta)) and np.all(np.isfinite(phi))):
                raise ValueError(f"incidence theta_in={inc.theta_in_deg:g}: non-finite values cannot be written")
            if value_format == "DSF":
                value = value * np.abs(np.cos(np.radians(theta)))
            fname = (f"{_safe(name)}_{SIDE_CODES[side]}{'_back' if back else ''}_theta{inc.theta_in_deg:06.2f}"
                     f"_phi{inc.phi_in_deg % 360:06.2f}.dat")
            path = directory / fname
            with replaced_atomically(path) as tmp, tmp.open("w") as fh:
                fh.write(f"#sample_name \"{name}\"\n")
                fh.write(f"#format: theta phi {value_format}\n")
                fh.write(f"#intheta {float(t_in):.6g}\n#inphi {float(p_in) % 360:.6g}\n#upphi 90\n")
                fh.write("#colorimetry: CIE-Y\n")
                if back:
                    fh.write(f"#face back (lit from behind: theta_in {inc.theta_in_deg:g}, phi_in "
                             f"{inc.phi_in_deg:g} in the back face's frame; every angle here in the front's)\n")
                fh.write(f"# generated by gonio {gonio.__version__} (gonio.export.pabopto): {side}, "
                         f"{idx.size} points, sample frame of DESIGN.md 3, values in 1/sr\n")
                for t, p, v in zip(theta, phi, value):
                    fh.write(f"{t:.9f} {p:.9f} {v:.9g}\n")
            paths.append(path)
    faces = sorted({inc.face for inc in run.incidences})
    for face in faces:
        thetas = [inc.theta_in_deg for inc in run.incidences if inc.face == face]
        if not any(abs(t) < 1e-9 for t in thetas):
            on = f" on the {face} face" if len(faces) > 1 or face != "front" else ""
            warnings.append(f"no theta_in = 0 incidence{on}: pabopto2bsdf needs one to fill the normal direction")
    if len(faces) > 1:
        warnings.append("files of both faces: pabopto2bsdf takes one face at a time (it refuses input angles on both "
                        "sides of the surface); give it the *_back_* files in a run of their own")
    for inc in run.incidences:
        r = inc.phi_in_deg % 90.0
        if inc.theta_in_deg > 0 and 0.0 < min(r, 90.0 - r) < 1.0:
            warnings.append(f"incident phi {inc.phi_in_deg:g} deg is within 1 deg of a multiple of 90 "
                            f"(off-plane data should keep at least 1 deg away)")
    return PabOptoExport(paths=paths, warnings=warnings)


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_NON_FINITE = r"[-+]?(?:nan|inf|infinity)"

# the per-point uncertainty read_pabopto assumes (pab-opto files carry none)
SIGMA_RELATIVE = 0.03
SIGMA_FLOOR_PER_SR = 1e-4
# A value below -3 sigma of that floor is no noise around zero but a broken file (the
# simulator's reader refuses any negative value; measured data scatter a little below
# zero after the dark is subtracted).  Above 1e7 1/sr is no material: a perfect mirror
# seen through a 0.36-mm aperture at 1 m (1e-7 sr) gives that.
NEGATIVE_NOISE_PER_SR = 3 * SIGMA_FLOOR_PER_SR
MAX_PLAUSIBLE_PER_SR = 1e7


@dataclasses.dataclass
class _Parsed:
    path: pathlib.Path
    sample_name: str | None
    is_dsf: bool
    theta_in: float
    phi_in: float
    up_phi: float
    theta: np.ndarray
    phi: np.ndarray
    value: np.ndarray
    skipped: int

    @property
    def incidence(self) -> tuple[float, float]:
        """(theta_in, phi_in) in our front frame, rounded so that the files of one incidence
        (its transmission and its reflection) fall together; phi_in 0 at normal incidence
        (either face's)."""
        shift = 90.0 - self.up_phi
        normal = self.theta_in <= 0 or self.theta_in >= 180
        return (round(self.theta_in, 6), round((self.phi_in + shift) % 360.0, 6) if not normal else 0.0)

    @property
    def face_incidence(self) -> tuple[str, float, float]:
        """(face, theta_in, phi_in) in the lit face's frame: theta_in > 90 is the back face."""
        t, p = self.incidence
        if t <= 90.0:
            return "front", t, p
        tb, pb = other_face_angles_deg(t, p)
        return "back", round(float(tb), 6), round(float(pb), 6) if tb > 0 else 0.0


def _data_line(path, n: int, raw: str, fields: list[str], unit: str) -> tuple[float, float, float]:
    """(theta_out, phi_out, value) of data line n, checked: three finite numbers, theta_out
    in [0, 180] deg, the value neither negative beyond the noise nor absurdly large."""
    if len(fields) == 3 and any(re.fullmatch(_NON_FINITE, f, re.IGNORECASE) for f in fields):
        raise PabOptoFormatError(path, n, f"non-finite number in {raw!r}; expected three finite numbers")
    if len(fields) != 3 or not all(re.fullmatch(_NUM, f) for f in fields):
        raise PabOptoFormatError(path, n, f"expected a data line 'theta phi value' (three numbers), got {raw!r}")
    t, p, v = (float(f) for f in fields)
    if not (math.isfinite(t) and math.isfinite(p) and math.isfinite(v)):
        raise PabOptoFormatError(path, n, f"non-finite number in {raw!r} (beyond the range of a float)")
    if not (0.0 <= t <= 180.0):
        raise PabOptoFormatError(path, n, f"theta_out {t:g} outside [0, 180] deg")
    if v < -NEGATIVE_NOISE_PER_SR:
        raise PabOptoFormatError(path, n, f"{unit} value {v:g} 1/sr is negative beyond the noise (below "
                                          f"-{NEGATIVE_NOISE_PER_SR:g}); a BRTF is >= 0")
    if v > MAX_PLAUSIBLE_PER_SR:
        raise PabOptoFormatError(path, n, f"{unit} value {v:g} 1/sr is not a measured value (above "
                                          f"{MAX_PLAUSIBLE_PER_SR:g}, a perfect mirror seen through a 0.36-mm "
                                          f"aperture at 1 m)")
    return t, p, v


def parse_pabopto(path) -> _Parsed:
    """Read one pab-opto file strictly; raises PabOptoFormatError on anything malformed."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise PabOptoFormatError(path, None, f"cannot read the file: {exc}") from exc
    sample_name, fmt, theta_in, phi_in, up_phi = None, None, None, None, 0.0
    rows: list[tuple[float, float, float]] = []
    first_data = None
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            if first_data is not None:
                raise PabOptoFormatError(path, n, f"header line {line!r} after the data started on line "
                                                  f"{first_data}; all header lines must precede the data")
            body = line[1:].strip()
            key = body.split(None, 1)[0] if body else ""
            rest = body[len(key):].strip()
            if key == "sample_name":
                m = re.fullmatch(r'"([^"]*)"', rest)
                if not m:
                    raise PabOptoFormatError(path, n, f"expected #sample_name \"name\" (double-quoted), got {line!r}")
                sample_name = m.group(1)
            elif key in ("format:", "format"):
                if key == "format":
                    raise PabOptoFormatError(path, n, "the format line needs a colon: '#format: theta phi DSF' "
                                                      "or '#format: theta phi BSDF'")
                m = re.fullmatch(r"theta\s+phi\s+(\S+)", rest)
                if not m or m.group(1).upper() not in ("DSF", "BSDF", "BRDF", "BTDF"):
                    raise PabOptoFormatError(path, n, f"expected '#format: theta phi DSF|BSDF|BRDF|BTDF', got {line!r}")
                fmt = m.group(1).upper()
            elif key in ("intheta", "inphi", "upphi"):
                if not re.fullmatch(_NUM, rest) or not math.isfinite(float(rest)):
                    raise PabOptoFormatError(path, n, f"expected '#{key} <degrees>', got {line!r}")
                v = float(rest)
                if key == "intheta":
                    theta_in = v
                elif key == "inphi":
                    phi_in = v
                else:
                    up_phi = v
            elif key == "incident_angle":
                m = re.fullmatch(rf"({_NUM})\s+({_NUM})", rest)
                if not m or not all(math.isfinite(float(g)) for g in m.groups()):
                    raise PabOptoFormatError(path, n, f"expected '#incident_angle <theta> <phi>', got {line!r}")
                theta_in, phi_in = float(m.group(1)), float(m.group(2))
            elif key in ("colorimetry:", "colorimetry"):
                if rest.upper() == "CIE-XYZ":
                    raise PabOptoFormatError(path, n, "CIE-XYZ colorimetry (three values per line) is not "
                                                      "supported; expected CIE-Y (one photometric value per line)")
                if rest.upper() != "CIE-Y":
                    raise PabOptoFormatError(path, n, f"expected '#colorimetry: CIE-Y', got {line!r}")
            continue                                   # other header lines are comments
        if first_data is None:
            first_data = n
        rows.append(_data_line(path, n, raw, line.split(), fmt or "BSDF"))
    if fmt is None:
        raise PabOptoFormatError(path, None, "no '#format: theta phi DSF|BSDF' header line (pabopto2bsdf requires it)")
    if theta_in is None or (phi_in is None and theta_in > 0):
        raise PabOptoFormatError(path, None, "no incident angle: expected '#intheta T' and '#inphi P', "
                                             "or '#incident_angle T P'")
    if not (0.0 <= theta_in <= 180.0):
        raise PabOptoFormatError(path, None, f"incident theta {theta_in:g} outside [0, 180] deg")
    if not rows:
        raise PabOptoFormatError(path, None, "no data lines 'theta phi value' after the header")
    arr = np.array(rows, dtype=float)
    theta, phi, value = arr[:, 0], arr[:, 1], arr[:, 2]
    skipped = 0
    is_dsf = fmt == "DSF"
    if is_dsf:
        grazing = np.abs(np.cos(np.radians(theta))) < 1e-9
        skipped = int(grazing.sum())
        theta, phi, value = theta[~grazing], phi[~grazing], value[~grazing] / np.abs(np.cos(np.radians(theta[~grazing])))
    return _Parsed(path=path, sample_name=sample_name, is_dsf=is_dsf, theta_in=float(theta_in),
                   phi_in=float(phi_in or 0.0), up_phi=float(up_phi), theta=theta, phi=phi, value=value,
                   skipped=skipped)


def files_by_incidence(paths) -> dict[tuple[str, float, float], list[pathlib.Path]]:
    """Which of the pab-opto files make which incidence (face, theta_in, phi_in) of
    read_pabopto's run."""
    out: dict[tuple[str, float, float], list[pathlib.Path]] = {}
    for path in paths:
        out.setdefault(parse_pabopto(path).face_incidence, []).append(pathlib.Path(path))
    return out


def read_pabopto(paths, *, sigma_relative: float = SIGMA_RELATIVE, sigma_floor: float = SIGMA_FLOOR_PER_SR,
                 sample_name: str | None = None) -> ReducedRun:
    """Import pab-opto files into a ReducedRun; files of the same incidence (a transmission
    and a reflection file) are merged.  Angles are turned into our frame (up at phi = 90)
    with phi + 90 - upphi, as pabopto2bsdf does."""
    paths = [pathlib.Path(p) for p in ([paths] if isinstance(paths, (str, pathlib.Path)) else paths)]
    if not paths:
        raise ValueError("no pab-opto files given")
    if not (sigma_relative >= 0 and sigma_floor > 0):
        raise ValueError("need sigma_relative >= 0 and sigma_floor > 0 (a fit needs sigma > 0 everywhere)")
    parsed = [parse_pabopto(p) for p in paths]
    groups: dict[tuple[str, float, float], list[_Parsed]] = {}
    for p in parsed:
        groups.setdefault(p.face_incidence, []).append(p)
    incidences, warnings = [], []
    for (face, t_in, p_in), members in sorted(groups.items(), key=lambda g: (g[0][0] != "front", g[0][1:])):
        theta = np.concatenate([m.theta for m in members])
        phi = np.concatenate([(m.phi + 90.0 - m.up_phi) % 360.0 for m in members])
        if face == "back":                     # into the back face's frame (module docstring)
            theta, phi = other_face_angles_deg(theta, phi)
        value = np.concatenate([m.value for m in members])
        sigma = np.sqrt((sigma_relative * value) ** 2 + sigma_floor ** 2)
        incidences.append(IncidenceBRTF(theta_in_deg=t_in, phi_in_deg=p_in, theta_out_deg=theta, phi_out_deg=phi,
                                        brtf=value, sigma=sigma, face=face))
        for m in members:
            if m.skipped:
                warnings.append(f"{m.path}: {m.skipped} DSF points at theta_out = 90 deg skipped (BSDF undefined)")
    names = {p.sample_name for p in parsed if p.sample_name}
    name = sample_name or (sorted(names)[-1] if names else paths[0].stem)
    meta = {"source": "pab-opto", "files": [str(p) for p in paths],
            "sigma_model": f"assumed: sqrt(({sigma_relative:g} * value)^2 + {sigma_floor:g}^2) 1/sr "
                           f"(pab-opto files carry no uncertainty)",
            "warnings": warnings}
    if len(names) > 1:
        meta["warnings"].append(f"files name different samples {sorted(names)}; using {name!r}")
    return ReducedRun(sample_name=name, incidences=incidences, metadata=meta)
