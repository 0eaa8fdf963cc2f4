"""gonio-sim truth: the command line prints the same truth as the Python API."""
import json

from gonio_sim import truth
from gonio_sim.cli import main


def test_truth_json_matches_the_python_api(capsys):
    rc = main(["truth", "--sample", "aerogel", "--theta-in", "30", "--phi-in", "10", "--at", "150", "190",
               "--at", "120", "90", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tau_dh"] == truth.tau_dh("aerogel", 30, 10)
    assert out["rho_dh"] == truth.rho_dh("aerogel", 30, 10)
    inst = truth.instrument_brtf("aerogel", 30, 10, [150, 120], [190, 90])
    assert [d["instrument_brtf_sr"] for d in out["directions"]] == [float(v) for v in inst]
    assert out["singular"][0]["kind"] == "delta"


def test_truth_text_lists_the_parts(capsys):
    assert main(["truth", "--sample", "honeycomb", "--theta-in", "20"]) == 0
    text = capsys.readouterr().out
    assert "tau_dh" in text and "rho_dh" in text and "ring" in text


def test_truth_reports_a_bad_sample_and_fails(capsys):
    assert main(["truth", "--sample", "nothing-like-this", "--theta-in", "0"]) == 2
    assert "unknown sample 'nothing-like-this'" in capsys.readouterr().err


def test_no_subcommand_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "truth" in capsys.readouterr().err
