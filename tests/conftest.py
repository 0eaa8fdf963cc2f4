"""Shared pytest set-up.

In CI (CI=true) a test that cannot run is a failure, not a skip: a missing tool or
library must break the build rather than quietly shrink the test suite.
"""
import os

# before numpy loads: one BLAS thread, as make exports and as gonio.cli sets for itself.
# The CLI tests call it in this interpreter, where threaded BLAS would make small calls
# crawl on a busy few-core machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402

from .support import make_rig

IN_CI = os.environ.get("CI", "").lower() == "true"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped in CI, which counts as a failure: {report.longrepr}"

@pytest.fixture
def rig():
    """(network, node, frames): canopen master, RemoteNode 0x10 with the EDS, frame log.
    The rig's clock runs free: motions complete while the host waits."""
    net, node, frames = make_rig()
    try:
        yield net, node, frames
    finally:
        net.disconnect()


@pytest.fixture
def manual_rig():
    """Like rig, but virtual time passes only to carry frames and on bus.advance()."""
    net, node, frames = make_rig(clock="manual")
    try:
        yield net, node, frames
    finally:
        net.disconnect()
