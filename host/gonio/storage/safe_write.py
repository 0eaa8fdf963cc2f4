"""Writing files so that nothing measured is destroyed (docs/reliability.md).

Two halves, used by every command that writes a file:

- check_output, before any work: the output is not one of the command's inputs (never,
  whatever --force says), does not exist unless --force was given, and its directory is
  writable -- found by creating a file there (or in the nearest existing directory above
  it; the writing creates the missing ones), so `-o /proc/x.h5` fails at once and not
  after an hour of reduction.  A command writing into a directory (plot, pab-opto
  export) names the patterns of the files it writes; the directory may not hold such
  files without --force, nor an input among them.
- replaced_atomically, around the writing itself: the content goes to a temporary file
  in the same directory, flushed to the disk and renamed over the target (os.replace),
  so that a crash or a full disk leaves the old file or the new one, never half of one.

The raw file of a running measurement is the exception: it is written in place as it
grows (storage/raw.py), so that an interrupted run keeps what it measured; it is still
never opened over an existing file without --force.
"""
from __future__ import annotations

import contextlib
import fnmatch
import os
import tempfile
from pathlib import Path


class OutputError(ValueError):
    """An output that may not be written (it exists, it is an input, or its directory is
    not writable); says which and what to do."""


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# a temporary file is created private (0600); the file it becomes gets the mode any new
# file would get (0666 less the umask), or the mode of the file it replaces
_NEW_FILE_MODE = 0o666 & ~_umask()


def _same_file(a: Path, b: Path) -> bool:
    """Whether paths a and b name one file (a hard link, a symlink, ./x and x alike)."""
    try:
        return os.path.samefile(a, b)
    except OSError:                      # one of them does not exist (yet)
        return a.resolve() == b.resolve()


def _writable_directory(directory: Path) -> None:
    """OutputError unless a file can be created in `directory` -- or, where it does not
    exist yet, in the nearest directory above it that does (the writing creates the
    rest); nothing is left behind."""
    existing = directory
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"cannot write in {directory}: {existing} is a file, not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=existing, prefix=".gonio-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OutputError(f"cannot write in {directory} ({e.strerror or e}); choose another place "
                          f"for the output") from e


def check_output(path, *, force: bool = False, inputs=(), patterns: tuple[str, ...] | None = None,
                 option: str = "-o") -> Path:
    """The output `path` checked before the work that makes it (module docstring); returns
    it as a Path.  inputs: the command's input files; patterns: for an output directory,
    the names (fnmatch) of the files written into it."""
    out = Path(path)
    inputs = [Path(p) for p in inputs if p is not None]
    if patterns is None:
        for p in inputs:
            if _same_file(out, p):
                raise OutputError(f"{option} {out} is also an input of this command ({p}); an input is never "
                                  f"written over, not even with --force: choose another name")
        if out.is_dir():
            raise OutputError(f"{option} {out} is a directory; expected the name of a file to write")
        if out.exists() and not force:
            raise OutputError(f"{option} {out} exists; give --force to replace it, or another name "
                              f"(nothing already written is replaced unasked)")
        _writable_directory(out.parent)
        return out
    if out.exists() and not out.is_dir():
        raise OutputError(f"{option} {out} is a file; expected a directory to write into")
    for p in inputs:
        if _same_file(out, p.parent) and any(fnmatch.fnmatch(p.name, pat) for pat in patterns):
            raise OutputError(f"{option} {out} holds the input {p}, which this command's output could replace; "
                              f"an input is never written over, not even with --force: choose another directory")
    if out.is_dir() and not force:
        held = sorted(q.name for q in out.iterdir() if any(fnmatch.fnmatch(q.name, pat) for pat in patterns))
        if held:
            raise OutputError(f"{option} {out} already holds {len(held)} files of the kind this command writes "
                              f"({', '.join(held[:3])}{', ...' if len(held) > 3 else ''}); give --force to replace "
                              f"them, or another directory")
    _writable_directory(out)
    return out


@contextlib.contextmanager
def replaced_atomically(path):
    """Yields a temporary path in the directory of `path`; when the block ends without an
    exception, the temporary file (written by the block) is flushed to the disk and
    renamed over `path`; when it raises, the temporary file is removed and `path` is left
    as it was.  Missing directories above `path` are created."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".part")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        try:
            mode = target.stat().st_mode & 0o7777
        except FileNotFoundError:
            mode = _NEW_FILE_MODE
        os.chmod(tmp, mode)
        with open(tmp, "rb+") as fh:      # the content on the disk before the name points at it
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _sync_directory(target.parent)


def _sync_directory(directory: Path) -> None:
    """The rename on the disk too (a directory's fsync; not every file system has one)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text(path, text: str) -> Path:
    """`text` into the file `path`, atomically (replaced_atomically)."""
    path = Path(path)
    with replaced_atomically(path) as tmp:
        tmp.write_text(text)
    return path
