"""A box room behind a window of a BSDF file, rendered with Radiance's rtrace: what a
daylight simulation does with the file, as a check of it (the tests, bench study 7) and
for a user checking a file.

    result = room_transmission("sample_tt.xml", theta_in_deg=30, phi_in_deg=0)
    result.tau            # transmitted / incident flux, as Radiance renders it
    result.peak_sample    # the brightest transmitted direction, in the sample frame

The scene (world: X east, Y north, Z up; metres):

- the room: X, Y, Z in [0, size], walls, floor and ceiling grey or black (`reflectance`),
  facing inwards;
- the window: the whole wall Y = 0, a polygon of Radiance's BSDF material with the file,
  its surface normal +Y pointing into the room (Radiance practice: the BSDF's front
  faces the room), its up vector +Z;
- the sun: a distant source of 0.533 deg outside (Y < 0), from the incidence direction.

The sample's measured front faces the outside (docs/exports.md 2): the sample frame is
x = +X, y = +Z (up), z = -Y (the outward normal), so a sample-frame vector (x, y, z) is
the world vector x X + y Z - z Y.  The back face's own frame (gonio.brtf) is that turned
180 deg about y: (x, y, z)_back -> -x X + y Z + z Y.  Lit from the back, the sun
shines from Y > 0 and the room lies outside, Y in [-size, 0], so that light from the
back face through the window is what its sensors see.

Flux.  The incident irradiance is Radiance's (rtrace -I, direct only) on a sensor just
outside the window facing the sun's side.  The transmitted irradiance is that of a
sensor 1 mm behind the window, facing it: rtrace traces rays from the sensor along a
quadrature of its hemisphere, E = sum L w (sensor_quadrature: the centres of an n x n
Shirley-Chiu grid, equal projected solid angle pi / n^2 each, for a tensor tree; Gauss
nodes inside every patch for a Klems matrix), with -ab 0 (the window's light is the sun
seen through the BSDF) and -ss 0 (no jitter of the BSDF lookups): the exact integral of
a piecewise-constant file whose cells hold whole quadrature cells, deterministic, fast.  The
brightest ray is the transmitted peak.  room_irradiance() instead asks Radiance's own
hemisphere sampling (rtrace -I -ab 1 -aa 0 -ad N) for the same irradiance, as a second
opinion on smooth data; on peaked data its Monte-Carlo error is large unless the aBSDF
material takes the peak as specular.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import tempfile

import numpy as np

from .radiance_tools import RadianceToolError, run_tool

SUN_DIAMETER_DEG = 0.533
SUN_RADIANCE = 1.0e6            # W/(m2 sr) per channel; E_in = L Omega cos(theta_in) ~ 68 W/m2 at normal incidence
SENSOR_OFFSET_M = 1e-3

_X, _Y, _Z = np.eye(3)


def world_from_sample(v, face: str = "front") -> np.ndarray:
    """World vectors of sample-frame vectors (..., 3) of the lit face."""
    v = np.asarray(v, dtype=float)
    if face == "front":
        return v[..., 0:1] * _X + v[..., 1:2] * _Z - v[..., 2:3] * _Y
    if face == "back":
        return -v[..., 0:1] * _X + v[..., 1:2] * _Z + v[..., 2:3] * _Y
    raise ValueError(f"face {face!r}: expected 'front' or 'back'")


def sample_from_world(v, face: str = "front") -> np.ndarray:
    v = np.asarray(v, dtype=float)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    if face == "front":
        return np.stack([x, z, -y], axis=-1)
    if face == "back":
        return np.stack([-x, z, y], axis=-1)
    raise ValueError(f"face {face!r}: expected 'front' or 'back'")


def _unit(theta_deg: float, phi_deg: float) -> np.ndarray:
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


def room_scene(bsdf_path, *, size: float = 3.0, reflectance: float = 0.0, material: str = "BSDF",
               side: float = 1.0) -> str:
    """The room and its window as Radiance scene text (see the module docstring); with
    side -1 the room lies outside (Y < 0), for light from the back face through the
    window (the sun then shines from Y > 0, where no room walls may shade it)."""
    if material not in ("BSDF", "aBSDF"):
        raise ValueError(f"material must be BSDF or aBSDF, got {material!r}")
    if not (0.0 <= reflectance < 1.0):
        raise ValueError(f"wall reflectance must be in [0, 1), got {reflectance}")
    s = float(size)
    r = float(reflectance)

    def poly(mat, name, pts):
        if side < 0 and name != "window":       # mirrored through Y = 0, vertex order reversed: normals inwards
            pts = [(x, -y, z) for x, y, z in reversed(pts)]
        flat = "  ".join(f"{x:g} {y:g} {z:g}" for x, y, z in pts)
        return f"{mat} polygon {name}\n0\n0\n{3 * len(pts)}  {flat}\n\n"

    text = (f"void plastic room_wall\n0\n0\n5 {r:g} {r:g} {r:g} 0 0\n\n"
            f"void {material} window_bsdf\n6 0 {pathlib.Path(bsdf_path).name} 0 0 1 .\n0\n0\n\n")
    # the window's normal (right-hand order of its vertices) points into the room, +Y
    text += poly("window_bsdf", "window", [(0, 0, 0), (0, 0, s), (s, 0, s), (s, 0, 0)])
    # the room's other faces, normals inwards
    text += poly("room_wall", "far_wall", [(0, s, 0), (s, s, 0), (s, s, s), (0, s, s)])
    text += poly("room_wall", "floor", [(0, 0, 0), (s, 0, 0), (s, s, 0), (0, s, 0)])
    text += poly("room_wall", "ceiling", [(0, 0, s), (0, s, s), (s, s, s), (s, 0, s)])
    text += poly("room_wall", "west_wall", [(0, 0, 0), (0, s, 0), (0, s, s), (0, 0, s)])
    text += poly("room_wall", "east_wall", [(s, 0, 0), (s, 0, s), (s, s, s), (s, s, 0)])
    return text


def sun_scene(theta_in_deg: float, phi_in_deg: float, face: str = "front") -> tuple[str, np.ndarray]:
    """(scene text, world direction toward the sun) for an incidence in the lit face's frame."""
    if not (0.0 <= theta_in_deg < 90.0):
        raise ValueError(f"theta_in {theta_in_deg} deg: expected 0 <= theta_in < 90")
    d = world_from_sample(_unit(theta_in_deg, phi_in_deg), face)
    L = SUN_RADIANCE
    text = (f"void light solar\n0\n0\n3 {L:g} {L:g} {L:g}\n\n"
            f"solar source sun\n0\n0\n4 {d[0]:.12g} {d[1]:.12g} {d[2]:.12g} {SUN_DIAMETER_DEG:g}\n\n")
    return text, d


def world_from_radiance(v) -> np.ndarray:
    """World vectors of vectors in the window's Radiance BSDF frame: z along the window's
    normal (+Y, into the room), y its up vector (+Z), x = y cross z = -X."""
    v = np.asarray(v, dtype=float)
    return -v[..., 0:1] * _X + v[..., 1:2] * _Z + v[..., 2:3] * _Y


def file_basis(bsdf_path) -> str:
    """The angle basis named in a BSDF XML file ("LBNL/Klems Full", "LBNL/Shirley-Chiu", ...)."""
    import re
    m = re.search(r"<AngleBasisName>\s*([^<]+?)\s*</AngleBasisName>|<AngleBasis>\s*([^<]+?)\s*</AngleBasis>",
                  pathlib.Path(bsdf_path).read_text(errors="replace"))
    return (m.group(1) or m.group(2)) if m else ""


def sensor_quadrature(basis: str, side: float, n_grid: int = 256, klems_sub: int = 4
                      ) -> tuple[np.ndarray, np.ndarray]:
    """(directions (M, 3) of the transmitted light in the Radiance BSDF frame on the
    side z * side > 0, weights (M,) of projected solid angle summing to pi) for the
    sensor: for a Klems file Gauss nodes inside every patch (klems_basis.patch_nodes),
    so the piecewise-constant matrix is integrated exactly; otherwise the centres of an
    n_grid x n_grid Shirley-Chiu grid (equal projected solid angles), whose cells nest in
    a tensor tree's leaves when n_grid is a multiple of 2^depth."""
    if basis.startswith("LBNL/Klems Full"):
        from .klems_basis import patch_nodes, patches
        idx, vecs, wts = patch_nodes(klems_sub)
        lam = patches()["projected_solid_angle"][idx]
        return vecs * np.array([1.0, 1.0, side]), wts * lam
    from ..bsdf.disk_square import square_to_disk
    i, j = np.meshgrid(np.arange(n_grid), np.arange(n_grid), indexing="ij")
    dx, dy = square_to_disk((i.ravel() + 0.5) / n_grid, (j.ravel() + 0.5) / n_grid)
    dz = side * np.sqrt(np.clip(1.0 - dx * dx - dy * dy, 0.0, 1.0))
    return np.stack([dx, dy, dz], axis=-1), np.full(dx.size, math.pi / n_grid ** 2)


@dataclasses.dataclass
class RoomResult:
    tau: float                     # transmitted / incident flux
    e_in: float                    # W/m2 on the window, outside (one channel: the files are grey)
    e_out: float                   # W/m2 on the sensor behind the window
    peak_sample: np.ndarray        # (3,) brightest transmitted direction, lit face's sample frame
    peak_world: np.ndarray         # (3,) the same in the world
    peak_landing: tuple            # (surface name, (X, Y, Z)) where the peak ray from the window centre lands
    directions_sample: np.ndarray  # (M, 3) transmitted directions of the rays, sample frame
    radiance: np.ndarray           # (M,) W/(m2 sr) toward the sensor along each
    n_grid: int
    command: list

    def to_dict(self) -> dict:
        return {"tau": self.tau, "e_in": self.e_in, "e_out": self.e_out, "peak_sample": self.peak_sample.tolist(),
                "peak_world": self.peak_world.tolist(), "peak_landing": [self.peak_landing[0],
                                                                          list(self.peak_landing[1])],
                "n_grid": self.n_grid}


def landing_point(origin, direction, size: float = 3.0, side: float = 1.0) -> tuple[str, tuple]:
    """Where a ray from `origin` inside the room (or across the window plane) first meets
    the room's far wall, side walls, floor or ceiling (the room at Y * side > 0)."""
    o, d = np.asarray(origin, float), np.asarray(direction, float)
    best = (math.inf, "none")
    planes = [("far_wall", 1, side * size), ("window_wall", 1, 0.0), ("west_wall", 0, 0.0), ("east_wall", 0, size),
              ("floor", 2, 0.0), ("ceiling", 2, size)]
    for name, axis, value in planes:
        if abs(d[axis]) < 1e-12:
            continue
        t = (value - o[axis]) / d[axis]
        if t > 1e-9 and t < best[0]:
            best = (t, name)
    t, name = best
    p = o + t * d
    return name, tuple(float(x) for x in p)


def _rtrace(args, text: str, cwd) -> np.ndarray:
    proc = run_tool("rtrace", args, input_text=text, cwd=cwd, timeout=900)
    vals = np.array(proc.stdout.split(), dtype=float)
    if vals.size % 3:
        raise RadianceToolError(f"rtrace gave {vals.size} numbers, expected RGB triples: {proc.stderr.strip()}")
    return vals.reshape(-1, 3)


def _octree(tmp: pathlib.Path, bsdf_path, theta_in_deg, phi_in_deg, face, size, reflectance, material):
    bsdf_path = pathlib.Path(bsdf_path).resolve()
    if not bsdf_path.exists():
        raise FileNotFoundError(f"BSDF file {bsdf_path} not found")
    (tmp / bsdf_path.name).write_bytes(bsdf_path.read_bytes())
    sun, sun_dir = sun_scene(theta_in_deg, phi_in_deg, face)
    (tmp / "sun.rad").write_text(sun)
    (tmp / "room.rad").write_text(room_scene(bsdf_path, size=size, reflectance=reflectance, material=material,
                                             side=1.0 if face == "front" else -1.0))
    proc = run_tool("oconv", ["sun.rad", "room.rad"], cwd=tmp, binary_output=True)
    (tmp / "room.oct").write_bytes(proc.stdout)
    return sun_dir


def _incident_irradiance(tmp, centre, face) -> float:
    # 1 mm from the window on the sun's side (Y < 0 front lit, Y > 0 back lit), facing the sun's side
    n_out = -_Y if face == "front" else _Y
    p = centre + SENSOR_OFFSET_M * n_out
    e = _rtrace(["-h", "-I", "-ab", "0", "-dj", "0", "room.oct"],
                f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g} {n_out[0]:g} {n_out[1]:g} {n_out[2]:g}\n", tmp)
    return float(e[0, 1])


def room_transmission(bsdf_path, theta_in_deg: float, phi_in_deg: float = 0.0, *, face: str = "front",
                      n_grid: int = 256, size: float = 3.0, reflectance: float = 0.0) -> RoomResult:
    """Transmitted / incident flux and the transmitted peak of a window of the file, by
    rtrace (see the module docstring)."""
    if n_grid < 4:
        raise ValueError(f"n_grid must be >= 4, got {n_grid}")
    centre = np.array([0.5 * size, 0.0, 0.5 * size])
    side = 1.0 if face == "front" else -1.0          # Radiance z of the transmitted light
    v_rad, weights = sensor_quadrature(file_basis(bsdf_path), side, n_grid)
    out_world = world_from_radiance(v_rad)           # where the transmitted light goes
    into = side * _Y
    with tempfile.TemporaryDirectory(prefix="gonio-room-") as tmp:
        tmp = pathlib.Path(tmp)
        _octree(tmp, bsdf_path, theta_in_deg, phi_in_deg, face, size, reflectance, "BSDF")
        e_in = _incident_irradiance(tmp, centre, face)
        # the sensor behind the window looks back at it, against the light
        p = centre + SENSOR_OFFSET_M * into
        lines = "".join(f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g} {-d[0]:.9g} {-d[1]:.9g} {-d[2]:.9g}\n"
                        for d in out_world)
        args = ["-h", "-ab", "0", "-ss", "0", "-dj", "0", "-lr", "4", "-lw", "1e-9", "room.oct"]
        rgb = _rtrace(args, lines, tmp)
    L = rgb[:, 1]
    e_out = float(np.sum(L * weights))
    k = int(np.argmax(L))
    peak_world = out_world[k]
    return RoomResult(tau=e_out / e_in if e_in > 0 else float("nan"), e_in=e_in, e_out=e_out,
                      peak_sample=sample_from_world(peak_world, face), peak_world=peak_world,
                      peak_landing=landing_point(centre, peak_world, size, side),
                      directions_sample=sample_from_world(out_world, face), radiance=L, n_grid=n_grid,
                      command=["rtrace", *args])


def room_irradiance(bsdf_path, theta_in_deg: float, phi_in_deg: float = 0.0, *, face: str = "front",
                    ambient_divisions: int = 2048, material: str = "BSDF", size: float = 3.0,
                    sensors: int = 3) -> float:
    """Transmitted / incident flux by Radiance's own hemisphere sampling: rtrace -I
    -ab 1 -aa 0 -ad N -as 0 on `sensors` points 1 mm behind the window, averaged."""
    centre = np.array([0.5 * size, 0.0, 0.5 * size])
    with tempfile.TemporaryDirectory(prefix="gonio-room-") as tmp:
        tmp = pathlib.Path(tmp)
        _octree(tmp, bsdf_path, theta_in_deg, phi_in_deg, face, size, 0.0, material)
        e_in = _incident_irradiance(tmp, centre, face)
        into = _Y if face == "front" else -_Y
        offsets = np.linspace(-0.3, 0.3, sensors) if sensors > 1 else np.zeros(1)
        lines = ""
        for off in offsets:
            p = centre + off * _X + SENSOR_OFFSET_M * into
            lines += f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g} {-into[0]:g} {-into[1]:g} {-into[2]:g}\n"
        e = _rtrace(["-h", "-I", "-ab", "1", "-aa", "0", "-ad", str(int(ambient_divisions)), "-as", "0",
                     "-lw", "1e-7", "-dj", "0", "room.oct"], lines, tmp)
    return float(e[:, 1].mean() / e_in)
