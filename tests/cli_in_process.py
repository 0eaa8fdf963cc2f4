"""`gonio ARGS...` called in this interpreter, giving back what a subprocess would: exit
code, standard output and standard error.  An interpreter per call costs a second or
more of imports and proves nothing more about the command; the few tests that prove the
entry points work from a fresh interpreter keep their subprocesses.

Each call gets its own stdout and stderr, runs in the given working directory and leaves
the environment as it found it (gonio.cli sets OPENBLAS_NUM_THREADS when imported), so
no call leaks into another test."""
from __future__ import annotations

import contextlib
import dataclasses
import io
import os
from pathlib import Path


@dataclasses.dataclass
class Completed:
    """The parts of subprocess.CompletedProcess the tests read."""
    returncode: int
    stdout: str
    stderr: str


@contextlib.contextmanager
def _environment_kept():
    before = os.environ.copy()
    try:
        yield
    finally:
        for k in set(os.environ) - set(before):
            del os.environ[k]
        for k, v in before.items():
            if os.environ.get(k) != v:
                os.environ[k] = v


def gonio(*args, cwd=None) -> Completed:
    """`gonio ARGS...` (gonio.cli.main), in cwd if given."""
    out, err = io.StringIO(), io.StringIO()
    with _environment_kept(), contextlib.chdir(cwd or Path.cwd()), \
            contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        from gonio.cli import main
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:     # argparse: --help, --version and refused arguments
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return Completed(code, out.getvalue(), err.getvalue())
