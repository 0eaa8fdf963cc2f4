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
             timeout: float = 1800.0) -> subprocess.CompletedProcess:
    """Run a Radiance binary; raises RadianceToolError on a non-zero exit status."""
    cmd = [str(tool(name)), *(str(a) for a in args)]
    try:
        proc = subprocess.run(cmd, input=input_text, capture_output=True, text=True, cwd=cwd,
                              env=environment(extra_raypath), timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise RadianceToolError(f"{name} did not finish within {timeout:g} s: {' '.join(cmd)}") from exc
    if proc.returncode != 0:
        raise RadianceToolError(f"{name} failed with status {proc.returncode}: {' '.join(cmd)}\n{proc.stderr.strip()}")
    return proc


def have_radiance() -> bool:
    """True when the Radiance binaries can be found."""
    try:
        radiance_dirs()
    except RadianceToolError:
        return False
    return shutil.which(str(tool("rcalc"))) is not None
