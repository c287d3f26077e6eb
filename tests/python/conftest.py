"""Shared helpers of the Python tests: the simulate binary of the same build, and
comparisons of results files. CTest sets PYTHONPATH (the module in build/python),
QUADSIM_BIN_DIR and QUADSIM_SOURCE_DIR."""
import os
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

BIN_DIR = Path(os.environ.get("QUADSIM_BIN_DIR", "build/bin"))
SOURCE_DIR = Path(os.environ.get("QUADSIM_SOURCE_DIR", "."))


def run_simulate(*args, cwd=None):
    """Runs the simulate binary; returns (exit code, stdout, stderr)."""
    p = subprocess.run([str(BIN_DIR / "simulate"), *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def cli_message(*args, out):
    """The one-line message simulate prints for bad input, without its 'simulate: ' prefix."""
    code, _, err = run_simulate(*args, "--out", out)
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("simulate: "), err
    return lines[0][len("simulate: "):]


def datasets(group):
    """{relative path: dataset} of every dataset below an h5py group."""
    found = {}
    group.visititems(lambda name, obj: found.__setitem__(name, obj) if isinstance(obj, h5py.Dataset) else None)
    return found


def assert_attrs_equal(a, b, skip=()):
    assert sorted(set(a.keys()) - set(skip)) == sorted(set(b.keys()) - set(skip))
    for k in a.keys():
        if k in skip:
            continue
        va, vb = a[k], b[k]
        if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
            va, vb = np.asarray(va), np.asarray(vb)
            assert va.dtype == vb.dtype and va.shape == vb.shape and va.tobytes() == vb.tobytes(), k
        else:
            assert type(va) is type(vb), k
            assert va == vb or (va != va and vb != vb), (k, va, vb)


# The dimension scales' attributes hold object references (file addresses): compared
# through the names of the scales each axis has (h5py's Dataset.dims).
REFERENCES = ("DIMENSION_LIST", "REFERENCE_LIST")


def scale_names(dataset, group):
    """Per axis, the scales attached to it, by their paths relative to group."""
    return [[s.name[len(group.name) + 1:] for s in axis.values()] for axis in dataset.dims]


def assert_same_run(path_a, path_b, run_a="run", run_b="run"):
    """Every dataset of the two runs equal bit for bit (dtype, shape, bytes, dataset
    attributes, the scales of its axes); the run attributes equal but for the wall time."""
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        ga, gb = fa["runs"][run_a], fb["runs"][run_b]
        da, db = datasets(ga), datasets(gb)
        assert sorted(da) == sorted(db)
        for name in da:
            x, y = da[name], db[name]
            assert x.dtype == y.dtype and x.shape == y.shape, name
            if x.dtype.kind == "O":  # strings: the coordinates of the columns
                assert list(x.asstr()[()]) == list(y.asstr()[()]), name
            else:
                assert x[()].tobytes() == y[()].tobytes(), name
            assert_attrs_equal(x.attrs, y.attrs, skip=REFERENCES)
            assert scale_names(x, ga) == scale_names(y, gb), name
        assert_attrs_equal(ga.attrs, gb.attrs, skip=("wall_time_s",))
        for k in ("engine_version", "configuration"):  # git_commit: of each program's own build
            assert fa.attrs[k] == fb.attrs[k], k


def assert_python_runs_during(call):
    """Runs call() in a thread and checks that the main thread kept running meanwhile:
    with the GIL held it could not tick at all while quadsim integrates."""
    import threading
    import time

    span = {}

    def work():
        span["start"] = time.perf_counter()
        call()
        span["end"] = time.perf_counter()

    ticks = []
    worker = threading.Thread(target=work)
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    duration = span["end"] - span["start"]
    inside = [t for t in ticks if span["start"] < t < span["end"]]
    assert len(inside) > 20, (len(inside), duration)
    gaps = [b - a for a, b in zip([span["start"]] + inside, inside + [span["end"]])]
    assert max(gaps) < 0.5 * duration, (max(gaps), duration)


def sweep_stopped_by_ctrl_c(spec, out, after, **kwargs):
    """quadsim.sweep(spec, out=out, **kwargs) with Ctrl-C after `after` seconds (simulated
    by interrupt_main, which runs SIGINT's Python handler); checks that it raised
    KeyboardInterrupt."""
    import _thread
    import threading

    import quadsim

    timer = threading.Timer(after, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        quadsim.sweep(spec, out=out, **kwargs)
    timer.join()


@pytest.fixture
def write_toml(tmp_path):
    def write(text, name="config.toml"):
        p = tmp_path / name
        p.write_text(text)
        return p
    return write
