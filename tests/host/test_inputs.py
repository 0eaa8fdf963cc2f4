"""The measurement reader of the analysis commands: a reduced file as written, a raw file
from the simulated rig reduced on the way, pab-opto files with the transmission and
reflection files of one incidence merged, each labelled as `gonio integrate` prints it;
an HDF5 file of another kind and a text file that is no measurement are refused, naming
the file and what was expected."""
import h5py
import numpy as np
import pytest

from gonio.export.pabopto import PabOptoFormatError, read_pabopto
from gonio.fit.synthetic import synthetic_run
from gonio.inputs import InputKindError, read_labelled_incidences, read_run
from gonio.models.examples import aerogel_like
from gonio.reduce.pipeline import reduce_run
from gonio.scan.uniform import Uniform
from gonio.storage.reduced import write_reduced

from ..hard_cases.rigrun import measure_run

EXPECTED = "expected a reduced file (gonio-reduced/2), a raw file (gonio-raw/2) or pab-opto text files"


@pytest.fixture(scope="module")
def raw_file(tmp_path_factory):
    """The simulated Lambertian diffuser at theta_in 0: six sweeps at 100 samples/s, a few
    thousand points, so that its reduction takes a second."""
    path = tmp_path_factory.mktemp("raw") / "lambert_raw.h5"
    return measure_run(path, "lambert", 0.0, Uniform(spacing_deg=30.0, velocity_deg_s=30.0, rate_hz=100),
                       closing_reference=False)


@pytest.fixture
def reduced_file(tmp_path):
    run = synthetic_run(aerogel_like().brtf, [0, 30], rng=2, azimuth_step_deg=15.0, sample_name="aerogel-like")
    path = tmp_path / "run.h5"
    write_reduced(path, run)
    return path, run


def _pabopto(path, theta_in, phi_in, rows):
    path.write_text(f'#sample_name "foreign"\n#format: theta phi BSDF\n#intheta {theta_in}\n#inphi {phi_in}\n'
                    "#upphi 90\n" + "".join(f"{t} {p} {v}\n" for t, p, v in rows))
    return path


def test_a_reduced_file_is_read_as_written(reduced_file):
    path, run = reduced_file
    back = read_run([str(path)])
    assert back.sample_name == "aerogel-like" and len(back.incidences) == 2
    for a, b in zip(back.incidences, run.incidences):
        assert (a.theta_in_deg, a.phi_in_deg) == (b.theta_in_deg, b.phi_in_deg)
        assert np.array_equal(a.theta_out_deg, b.theta_out_deg) and np.array_equal(a.brtf, b.brtf)
    ((label, incs),) = read_labelled_incidences([str(path)])
    assert label == str(path) and [i.theta_in_deg for i in incs] == [0.0, 30.0]


def test_a_raw_file_is_reduced_on_the_way(raw_file):
    reduced, _ = reduce_run(raw_file)
    run = read_run([raw_file])
    assert run.sample_name == "lambert" and [i.theta_in_deg for i in run.incidences] == [0.0]
    assert run.metadata == reduced.metadata
    assert np.array_equal(run.incidences[0].brtf, reduced.incidences[0].brtf)
    assert run.incidences[0].tau == reduced.incidences[0].tau and run.incidences[0].tau.value > 0.9
    ((label, incs),) = read_labelled_incidences([raw_file])
    assert label == str(raw_file) and incs[0].tau == reduced.incidences[0].tau


def test_pabopto_files_of_one_incidence_merge_and_are_labelled_by_their_names(tmp_path):
    t0 = _pabopto(tmp_path / "t0.dat", 0, 0, [(120, 0, 0.3), (150, 90, 0.3)])
    r0 = _pabopto(tmp_path / "r0.dat", 0, 0, [(30, 0, 0.05)])
    t30 = _pabopto(tmp_path / "t30.dat", 30, 0, [(130, 10, 0.2)])
    labelled = read_labelled_incidences([str(t0), str(t30), str(r0)])
    assert [(label, len(incs), incs[0].theta_in_deg, incs[0].brtf.size) for label, incs in labelled] == [
        ("t0.dat, r0.dat", 1, 0.0, 3), ("t30.dat", 1, 30.0, 1)]
    run = read_run([t0, t30, r0])
    assert run.sample_name == "foreign" and [i.brtf.size for i in run.incidences] == [3, 1]
    assert run.metadata == read_pabopto([t0, t30, r0]).metadata


def test_reduced_and_pabopto_inputs_are_integrated_side_by_side_but_fitted_alone(reduced_file, tmp_path):
    path, _ = reduced_file
    t0 = _pabopto(tmp_path / "t0.dat", 0, 0, [(120, 0, 0.3)])
    assert [label for label, _ in read_labelled_incidences([str(path), str(t0)])] == [str(path), "t0.dat"]
    with pytest.raises(InputKindError) as err:
        read_run([str(path), str(t0)])
    assert str(err.value) == f"{path} is a reduced file, which is read alone; expected one reduced or raw file, " \
                             f"or pab-opto text files"


@pytest.mark.parametrize("read", [read_run, read_labelled_incidences])
def test_an_hdf5_file_of_another_kind_is_refused_by_name(read, tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "someone-else/3"
    with pytest.raises(InputKindError) as err:
        read([str(other)])
    assert str(err.value) == f"{other} is an HDF5 file of format 'someone-else/3'; {EXPECTED}"
    broken = tmp_path / "broken.h5"
    broken.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(600))
    with pytest.raises(InputKindError, match="broken.h5 looks like an HDF5 file but cannot be opened") as err:
        read([str(broken)])
    assert str(err.value).endswith(EXPECTED)


@pytest.mark.parametrize("read", [read_run, read_labelled_incidences])
def test_a_text_file_that_is_no_measurement_is_refused_by_name(read, tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("bring the lamp's spare bulb\nand the 9 mm aperture\n")
    with pytest.raises(PabOptoFormatError) as err:
        read([str(notes)])
    assert str(err.value) == (f"{notes}:1: expected a data line 'theta phi value' (three numbers), got "
                              f"\"bring the lamp's spare bulb\"")
    with pytest.raises(FileNotFoundError, match="missing.h5: no such file"):
        read([str(tmp_path / "missing.h5")])
