"""Quiet, clear failures (docs/reliability.md): a Ctrl-C ends a command with one line
saying what was saved and exit status 130, no traceback; the bus libraries' floods of
log lines are shown once each, with one line saying how often they came."""
import io
import logging
import signal
import socket
import subprocess
import sys

from gonio.log_floods import library_logs_summarised

from ..cli_in_process import gonio


def test_ctrl_c_during_a_measurement_says_what_the_raw_file_keeps(tmp_path):
    # the person at the rig presses Ctrl-C once the dark is measured
    p = subprocess.Popen([sys.executable, "-m", "gonio.cli", "measure", "--sample", "lambert", "--theta-in", "0,30",
                          "--strategy", "uniform", "--spacing", "30", "-o", "run.h5"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = []
    for line in p.stderr:
        seen.append(line)
        if line.startswith("reference beam"):
            p.send_signal(signal.SIGINT)
            break
    rest = p.stderr.read()
    p.wait(timeout=120)
    err = "".join(seen) + rest
    # 130 as the shell reports it: Python may end by the signal itself when the interrupt
    # came inside a C extension's import (CPython's _Py_UnhandledKeyboardInterrupt)
    assert p.returncode in (130, -signal.SIGINT), (p.returncode, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    said = [line for line in err.splitlines() if line.startswith("gonio measure: interrupted")]
    assert len(said) == 1 and said[0].startswith("gonio measure: interrupted; run.h5 keeps the "), said
    assert "sweeps measured so far (0 incidences); its plan_status says the run did not finish" in said[0]
    import h5py
    with h5py.File(tmp_path / "run.h5") as f:
        assert f.attrs["plan_status"] != "executed" and len(f["dark"]) > 0


def test_ctrl_c_in_a_reduction_leaves_the_old_output_as_it_was(tmp_path, monkeypatch):
    import gonio.reduce.pipeline as pipeline

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "reduce_run", interrupted)
    (tmp_path / "raw.h5").write_bytes(b"raw")
    (tmp_path / "brtf.h5").write_bytes(b"yesterday's reduction")
    r = gonio("reduce", "raw.h5", "-o", "brtf.h5", "--force", cwd=tmp_path)
    assert r.returncode == 130, r.stderr
    assert r.stderr == "gonio reduce: interrupted; brtf.h5 was not written (an existing file is as it was)\n"
    assert (tmp_path / "brtf.h5").read_bytes() == b"yesterday's reduction"


def test_a_flood_of_one_library_message_is_shown_once_and_counted():
    out = io.StringIO()
    log = logging.getLogger("can.interfaces.socketcand.socketcand")
    with library_logs_summarised(out):
        for _ in range(300):
            log.warning("Got incomplete message => waiting for more data")
        for k in range(40):
            log.warning(f"Invalid Frame: < frame 601 {k}.000 4300605003000000 >")
        logging.getLogger("canopen.sdo.client").error("No SDO response received")
    lines = out.getvalue().splitlines()
    assert lines == ["can.interfaces.socketcand.socketcand: Got incomplete message => waiting for more data",
                     "can.interfaces.socketcand.socketcand: Invalid Frame: < frame 601 0.000 4300605003000000 >",
                     "canopen.sdo.client: No SDO response received",
                     "can.interfaces.socketcand.socketcand: 'Got incomplete message => waiting for more data' "
                     "299 more times (shown once)",
                     "can.interfaces.socketcand.socketcand: 'Invalid Frame' 39 more times (shown once)"], lines
    assert log.propagate is True and not logging.getLogger("can").handlers, "the loggers are left as they were"


def test_a_gateway_that_is_down_costs_a_few_lines_not_thousands():
    with socket.socket() as s:              # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # python-can's socketcand client retries the connection for 10 s, logging every attempt
    r = gonio("status", "--bus", f"socketcand://127.0.0.1:{port}")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) <= 5, lines
    assert any("'Failed to connect to server'" in x and "more times (shown once)" in x for x in lines), lines
    assert "Traceback" not in r.stderr
