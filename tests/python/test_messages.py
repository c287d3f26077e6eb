"""The Python functions' messages for wrong input (docs/python.md): a TypeError or OSError
that names the wrong item, never a pybind11 cast error or a crash; run.save makes missing
folders, as every binary does; run names that HDF5 readers could not decode are refused
before anything is written."""
import pytest

import quadsim

RUN = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 0.1}}))


@pytest.mark.parametrize("runs, message", [
    ({"a": 3}, r"quadsim.save: runs\['a'\] is int, not a quadsim.Run"),
    ([RUN, "x"], r"quadsim.save: runs\[1\] is str, not a quadsim.Run"),
    ({1: RUN}, r"quadsim.save: the run names are str; got 1"),
    (RUN, r"runs is \{name: Run\} or a list of Runs \(one Run: Run.save\)"),
])
def test_save_names_the_item_that_is_not_a_run(runs, message, tmp_path):
    with pytest.raises(TypeError, match=message):
        quadsim.save(tmp_path / "x.h5", runs)
    assert not list(tmp_path.iterdir())


def test_a_directory_is_not_a_results_file(tmp_path):
    with pytest.raises(IsADirectoryError, match="is a directory, not a results file"):
        quadsim.load(tmp_path)
    for overwrite in (False, True):
        with pytest.raises(IsADirectoryError, match="is a directory: give a file name in it"):
            RUN.save(tmp_path, overwrite=overwrite)


def test_save_makes_missing_folders(tmp_path):
    path = tmp_path / "new" / "folders" / "run.h5"
    RUN.save(path)
    assert quadsim.load(path)["run"].t[-1] == RUN.t[-1]


@pytest.mark.parametrize("name, message", [
    ("a\0b", "with a control character"),
    ("a\nb", "with a control character"),
    ("a/b", "invalid run name 'a/b'"),
    ("..", "invalid run name '..'"),
])
def test_run_names_readers_cannot_decode_are_refused(name, message, tmp_path):
    with pytest.raises(quadsim.ResultsFileError, match=message):
        RUN.save(tmp_path / "x.h5", name=name)
    assert not (tmp_path / "x.h5").exists()
