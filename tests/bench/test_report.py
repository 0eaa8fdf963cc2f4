"""bench/report.py renders docs/benchmarks.md from results files: figures in the tables,
met / not met with the measured figure and the cause, missing and partial studies named."""
import importlib.util
import json
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location("bench_report", REPO / "bench" / "report.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


STAMP = {"date": "2026-12-14 01:00 UTC", "commit": "abcdef123456",
         "machine": {"cpu": "Test CPU 9000", "cpus": 2, "python": "3.11.7", "numpy": "2.4.6", "scipy": "1.17.1",
                     "system": "Linux 6", "load_average": [1.0, 1.0, 1.0]}}


def write(d: pathlib.Path, name: str, body: dict) -> None:
    (d / f"{name}.json").write_text(json.dumps({"study": name, **STAMP, **body}))


@pytest.fixture
def page(tmp_path, report):
    res = tmp_path / "bench" / "results"
    res.mkdir(parents=True)
    write(res, "throughput", {
        "title": "Acquisition throughput over classic CAN at 1 Mbit/s", "target": ">= 2000 samples/s",
        "target_met": False, "cause": "the bus saturates at 99 %", "quick": False,
        "rows": [{"rate_hz": 2000, "actual_rate_hz": 2000.0, "samples": 1000000, "lost": 0, "bus_load": 0.46900755},
                 {"rate_hz": 5000, "actual_rate_hz": 5000.0, "samples": 1000000, "lost": 13810, "bus_load": 1.0}],
        "summary": {"highest_loss_free_rate_hz": 1876.54321, "confirmed_samples": 1000000,
                    "bus_load_at_that_rate": 0.43}})
    (res / "throughput.png").write_bytes(b"png")
    write(res, "registration", {
        "title": "Registration: sweeps", "target": "|up - down| <= 0.01 deg at 20 deg/s", "target_met": True,
        "table": [{"feature": "beam", "velocity_deg_s": 20.0, "offset_deg": 0.000825540281}],
        "summary": {"worst_offset_at_20_deg_s": 0.0070212818}})
    write(res, "speed_vs_error", {
        "title": "Speed against error", "target": "see the targets", "target_met": False,
        "rows": [{"sample": "honeycomb", "theta_in_deg": 0.0, "strategy": "adaptive", "params": {"threshold": 0.05},
                  "rig_s": 123.456789, "points": 4321, "tau_error_rel": 0.0123456, "brtf_log_rms": 0.0456789,
                  "cpu_s": 2.5}],
        "targets": {"honeycomb_fifth": {"met": False, "measured": "0.31 of the uniform rig time",
                                        "cause": "the peak raster dominates"},
                    "aerogel_60s": {"met": True, "measured": "41 s", "cause": ""}}})
    # partial: no target, no stamp, its runs under another key than the report expects
    (res / "sim_speed.json").write_text(json.dumps({"study": "sim_speed", "title": "Simulator speed",
                                                    "results": [{"sample": "aerogel", "wall_s": 3.75321}]}))
    (res / "reduction_scaling.json").write_text("{not json")
    write(res, "extra_study", {"title": "An extra study", "target": "t", "target_met": True,
                               "points": [{"n": 10, "time_s": 0.123456789, "nested": {"a": 1}}]})
    out = tmp_path / "docs" / "benchmarks.md"
    report.write_report(res, out)
    return out.read_text()


def section(page: str, heading: str) -> str:
    start = page.index(heading)
    end = page.find("\n## ", start + 1)
    return page[start:end if end > 0 else None]


def test_header_says_how_to_rerun(page):
    assert "`make bench`" in page and "`BENCH_QUICK=1 make bench`" in page


def test_tables_carry_the_figures_and_the_stamp(page):
    s = section(page, "## 1. Acquisition throughput")
    assert "| 2000 | 2000 | 1000000 | 0 | 46.9 |" in s  # bus load in %, 4 significant digits
    assert "| 5000 | 5000 | 1000000 | 13810 | 100 |" in s
    assert "Test CPU 9000" in s and "2026-12-14 01:00 UTC" in s and "`abcdef123456`" in s
    assert "![Acquisition throughput over classic CAN at 1 Mbit/s](../bench/results/throughput.png)" in s
    r = section(page, "## 2. Registration")
    assert "| beam | 20 | 0.8255 |" in r  # offset in mdeg


def test_met_and_not_met_with_measured_figure_and_cause(page):
    s = section(page, "## 1. Acquisition throughput")
    assert "**Target not met.**" in s
    assert "1877 samples/s without loss over 1000000 samples" in s
    assert "Cause: the bus saturates at 99 %." in s
    r = section(page, "## 2. Registration")
    assert "**Target met.**" in r and "7.02 mdeg" in r
    assert "*Plot `../bench/results/registration.png` missing.*" in r


def test_speed_vs_error_rendered_generically(page):
    s = section(page, "## 3. Speed against error")
    assert "- `honeycomb_fifth`: **not met**; measured 0.31 of the uniform rig time; cause: the peak raster dominates." in s
    assert "- `aerogel_60s`: met; measured 41 s." in s
    assert "**Target not met.** Cause: per target, below." in s
    assert "| honeycomb | 0 | adaptive | threshold=0.05 | 123.5 | 4321 | 1.235 | 0.04568 | 2.5 |" in s


def test_missing_partial_and_unreadable_studies_are_named(page):
    assert "**Not run yet**: no `coverage.json`" in section(page, "## 4. ")
    assert "**Results file unreadable**: `reduction_scaling.json`" in section(page, "## 5. ")
    s = section(page, "## 6. Simulator speed")
    assert "Target: not stated in the results file." in s
    assert "**Target met: not stated**" in s
    assert "lacks: target, target_met, date, commit, machine" in s
    assert "`runs` missing from the results file" in s
    assert "### results" in s and "| aerogel | 3.753 |" in s  # the generic fallback
    summary = page[:page.index("\n## ")]
    assert "| 4 | Uncertainty that means what it says | not run yet |" in summary
    assert "| 1 | Acquisition throughput over classic CAN at 1 Mbit/s | not met |" in summary


def test_unknown_study_gets_a_generic_table(page):
    s = section(page, "## An extra study")
    assert "| n | time_s | nested.a |" in s and "| 10 | 0.1235 | 1 |" in s


def test_number_format(report):
    assert report.fmt(0.000825540281) == "8.255e-4"
    assert report.fmt(1234567.0) == "1.235e6"
    assert report.fmt(3.0) == "3" and report.fmt(None) == "-" and report.fmt(True) == "yes"
    assert report.fmt(0.123456789) == "0.1235"


def test_coverage_per_sample_table(tmp_path, report):
    write(tmp_path, "coverage", {
        "title": "Coverage", "target": "93-97 %", "target_met": False, "quick": True,
        "target_met_per_sample": {"lambert": True, "clear": False},
        "summary": {"lambert": {"runs": 100, "failed": 0, "truth": 0.812345, "coverage_2sigma": 0.95,
                                "coverage_sigma": 0.0218, "pull_rms": 1.02,
                                "term_median": {"sigma_statistical": 1.2e-4}},
                    "clear": {"runs": 100, "failed": 100}}})
    text = report.render(tmp_path, tmp_path)
    s = section(text, "## 4. Coverage")
    assert "| lambert | 100 | 0 | 0.8123 | 95 | 2.18 | 1.02 |" in s
    assert "| clear | 100 | 100 | - | - | - | - |" in s
    assert "Per sample: lambert met, clear not met." in s
    assert "within 2 sigma: lambert 95 %." in s and "Cause: quick run" in s
    assert "| lambert | 1.2e-4 |" in s


def test_committed_page_is_generated_from_the_committed_results(report):
    """docs/benchmarks.md is what bench/report.py makes of bench/results: regenerate it
    (`make bench-report`) whenever a results file changes."""
    page = REPO / "docs" / "benchmarks.md"
    assert page.read_text() == report.render(REPO / "bench" / "results", page.parent), \
        "docs/benchmarks.md is stale: run `make bench-report`"
