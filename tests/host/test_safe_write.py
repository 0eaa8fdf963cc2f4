"""Nothing measured is destroyed (docs/reliability.md): every command that writes refuses
an existing output without --force and its own input even with it, checks that it can
write before it works, and writes through a temporary file renamed into place, so a
crash leaves the old file or the new one, never half of one."""
import json
import os

import pytest

from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like
from gonio.storage.reduced import read_reduced, write_reduced
from gonio.storage.safe_write import OutputError, check_output, replaced_atomically, write_text

from ..cli_in_process import gonio

PRECIOUS = b"precious: hours of a 1 kW lamp and moving arms"


@pytest.fixture
def reduced(tmp_path):
    """A small reduced file (synthetic aerogel-like data at theta_in 0 and 30)."""
    run = synthetic_run(aerogel_like().brtf, [0, 30], rng=2, azimuth_step_deg=30.0, sample_name="aerogel-like")
    path = tmp_path / "run.h5"
    write_reduced(path, run)
    return path


def _left_over(directory):
    """Temporary files a write left behind."""
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".part") or p.name.startswith(".gonio-"))


# -- the two halves, as the writers use them -------------------------------------------------

def test_a_write_that_fails_half_way_leaves_the_old_file_whole(tmp_path):
    path = tmp_path / "fit.json"
    path.write_bytes(PRECIOUS)
    with pytest.raises(OSError, match="disk full"):
        with replaced_atomically(path) as tmp:
            tmp.write_text('{"half": ')
            raise OSError(28, "disk full")
    assert path.read_bytes() == PRECIOUS
    assert _left_over(tmp_path) == [], "the temporary file is removed"


def test_a_finished_write_replaces_the_file_whole_with_its_mode(tmp_path):
    path = tmp_path / "plan.json"
    path.write_bytes(PRECIOUS)
    os.chmod(path, 0o640)
    write_text(path, "new\n")
    assert path.read_text() == "new\n" and (path.stat().st_mode & 0o777) == 0o640
    fresh = write_text(tmp_path / "fresh.json", "{}\n")
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~_umask(), "a new file gets the mode any new file gets"
    assert _left_over(tmp_path) == []


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_reduced_file_is_written_whole_or_not_at_all(reduced, tmp_path, monkeypatch):
    before = reduced.read_bytes()
    run = read_reduced(reduced)
    import h5py
    real = h5py.Group.create_dataset
    calls = []

    def dying(self, *a, **k):            # the disk fills up in the middle of the file
        calls.append(a[0])
        if len(calls) == 7:
            raise OSError(28, "No space left on device")
        return real(self, *a, **k)

    monkeypatch.setattr(h5py.Group, "create_dataset", dying)
    with pytest.raises(OSError, match="No space left"):
        write_reduced(reduced, run)
    assert reduced.read_bytes() == before, "the old reduced file is untouched"
    assert _left_over(tmp_path) == []


@pytest.mark.parametrize("where, expected", [
    ("/proc/x.h5", "cannot write in /proc"),
    ("/sys/x.h5", "cannot write in /sys"),
])
def test_an_output_where_nothing_can_be_written_is_refused(where, expected):
    with pytest.raises(OutputError, match=expected):
        check_output(where)


def test_the_same_file_by_another_name_is_still_an_input(tmp_path):
    (tmp_path / "run.h5").write_bytes(PRECIOUS)
    os.link(tmp_path / "run.h5", tmp_path / "hard.h5")
    os.symlink(tmp_path / "run.h5", tmp_path / "soft.h5")
    for name in ("run.h5", "./run.h5", "hard.h5", "soft.h5", "../" + tmp_path.name + "/run.h5"):
        with pytest.raises(OutputError, match="is also an input"):
            check_output(tmp_path / name, force=True, inputs=[tmp_path / "run.h5"])


# -- every command, as a person runs it ------------------------------------------------------

def test_reduce_onto_its_own_raw_file_is_refused_even_with_force(tmp_path):
    (tmp_path / "run.h5").write_bytes(PRECIOUS)
    for extra in ((), ("--force",)):
        r = gonio("reduce", "run.h5", "-o", "run.h5", *extra, cwd=tmp_path)
        assert r.returncode == 2 and "is also an input" in r.stderr and "not even with --force" in r.stderr, r.stderr
    assert (tmp_path / "run.h5").read_bytes() == PRECIOUS


def test_reduce_refuses_an_unwritable_output_before_it_reduces(tmp_path, monkeypatch):
    import gonio.reduce.pipeline as pipeline

    def never(*a, **k):
        raise AssertionError("the reduction ran before the output was checked")

    monkeypatch.setattr(pipeline, "reduce_run", never)
    (tmp_path / "raw.h5").write_bytes(PRECIOUS)
    r = gonio("reduce", "raw.h5", "-o", "/proc/x.h5", cwd=tmp_path)
    assert r.returncode == 2 and "cannot write in /proc" in r.stderr, r.stderr
    (tmp_path / "brtf.h5").write_bytes(PRECIOUS)
    r = gonio("reduce", "raw.h5", "-o", "brtf.h5", cwd=tmp_path)
    assert r.returncode == 2 and "brtf.h5 exists; give --force" in r.stderr, r.stderr
    assert (tmp_path / "brtf.h5").read_bytes() == PRECIOUS


@pytest.mark.parametrize("command", [
    ["fit", "run.h5", "--model", "lambert", "-o", "OUT"],
    ["export", "run.h5", "--format", "csv", "-o", "OUT"],
    ["export", "--format", "radiance-cal", "--fit", "fit.json", "-o", "OUT"],
    ["plan", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0", "-o", "OUT"],
    ["lamp-stability", "run.h5", "-o", "OUT"],
    ["measure", "--sample", "lambert", "--theta-in", "0", "-o", "OUT"],
])
def test_an_existing_output_is_kept_unless_force_and_an_input_always(command, reduced, tmp_path):
    (tmp_path / "fit.json").write_text(json.dumps({"format": "gonio-fit"}))
    (tmp_path / "taken").write_bytes(PRECIOUS)
    r = gonio(*[("taken" if a == "OUT" else a) for a in command], cwd=tmp_path)
    assert r.returncode == 2 and "taken exists; give --force to replace it" in r.stderr, r.stderr
    assert (tmp_path / "taken").read_bytes() == PRECIOUS
    inputs = [a for a in command if a in ("run.h5", "fit.json")]
    for name in inputs:
        before = (tmp_path / name).read_bytes()
        r = gonio(*[(name if a == "OUT" else a) for a in command], "--force", cwd=tmp_path)
        assert r.returncode == 2 and "is also an input" in r.stderr, r.stderr
        assert (tmp_path / name).read_bytes() == before


def test_force_replaces_an_export_and_leaves_no_temporary_file(reduced, tmp_path):
    (tmp_path / "points.csv").write_bytes(PRECIOUS)
    r = gonio("export", "run.h5", "--format", "csv", "-o", "points.csv", "--force", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "points.csv").read_text().startswith("theta_in_deg,phi_in_deg")
    assert _left_over(tmp_path) == []


def test_plots_and_pabopto_files_in_a_directory_are_kept_unless_force(reduced, tmp_path):
    r = gonio("plot", "run.h5", "-o", "plots", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    written = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert written and all(n.endswith(".png") for n in written)
    r = gonio("plot", "run.h5", "-o", "plots", cwd=tmp_path)
    assert r.returncode == 2 and f"already holds {len(written)} files of the kind this command writes" in r.stderr
    assert gonio("plot", "run.h5", "-o", "plots", "--force", cwd=tmp_path).returncode == 0
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == written, "no temporary file left"
    # a directory of other files is no obstacle
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "lab-book.txt").write_text("lamp 1 changed\n")
    assert gonio("export", "run.h5", "--format", "pabopto", "-o", "notes", cwd=tmp_path).returncode == 0
    dats = sorted(p for p in (tmp_path / "notes").iterdir() if p.suffix == ".dat")
    r = gonio("export", "run.h5", "--format", "pabopto", "-o", "notes", cwd=tmp_path)
    assert r.returncode == 2 and "give --force" in r.stderr, r.stderr
    # pab-opto files read back and exported into their own directory would replace themselves
    before = dats[0].read_bytes()
    r = gonio("export", *map(str, dats), "--format", "pabopto", "-o", "notes", "--force", cwd=tmp_path)
    assert r.returncode == 2 and "holds the input" in r.stderr and "not even with --force" in r.stderr, r.stderr
    assert dats[0].read_bytes() == before


def test_measure_refuses_its_own_plan_as_output(tmp_path):
    assert gonio("plan", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0", "-o", "p.json",
                 cwd=tmp_path).returncode == 0
    before = (tmp_path / "p.json").read_bytes()
    r = gonio("measure", "--plan", "p.json", "--sample", "lambert", "-o", "p.json", "--force", cwd=tmp_path)
    assert r.returncode == 2 and "is also an input" in r.stderr and "homed" not in r.stderr, r.stderr
    assert (tmp_path / "p.json").read_bytes() == before


def test_the_raw_writer_never_opens_over_an_existing_file(tmp_path):
    from gonio.storage.raw import RawWriter
    path = tmp_path / "run.h5"
    path.write_bytes(PRECIOUS)
    with pytest.raises(FileExistsError, match="give another name, or --force to replace it"):
        RawWriter(path, {})
    assert path.read_bytes() == PRECIOUS
    RawWriter(path, {}, overwrite=True).close()          # gonio measure --force
    assert path.read_bytes() != PRECIOUS
