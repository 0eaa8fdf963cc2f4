"""The measurements that the analysis commands (gonio integrate, fit, export, plot) read:
a reduced file, a raw file (reduced on the way) or pab-opto files from another
goniophotometer, read together so that the transmission and reflection files of one
incidence merge.  Anything else is refused, naming the file and what was expected
(storage.file_kind tells the kinds apart).

This module stands above storage, reduce and export rather than inside storage/: reading
a raw file means reducing it (reduce.pipeline, which reads through storage) and reading
pab-opto files means their importer (export.pabopto), both of which sit above storage."""
from __future__ import annotations

from .brtf import IncidenceBRTF, ReducedRun
from .storage.file_kind import REDUCED, TEXT, InputKindError, file_kind


def _read_one(path, kind: str) -> ReducedRun:
    """The run in a reduced file, or a raw file's, reduced now."""
    if kind == REDUCED:
        from .storage.reduced import read_reduced
        return read_reduced(path)
    from .reduce.pipeline import reduce_run
    return reduce_run(path)[0]


def read_labelled(paths) -> list[tuple[str, list[IncidenceBRTF], list[str]]]:
    """(label, incidences, incomplete) per input: a reduced or raw file labelled by its
    path as given, with all its incidences and what its run left unmeasured (the
    reduction's "incomplete": [] for a finished run); the pab-opto files, read together,
    one entry per incidence labelled by the names of the files that made it.  A malformed
    pab-opto file raises PabOptoFormatError naming the file and the line."""
    # every file's kind, and the text files read, before any HDF5 file is reduced: a bad
    # file is named at once, not after the good ones' work
    kinds = [file_kind(path) for path in paths]
    text_files = [path for path, kind in zip(paths, kinds) if kind == TEXT]
    foreign = []
    if text_files:
        from .export.pabopto import files_by_incidence, read_pabopto
        run = read_pabopto(text_files)
        files_of = files_by_incidence(text_files)
        for inc in run.incidences:
            names = files_of[(inc.face, inc.theta_in_deg, inc.phi_in_deg)]
            foreign.append((", ".join(p.name for p in names), [inc], []))
    out = []
    for path, kind in zip(paths, kinds):
        if kind != TEXT:
            run = _read_one(path, kind)
            out.append((str(path), run.incidences, list(run.metadata.get("incomplete", []))))
    return out + foreign


def read_labelled_incidences(paths) -> list[tuple[str, list[IncidenceBRTF]]]:
    """(label, incidences) per input, as read_labelled reads them."""
    return [(label, incs) for label, incs, _ in read_labelled(paths)]


def read_run(paths) -> ReducedRun:
    """One run: from one reduced or raw file, or from pab-opto files (all of them text)."""
    kinds = [file_kind(p) for p in paths]
    if len(paths) == 1 and kinds[0] != TEXT:
        return _read_one(paths[0], kinds[0])
    for path, kind in zip(paths, kinds):
        if kind != TEXT:
            raise InputKindError(f"{path} is a {kind} file, which is read alone; expected one reduced or raw "
                                 f"file, or pab-opto text files")
    from .export.pabopto import read_pabopto
    return read_pabopto(paths)
