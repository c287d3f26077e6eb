"""quadsim.sweep: the sweep binary's summary table as a pandas DataFrame. The frame
equals the /sweep table the binary writes for the same specification, row for row
(wall times aside, they are measurements); the thread count changes nothing; a bad
specification raises ConfigError with the binary's one-line message before any run."""
import re
import subprocess
import threading

import h5py
import numpy as np
import pandas as pd
import pytest

import quadsim
from conftest import BIN_DIR, assert_python_runs_during, sweep_stopped_by_ctrl_c

# Sixteen short runs (milliseconds each): a variant axis, grid axes of a float, a name
# and an integer, a random axis, two samples per cell; the runs with max_steps = 200
# end with MAX_STEPS (a failed run's row: its status message, NaN metrics).
STUDY_TOML = """\
[scenario]
t_final = 0.5
[sweep]
seed = 7
samples = 2
[sweep.variants]
nominal = { "controller.reaching_law" = "nominal" }
[sweep.grid]
"scenario.disturbance_amplitude" = [0.0, 2.0]
integrator.name = ["cvode_bdf", "rk45"]
"integrator.max_steps" = [100000, 200]
[sweep.random]
"uncertainty.mass_scale" = { distribution = "uniform", low = 0.8, high = 1.2 }
"""

# The same specification as a nested dict.
STUDY_DICT = {
    "scenario": {"t_final": 0.5},
    "sweep": {
        "seed": 7,
        "samples": 2,
        "variants": {"nominal": {"controller.reaching_law": "nominal"}},
        "grid": {"scenario.disturbance_amplitude": [0.0, 2.0], "integrator.name": ["cvode_bdf", "rk45"],
                 "integrator.max_steps": [100000, 200]},
        "random": {"uncertainty.mass_scale": {"distribution": "uniform", "low": 0.8, "high": 1.2}},
    },
}

WALL = re.compile(r"wall")  # measured, not computed: differs between any two sweeps


def run_sweep_binary(*args):
    p = subprocess.run([str(BIN_DIR / "sweep"), *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def binary_table(path):
    """The /sweep table of a file: {column: array} in the file's column order."""
    with h5py.File(path, "r") as f:
        g = f["sweep"]
        names = g.attrs["columns"].split(",")
        return {n: g[n][()] for n in names}


def assert_frame_is_table(frame, table, skip_wall=True):
    assert list(frame.columns) == list(table), (list(frame.columns), list(table))
    for name, values in table.items():
        column = frame[name]
        assert len(column) == len(values), name
        if skip_wall and WALL.search(name):
            assert column.dtype == np.float64 and np.all(column.to_numpy() >= 0), name
            continue
        if values.dtype.kind in "SOU":
            expected = [v.decode() if isinstance(v, bytes) else str(v) for v in values]
            assert column.dtype == object and list(column) == expected, name
        elif values.dtype.kind in "iu":
            assert column.dtype == np.int64, name
            assert column.to_numpy().tolist() == values.tolist(), name
        else:
            assert column.dtype == np.float64, name
            # Bit for bit, NaN included: the same runs give the same doubles.
            assert column.to_numpy().tobytes() == values.astype(np.float64).tobytes(), name


def without_wall(frame):
    return frame.drop(columns=[c for c in frame.columns if WALL.search(c)])


@pytest.fixture
def spec_file(write_toml):
    return write_toml(STUDY_TOML, "spec.toml")


def test_frame_equals_the_binary_summary_table(spec_file, tmp_path):
    code, _, err = run_sweep_binary(spec_file, "--out", tmp_path / "cli.h5", "--threads", 2, "--quiet")
    assert code == 0, err
    table = binary_table(tmp_path / "cli.h5")
    frame = quadsim.sweep(spec_file, threads=2)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 16
    assert_frame_is_table(frame, table)
    assert frame["index"].tolist() == list(range(16))
    assert frame.attrs["sweep.runs"] == 16 and frame.attrs["units"]["t_reached"] == "s"
    # The spec makes both outcomes: runs that end ok and runs that do not.
    failed = frame["integrator.max_steps"] == 200
    assert (frame["status_code"][~failed] == 0).all() and frame["status"][~failed].eq("ok").all()
    assert (frame["status_code"][failed] == 1).any() and frame["rms_position_error"][failed].isna().any()
    assert frame["status"][frame["status_code"] == 1].str.contains("200").all()
    # out= writes the binary's file; the frame is that file's table, wall times included.
    from_file = quadsim.sweep(str(spec_file), threads=2, out=tmp_path / "py.h5")
    assert_frame_is_table(from_file, binary_table(tmp_path / "py.h5"), skip_wall=False)
    assert_frame_is_table(from_file, table)
    with h5py.File(tmp_path / "cli.h5", "r") as a, h5py.File(tmp_path / "py.h5", "r") as b:
        assert a.attrs["sweep.state"] == b.attrs["sweep.state"]
        assert a.attrs["sweep.fingerprint"] == b.attrs["sweep.fingerprint"]
    # The text and the dict forms are the same specification.
    pd.testing.assert_frame_equal(without_wall(quadsim.sweep(STUDY_TOML, threads=2)), without_wall(frame))
    pd.testing.assert_frame_equal(without_wall(quadsim.sweep(STUDY_DICT, threads=2)), without_wall(frame))


def test_thread_count_changes_nothing(spec_file):
    one = quadsim.sweep(spec_file, threads=1)
    two = quadsim.sweep(spec_file, threads=2)
    every_core = quadsim.sweep(spec_file)
    pd.testing.assert_frame_equal(without_wall(one), without_wall(two), check_exact=True)
    pd.testing.assert_frame_equal(without_wall(one), without_wall(every_core), check_exact=True)


BASE = "[scenario]\nt_final = 1.0\n"
# Each class of bad specification the binary refuses (docs/sweeps.md §2.6).
BAD = {
    "unknown key in an axis": BASE + '[sweep]\n[sweep.grid]\n"vehicle.mass" = [0.4, 0.5]\n',
    "unknown key of [sweep]": BASE + "[sweep]\nsample = 3\n",
    "unknown configuration key": "[scenario]\nt_finale = 1.0\n[sweep]\n",
    "empty axis": BASE + '[sweep]\n[sweep.grid]\n"vehicle.m" = []\n',
    "zero count": BASE + "[sweep]\nsamples = 0\n",
    "enumeration drawn": BASE + '[sweep]\n[sweep.random]\n"controller.switching" = '
                                '{ distribution = "uniform", low = 0, high = 1 }\n',
    "whole array drawn": BASE + '[sweep]\n[sweep.random]\n"controller.c" = { distribution = "relative", spread = 0.1 }\n',
    "untruncated normal for a mass": BASE + '[sweep]\nsamples = 3\n[sweep.random]\n"vehicle.m" = '
                                            '{ distribution = "normal", mean = 0.486, std = 0.05 }\n',
    "bad grid value": BASE + '[sweep]\n[sweep.grid]\n"vehicle.m" = [0.5, -0.4]\n',
    "draw failing validation": BASE + '[sweep]\nsamples = 50\n[sweep.random]\n"controller.tilt_max_deg" = '
                                      '{ distribution = "uniform", low = 30, high = 100 }\n',
    "unknown distribution": BASE + '[sweep]\n[sweep.random]\n"vehicle.m" = '
                                   '{ distribution = "gaussian", mean = 0.5, std = 0.01 }\n',
    "missing parameter": BASE + '[sweep]\n[sweep.random]\n"vehicle.m" = { distribution = "uniform", low = 0.4 }\n',
    "element out of range": BASE + '[sweep]\n[sweep.grid]\n"controller.c[6]" = [1.0]\n',
    "key swept twice": BASE + '[sweep]\n[sweep.grid]\n"controller.c" = [[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]]\n'
                              '[sweep.random]\n"controller.c[2]" = { distribution = "relative", spread = 0.1 }\n',
    "trajectory index out of range": BASE + "[sweep]\nsamples = 2\nsave_trajectories = [0, 2]\n",
    "no [sweep] table": BASE,
    "TOML syntax": BASE + "[sweep\n",
}


def binary_message(spec, out):
    code, _, err = run_sweep_binary(spec, "--out", out)
    lines = err.splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("sweep: "), err
    return lines[0][len("sweep: "):]


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_specification_raises_the_binary_message(case, write_toml, tmp_path):
    path = write_toml(BAD[case], "spec.toml")
    message = binary_message(path, tmp_path / "cli.h5")
    out = tmp_path / "py.h5"
    with pytest.raises(quadsim.ConfigError) as e:
        quadsim.sweep(path, out=out)
    assert isinstance(e.value, ValueError)
    assert str(e.value) == message
    assert not out.exists()
    # As text, the location is "<string>" in place of the file's name.
    with pytest.raises(quadsim.ConfigError) as e:
        quadsim.sweep(BAD[case])
    assert str(e.value) == message.replace(str(path), "<string>")


def strip_location(message, path):
    return re.sub("^" + re.escape(str(path)) + r"(:\d+)?: ", "", message)


T1 = {"scenario": {"t_final": 1.0}}


@pytest.mark.parametrize("case, spec", [
    ("zero count", {**T1, "sweep": {"samples": 0}}),
    ("unknown key of [sweep]", {**T1, "sweep": {"sample": 3}}),
    ("unknown key in an axis", {**T1, "sweep": {"grid": {"vehicle.mass": [0.4, 0.5]}}}),
    ("bad grid value", {**T1, "sweep": {"grid": {"vehicle.m": [0.5, -0.4]}}}),
    ("unknown distribution", {**T1, "sweep": {"random": {
        "vehicle.m": {"distribution": "gaussian", "mean": 0.5, "std": 0.01}}}}),
    ("key swept twice", {**T1, "sweep": {"grid": {"controller.c": [[1.0] * 6]},
                                         "random": {"controller.c[2]": {"distribution": "relative", "spread": 0.1}}}}),
    ("no [sweep] table", T1),
])
def test_bad_dict_raises_the_binary_message_without_location(case, spec, write_toml, tmp_path):
    path = write_toml(BAD[case], "spec.toml")
    message = strip_location(binary_message(path, tmp_path / "cli.h5"), path)
    with pytest.raises(quadsim.ConfigError) as e:
        quadsim.sweep(spec)
    assert str(e.value) == message


def test_arguments_are_checked_before_any_run(spec_file, tmp_path):
    # As the binary's --threads: 0 is every core, a negative count is refused with the
    # binary's words.
    with pytest.raises(quadsim.ConfigError, match=r"threads = -1: expected an integer >= 1, or 0 \(or None\) for every"):
        quadsim.sweep(spec_file, threads=-1)
    binary = subprocess.run([f"{BIN_DIR}/sweep", str(spec_file), "--out", str(tmp_path / "t.h5"), "--threads", "-1"],
                            capture_output=True, text=True)
    assert binary.returncode == 2 and "--threads -1: expected an integer >= 1, or 0 for every core" in binary.stderr
    with pytest.raises(TypeError):
        quadsim.sweep(42)
    with pytest.raises(quadsim.ConfigError, match="cannot read the sweep specification"):
        quadsim.sweep(tmp_path / "absent.toml")
    out = tmp_path / "py.h5"
    out.write_bytes(b"")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        quadsim.sweep(spec_file, out=out)
    with pytest.raises(quadsim.ConfigError, match="give one of them"):
        quadsim.sweep(spec_file, out=out, overwrite=True, resume=True)


def test_overwrite_resume_and_progress(spec_file, tmp_path, capsys):
    out = tmp_path / "py.h5"
    out.write_bytes(b"not a results file")
    first = quadsim.sweep(spec_file, threads=2, out=out, overwrite=True, progress=True)
    err = capsys.readouterr().err
    assert "sweep: 16 runs complete" in err and f"wrote {out}" in err
    # A complete file: nothing to compute, the same table.
    again = quadsim.sweep(spec_file, out=out, resume=True, progress=True)
    assert "is complete (16 runs); nothing to do" in capsys.readouterr().err
    pd.testing.assert_frame_equal(again, first, check_exact=True)
    quadsim.sweep(spec_file, threads=1)
    assert capsys.readouterr().err == ""  # progress=False prints nothing


def test_two_threads_sweeping_onto_one_file_never_both_succeed(tmp_path):
    # The hardening report's repro from Python: two threads, overwrite=True, one path.
    # Each either returns the complete table or raises ResultsFileError naming the other
    # writer; the file holds every row its sweep.runs says.
    spec = {"integrator": {"name": "rk45"}, "sweep": {"samples": 150}}
    out = tmp_path / "two.h5"
    outcomes = []

    def sweep():
        try:
            outcomes.append(len(quadsim.sweep(spec, threads=1, out=out, overwrite=True)))
        except quadsim.ResultsFileError as e:
            outcomes.append(str(e))

    threads = [threading.Thread(target=sweep) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert 150 in outcomes, outcomes
    for o in outcomes:
        assert o == 150 or "is being written by this process" in o, outcomes
    with h5py.File(out, "r") as f:
        assert f.attrs["sweep.state"] == "complete"
        assert len(f["sweep"]["index"]) == f.attrs["sweep.runs"] == 150


def test_python_runs_while_a_sweep_computes():
    # Two runs of about a quarter of a second each: rk4 at h = 1e-4 over the paper scenario.
    spec = {"integrator": {"name": "rk4", "h": 1e-4}, "sweep": {"samples": 2}}
    assert_python_runs_during(lambda: quadsim.sweep(spec, threads=1))


def test_ctrl_c_keeps_the_finished_rows_and_resume_completes_them(tmp_path, capsys):
    # Twelve runs of about 0.2 s each on one thread (rk4 at h = 2e-4 over the paper
    # scenario); Ctrl-C (simulated by interrupt_main, which runs SIGINT's Python handler)
    # arrives after 0.3 s, an eighth of the sweep's time.
    spec = {"integrator": {"name": "rk4", "h": 2e-4}, "sweep": {"samples": 12}}
    out = tmp_path / "stopped.h5"
    sweep_stopped_by_ctrl_c(spec, out, 0.3, threads=1)
    err = capsys.readouterr().err
    assert re.search(r"quadsim.sweep: stopped after \d+ of 12 runs; .* resume=True", err), err
    with h5py.File(out, "r") as f:
        kept = len(f["sweep"]["index"])
        assert f.attrs["sweep.state"] != "complete"
    assert 1 <= kept < 12, kept
    assert f"stopped after {kept} of 12 runs" in err
    resumed = quadsim.sweep(spec, threads=2, out=out, resume=True)
    pd.testing.assert_frame_equal(without_wall(resumed), without_wall(quadsim.sweep(spec, threads=2)),
                                  check_exact=True)


def test_every_metric_has_one_name_and_one_value_in_every_output(write_toml, tmp_path):
    # Runs in smooth and event mode (the sliding fractions apply to the second), one that
    # ends before its metrics window (NaN with a reason): each registered metric column
    # under the same name, with the same value bit for bit, in the kept run's attributes,
    # the summary row of the file, its CSV, the DataFrames of quadsim.sweep and
    # read_sweep, and Run.metrics of the same run made by quadsim.simulate.
    spec = write_toml("""
[scenario]
t_final = 4.0
[sweep]
save_trajectories = "all"
variants.smooth = { "controller.switching_mode" = "smooth" }
variants.event = { "controller.switching" = "sign", "controller.switching_mode" = "event" }
variants.short = { "integrator.max_steps" = 300 }
""", "metrics.toml")
    out, csv = tmp_path / "m.h5", tmp_path / "m.csv"
    code, _, err = run_sweep_binary(spec, "--out", out, "--csv", csv, "--quiet")
    assert code == 0, err
    frame = quadsim.read_sweep(out)
    live = quadsim.sweep(spec, threads=1)
    table = pd.read_csv(csv, float_precision="round_trip")  # the CSV holds the shortest exact form
    runs = quadsim.read_runs(out)
    assert len(frame) == 3 and len(runs) == 3
    metric_columns = [c for c in frame.columns if c in set(runs[next(iter(runs))].metrics) | {
        "sliding_fraction_phi", "sliding_fraction_theta", "sliding_fraction_psi", "sliding_fraction_x",
        "sliding_fraction_y", "sliding_fraction_z"}]
    assert {"rms_position_error", "rms_error_x", "tv_U1", "tv_U4", "zero_crossings_S_z", "hf_share_U2",
            "peak_tilt_deg", "sliding_fraction_theta"} <= set(metric_columns)
    variants = {"smooth": {"controller": {"switching_mode": "smooth"}},
                "event": {"controller": {"switching": "sign", "switching_mode": "event"}},
                "short": {"integrator": {"max_steps": 300}}}
    checked = 0
    for i, name in enumerate(frame["variant"]):
        run = runs[f"run_{i}"]
        fresh = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 4.0}, **variants[name]}))
        with h5py.File(out, "r") as f:
            attrs = f[f"runs/run_{i}"].attrs
            for column in metric_columns:
                value = frame[column][i]
                bits = np.float64(value).tobytes()
                assert np.float64(live[column][i]).tobytes() == bits, (name, column)
                assert np.float64(table[column][i]).tobytes() == bits or (np.isnan(value) and np.isnan(table[column][i])), \
                    (name, column)
                if column not in run.metrics:  # does not apply to this run: NaN in the row
                    assert column.startswith("sliding_fraction") and name != "event" and np.isnan(value), (name, column)
                    assert "metrics." + column not in attrs and column not in fresh.metrics
                    continue
                assert np.float64(attrs["metrics." + column]).tobytes() == bits, (name, column)
                assert np.float64(run.metrics[column]).tobytes() == bits, (name, column)
                assert np.float64(fresh.metrics[column]).tobytes() == bits, (name, column)
                checked += 1
        if name == "short":
            assert frame["status_code"][i] == 1 and np.isnan(frame["rms_position_error"][i])
            assert "metrics window" in run.metric_reasons["rms_position_error"]
    assert checked >= 3 * 21
    # One unit per column, the same in the file and the live frame.
    assert frame.attrs["units"] == live.attrs["units"] and frame.attrs["units"]["tv_U4"] == "N m/s"
    # quadsim.load on a sweep file is its table.
    pd.testing.assert_frame_equal(quadsim.load(out), frame)
