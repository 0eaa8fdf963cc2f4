"""`gonio view` on the command line: it serves the page at the address it prints, names in the
terminal (and in the file list the page shows) a file it could not read, and refuses a bad
port with a usage error, exit 2, no traceback."""
import json
import socket
import subprocess
import sys
import urllib.request

import pytest

from gonio.brtf import ReducedRun
from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like
from gonio.storage.reduced import write_reduced

from ..cli_in_process import gonio


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli_view") / "small.h5"
    run = synthetic_run(aerogel_like().brtf, [20.0], rng=5, azimuth_step_deg=60.0)
    write_reduced(path, ReducedRun(run.sample_name, run.incidences, run.metadata))
    return path


def test_gonio_view_serves_the_page_and_names_the_file_it_could_not_read(reduced, tmp_path):
    bad = tmp_path / "not_a_run.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n but not really")
    proc = subprocess.Popen([sys.executable, "-m", "gonio.cli", "view", str(reduced), str(bad), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()             # printed once the server listens
        assert "1 of 2 files at http://127.0.0.1:" in line, (line, proc.stderr.read() if proc.poll() else "")
        url = line.split(" at ", 1)[1].split()[0]
        with urllib.request.urlopen(url, timeout=30) as r:
            assert r.status == 200 and b"plotly.min.js" in r.read()
        with urllib.request.urlopen(url + "api/files", timeout=30) as r:
            listed = json.load(r)["files"]
        assert [f["error"] is None for f in listed] == [True, False]
        assert str(bad) in listed[1]["error"]
        with urllib.request.urlopen(url + "api/file/0", timeout=30) as r:
            assert len(json.load(r)["incidences"]) == 1
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    assert f"gonio view: error: {bad}" in err and "Traceback" not in err


@pytest.mark.parametrize("port", ["70000", "-1"])
def test_gonio_view_refuses_a_port_out_of_range(reduced, port):
    r = gonio("view", str(reduced), f"--port={port}")
    assert r.returncode == 2 and f"gonio view: error: --port {port}: expected 0..65535" in r.stderr
    assert "Traceback" not in r.stderr


def test_gonio_view_says_when_the_port_is_taken(reduced):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = gonio("view", str(reduced), "--port", str(port))
    assert r.returncode == 2 and f"gonio view: error: cannot listen on 127.0.0.1:{port}" in r.stderr
    assert "expected a free port" in r.stderr and "Traceback" not in r.stderr
