"""Opening an HDF5 file for reading, with what went wrong said in the file's name: no
such file, not an HDF5 file at all, an HDF5 file cut short (a copy or a write that did
not finish), or one the library cannot open.  The readers of the raw and reduced files
and storage.file_kind open their files through here, so every command names a bad file
the same way."""
from __future__ import annotations

import re
from pathlib import Path

import h5py

# the format signature (HDF5 spec, "Superblock"): at offset 0 or, after a user block, at
# 512, 1024, 2048, ... bytes
SIGNATURE = b"\x89HDF\r\n\x1a\n"
# the smallest superblock (versions 2 and 3): a file shorter than this was cut short
MIN_SUPERBLOCK_BYTES = 48


def has_signature(path) -> bool:
    """Whether `path` starts like an HDF5 file: the signature at one of its offsets, or the
    file shorter than the signature and equal to its beginning (cut inside it)."""
    with open(path, "rb") as fh:
        head = fh.read(len(SIGNATURE))
        if head and SIGNATURE.startswith(head):
            return True
        offset = 512
        while True:
            fh.seek(offset)
            head = fh.read(len(SIGNATURE))
            if len(head) < len(SIGNATURE):
                return False
            if head == SIGNATURE:
                return True
            offset *= 2


def _truncated(path: Path, error: OSError | None) -> str:
    """'truncated ... (N bytes of M)' in the words of the library's message, if it says so."""
    size = path.stat().st_size
    m = re.search(r"stored_eof = (\d+)", str(error or ""))
    return f"{size} bytes of the {int(m.group(1))} it was written with" if m else f"{size} bytes"


def open_hdf5(path, expected: str, error=ValueError) -> h5py.File:
    """`path` opened read-only; FileNotFoundError for a missing file, else `error` naming
    the file, what is wrong with it and `expected` (what the command reads)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    if not has_signature(p):
        raise error(f"{path} is not an HDF5 file; expected {expected}")
    try:
        return h5py.File(p, "r")
    except OSError as e:
        if "truncated" in str(e) or p.stat().st_size < MIN_SUPERBLOCK_BYTES:
            raise error(f"{path} is a truncated HDF5 file ({_truncated(p, e)}): the copy or the writing of it did "
                        f"not finish; expected {expected}") from e
        raise error(f"{path} looks like an HDF5 file but cannot be opened ({e}); expected {expected}") from e
