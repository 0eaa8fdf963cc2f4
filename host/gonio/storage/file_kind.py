"""Which kind of measurement input a file is: one of the project's HDF5 files (reduced or
raw, told apart by their format attribute) or a text file (pab-opto files from another
goniophotometer, which their own reader checks line by line).  An HDF5 file of any other
kind, or one cut short, is refused here, naming the file and what was expected."""
from __future__ import annotations

from pathlib import Path

from .hdf5_open import has_signature, open_hdf5
from .raw import FORMAT as RAW_FORMAT, FORMATS_READ as RAW_FORMATS
from .reduced import FORMAT as REDUCED_FORMAT, FORMATS_READ as REDUCED_FORMATS

REDUCED, RAW, TEXT = "reduced", "raw", "text"
EXPECTED = f"a reduced file ({REDUCED_FORMAT}), a raw file ({RAW_FORMAT}) or pab-opto text files"


class InputKindError(ValueError):
    """A file that is none of the kinds of measurement input."""


def file_kind(path) -> str:
    """REDUCED, RAW or TEXT; FileNotFoundError for a missing file, InputKindError for an
    HDF5 file that cannot be opened or is of another format."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    if not has_signature(p):
        return TEXT
    with open_hdf5(p, EXPECTED, InputKindError) as h:
        fmt = h.attrs.get("format")
    if fmt in REDUCED_FORMATS:
        return REDUCED
    if fmt in RAW_FORMATS:
        return RAW
    raise InputKindError(f"{path} is an HDF5 file of format {fmt!r}; expected {EXPECTED}")
