"""Finding and running Radiance's own binaries.

The pinned pyradiance wheel ships them under pyradiance/bin and their library files
(rayinit.cal, ...) under pyradiance/lib.  We call the binaries directly, never the
Python wrappers (some of them have been wrong), with RAYPATH set to the library and the
binaries first on PATH (bsdf2klems and bsdf2ttree call wrapBSDF).  A tool that fails
raises RadianceToolError with its command line and stderr.
"""
from __future__ import annotations

import functools
import os
import pathlib
import shutil
import subprocess


class RadianceToolError(RuntimeError):
    """A Radiance binary could not be found or failed."""


@functools.lru_cache(maxsize=1)
def radiance_dirs() -> tuple[pathlib.Path, pathlib.Path]:
    """(bin, lib) directories of the Radiance binaries shipped with pyradiance."""
    try:
        import pyradiance
    except ImportError as exc:                       # pragma: no cover - pinned dependency
        raise RadianceToolError("pyradiance is not installed (it is pinned in requirements.lock)") from exc
    root = pathlib.Path(pyradiance.__file__).resolve().parent
    bin_dir, lib_dir = root / "bin", root / "lib"
    if not (bin_dir / "rcalc").exists():
        raise RadianceToolError(f"no Radiance binaries under {bin_dir}")
    return bin_dir, lib_dir


def tool(name: str) -> pathlib.Path:
    """Path of one Radiance binary."""
    bin_dir, _ = radiance_dirs()
    path = bin_dir / name
    if not path.exists():
        raise RadianceToolError(f"Radiance tool {name!r} not found in {bin_dir}")
    return path


def environment(extra_raypath=()) -> dict:
    """Environment for Radiance tools: RAYPATH = extra dirs, '.', the library; PATH with bin first."""
    bin_dir, lib_dir = radiance_dirs()
    env = dict(os.environ)
    env["RAYPATH"] = os.pathsep.join([*(str(p) for p in extra_raypath), ".", str(lib_dir)])
    env["PATH"] = os.pathsep.join([str(bin_dir), env.get("PATH", "")])
    return env


def run_tool(name: str, args, *, input_text: str | None = None, cwd=None, extra_raypath=(),
             timeout: float = 1800.0, binary_output: bool = False) -> subprocess.CompletedProcess:
    """Run a Radiance binary; raises RadianceToolError on a non-zero exit status.
    stdout is text, or bytes with binary_output (pabopto2bsdf writes a binary SIR)."""
    cmd = [str(tool(name)), *(str(a) for a in args)]
    try:
        proc = subprocess.run(cmd, input=None if input_text is None else input_text.encode(),
                              capture_output=True, cwd=cwd, env=environment(extra_raypath), timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise RadianceToolError(f"{name} did not finish within {timeout:g} s: {' '.join(cmd)}") from exc
    stderr = proc.stderr.decode(errors="replace")
    stdout = proc.stdout if binary_output else proc.stdout.decode(errors="replace")
    if proc.returncode != 0:
        raise RadianceToolError(f"{name} failed with status {proc.returncode}: {' '.join(cmd)}\n{stderr.strip()}")
    return subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)


def have_radiance() -> bool:
    """True when the Radiance binaries can be found."""
    try:
        radiance_dirs()
    except RadianceToolError:
        return False
    return shutil.which(str(tool("rcalc"))) is not None


def check_bsdf(path) -> dict:
    """Run Radiance's checkBSDF on an XML file and parse its report:
    {'type': 'Klems_Full', 'components': {'Ext->Int Trans': {'lambertian_percent': 12.6,
    'max_hemispherical_percent': 50.0, 'min_angle_deg': 8.56}, ...},
    'reciprocity_percent': {'Transmission': (min, avg, max), ...}, 'text': the report}."""
    proc = run_tool("checkBSDF", [str(path)])
    text = proc.stdout
    out: dict = {"text": text, "components": {}, "reciprocity_percent": {}}
    section = None
    for line in text.splitlines():
        if line.startswith("Type:"):
            out["type"] = line.split(":", 1)[1].strip()
        elif line.startswith("Component\tLambertian"):
            section = "components"
        elif line.startswith("Component\tReciprocity"):
            section = "reciprocity"
        elif section and "\t" in line:
            name, rest = line.split("\t", 1)
            fields = rest.replace("%", " ").replace("deg", " ").split()
            try:
                nums = [float(f) for f in fields]
            except ValueError:
                continue
            if section == "components" and len(nums) >= 5:
                out["components"][name] = {"lambertian_percent": nums[1], "max_hemispherical_percent": nums[3],
                                           "min_angle_deg": nums[4]}
            elif section == "reciprocity" and len(nums) == 3:
                out["reciprocity_percent"][name] = tuple(nums)
    if "type" not in out:
        raise RadianceToolError(f"checkBSDF gave no report for {path}:\n{text}\n{proc.stderr}")
    return out


_DIRECT_HEMI_SCRIPT = r"""
import json, sys
import pyradiance.bsdf as b
req = json.loads(sys.stdin.read())
sd = b.load_file(req["path"])
flags = {"transmission": b.SAMPLE_ALL & ~b.SAMPLE_R, "reflection": b.SAMPLE_ALL & ~b.SAMPLE_T,
         "all": b.SAMPLE_ALL}[req["component"]]
print(json.dumps([b.direct_hemi(sd, float(t), float(p), flags) for t, p in req["directions"]]))
"""


def direct_hemispherical(path, theta_phi_deg, component: str = "transmission") -> list[float]:
    """Directional-hemispherical values of a BSDF XML file by Radiance's own BSDF library
    (SDdirectHemi through pyradiance's binding), for incident directions (theta, phi) in
    Radiance's BSDF frame, degrees.  Runs in a separate process: the binding has crashed
    when several files were loaded into one process."""
    import json
    import sys
    if component not in ("transmission", "reflection", "all"):
        raise ValueError(f"component must be transmission, reflection or all, got {component!r}")
    req = json.dumps({"path": str(path), "component": component,
                      "directions": [[float(t), float(p)] for t, p in theta_phi_deg]})
    proc = subprocess.run([sys.executable, "-c", _DIRECT_HEMI_SCRIPT], input=req, capture_output=True, text=True,
                          env=environment(), timeout=600)
    if proc.returncode != 0:
        raise RadianceToolError(f"Radiance's BSDF library could not evaluate {path}: {proc.stderr.strip()}")
    return [float(v) for v in json.loads(proc.stdout)]
