"""Exports: Radiance function file, LBNL/WINDOW Klems BSDF XML, Radiance tensor tree,
pab-opto measurement files (and their import), CSV of reduced points, direction lists.
write_export(fmt, out, model=..., run=...) is the entry point of `gonio export`
(formats.py); docs/exports.md is the user's guide."""
from .formats import FORMATS, write_export
from .pabopto import PabOptoFormatError, read_pabopto

__all__ = ["FORMATS", "write_export", "read_pabopto", "PabOptoFormatError"]
