"""quadsim.simulate, Run and the results files: the same numbers and the same file as
the simulate binary for the same configuration, load/save round trips, and the partial
data of a failed run."""
import pickle

import h5py
import numpy as np
import pytest

import quadsim
from conftest import assert_same_run, run_simulate

CONFIGS = {
    "paper": "",
    "event_rk45": '[scenario]\nt_final = 6.0\n[controller]\nswitching = "sign"\nswitching_mode = "event"\n'
                  '[integrator]\nname = "rk45"\n',
    "adaptive_dc_motor": '[scenario]\nt_final = 4.0\n[controller]\nreaching_law = "adaptive_integral"\n'
                         '[vehicle]\nactuator = "dc_motor"\n',
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
@pytest.mark.parametrize("record_steps", [False, True])
def test_file_equals_the_simulate_binary_bit_for_bit(tmp_path, write_toml, name, record_steps):
    cfg = write_toml(CONFIGS[name])
    steps = ["--record-steps"] if record_steps else []
    code, _, err = run_simulate(cfg, "--out", tmp_path / "cli.h5", *steps, "-q")
    assert code == 0, err
    run = quadsim.simulate(quadsim.Config(cfg), record_steps=record_steps)
    assert run.status.ok and run.status.name == "ok" and run.status.code == 0
    run.save(tmp_path / "py.h5")
    assert_same_run(tmp_path / "cli.h5", tmp_path / "py.h5")
    with h5py.File(tmp_path / "cli.h5", "r") as a, h5py.File(tmp_path / "py.h5", "r") as b:
        assert a.attrs["configuration_source"] == b.attrs["configuration_source"]
        assert b.attrs["program"] == "python"
        assert ("steps" in b["runs/run"]) == record_steps
        assert ("events" in b["runs/run"]) == (name == "event_rk45")


def test_overrides_equal_cli_set(tmp_path):
    code, _, err = run_simulate("--set", "controller.epsilon=0.05", "--set", "integrator.name=cvode_adams",
                                "--set", "scenario.t_final=5", "--out", tmp_path / "cli.h5", "-q")
    assert code == 0, err
    c = quadsim.Config()
    c.set("controller.epsilon", 0.05)
    c.set("integrator.name", "cvode_adams")
    c.set("scenario.t_final", 5)
    quadsim.simulate(c).save(tmp_path / "py.h5", name="run")
    assert_same_run(tmp_path / "cli.h5", tmp_path / "py.h5")


def test_arrays_are_read_only_views_with_the_file_values(tmp_path):
    c = quadsim.Config({"scenario": {"t_final": 12.0}, "controller": {"switching": "sign", "switching_mode": "event"}})
    run = quadsim.simulate(c, record_steps=True)
    run.save(tmp_path / "py.h5")
    state = run.state
    assert state.shape == (1201, 12) and state.dtype == np.float64
    assert not state.flags.writeable and not state.flags.owndata and state.flags.c_contiguous
    assert np.shares_memory(run.state, state)  # every access views the same buffer
    with pytest.raises(ValueError):
        state[0, 0] = 1.0
    with h5py.File(tmp_path / "py.h5", "r") as f:
        g = f["runs/run"]
        for name in ("t", "state", "aux_state", "control", "surface", "gain", "reference", "events"):
            arr = getattr(run, name)
            assert arr.tobytes() == g[name][()].tobytes(), name
            assert run.columns[name] == g[name].attrs["columns"].split(","), name
            assert run.units[name] == g[name].attrs["units"].split(","), name
        for name in ("t", "control", "surface"):
            assert run.steps[name].tobytes() == g["steps"][name][()].tobytes()
        for k, v in run.stats.items():
            assert g.attrs[k] == v, k
        assert set(run.metrics) == {k[len("metrics."):] for k in g.attrs
                                    if k.startswith("metrics.") and k != "metrics.window" and not k.endswith(".reason")}
        assert {"sliding_fraction_phi", "tv_U1", "peak_tilt_deg"} <= set(run.metrics)
        for k, v in run.metrics.items():
            assert isinstance(v, float), k
            assert np.asarray(g.attrs["metrics." + k]).tobytes() == np.asarray(v).tobytes(), k
    assert run.events.shape[1] == 4 and len(run.events) == run.stats["events"] > 0
    assert set(np.unique(run.events[:, 2])) <= {0.0, 1.0, 2.0}  # the nominal law: first-order sliding only
    assert (run.events[:, 3] == 0.0).all()
    del run  # the arrays keep the run's buffers alive
    assert np.isfinite(state).all() and state.shape == (1201, 12)


def test_load_returns_the_runs_and_save_writes_them_back(tmp_path, write_toml):
    cfg = write_toml('[controller]\nreaching_law = "adaptive_offset"\n[integrator]\nname = "rk4"\nh = 2e-3\n')
    code, _, err = run_simulate(cfg, "--out", tmp_path / "cli.h5", "--run-name", "offset", "-q")
    assert code == 0, err
    runs = quadsim.load(tmp_path / "cli.h5")
    assert list(runs) == ["offset"]
    run = runs["offset"]
    assert run.name == "offset"
    assert run.config == quadsim.Config(cfg)
    fresh = quadsim.simulate(quadsim.Config(cfg))
    for name in ("t", "state", "control", "surface", "gain", "reference", "aux_state"):
        assert getattr(run, name).tobytes() == getattr(fresh, name).tobytes(), name
    assert {k: np.asarray(v).tobytes() for k, v in run.metrics.items()} == \
           {k: np.asarray(v).tobytes() for k, v in fresh.metrics.items()}
    run.save(tmp_path / "again.h5")  # under its loaded name
    assert_same_run(tmp_path / "cli.h5", tmp_path / "again.h5", "offset", "offset")
    with h5py.File(tmp_path / "cli.h5", "r") as a, h5py.File(tmp_path / "again.h5", "r") as b:
        assert a["runs/offset"].attrs["wall_time_s"] == b["runs/offset"].attrs["wall_time_s"]
    # Several runs in one file, and back.
    other = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 2.0}}))
    quadsim.save(tmp_path / "two.h5", {"a": run, "b": other})
    both = quadsim.load(tmp_path / "two.h5")
    assert list(both) == ["a", "b"]
    assert both["b"].state.tobytes() == other.state.tobytes()
    assert both["b"].config["scenario.t_final"] == 2.0
    with pytest.raises(FileExistsError, match="overwrite=True"):
        run.save(tmp_path / "two.h5")
    run.save(tmp_path / "two.h5", name="replaced", overwrite=True)
    assert list(quadsim.load(tmp_path / "two.h5")) == ["replaced"]
    with pytest.raises(FileNotFoundError):
        quadsim.load(tmp_path / "missing.h5")


def test_a_failed_run_keeps_its_partial_data_and_status(tmp_path):
    code, _, _ = run_simulate("--set", "integrator.max_steps=400", "--out", tmp_path / "cli.h5", "-q")
    assert code == 1  # a run that ended with a status other than ok; its file is written
    c = quadsim.Config()
    c.set("integrator.max_steps", 400)
    run = quadsim.simulate(c)
    assert not run.status.ok and run.status.name == "MAX_STEPS" and run.status.code == 1
    assert "step budget exhausted" in run.status.message
    assert 0 < run.status.t_reached < 20.0
    assert 1 < len(run.t) < 2001 and run.t[-1] <= run.status.t_reached
    assert run.state.shape == (len(run.t), 12) and np.isfinite(run.state).all()
    assert run.stats["steps"] == 400
    # The run did not reach the metrics window: every metric is NaN, with its reason.
    # (The whole-run peaks are taken on the samples it made.)
    window = {k: v for k, v in run.metrics.items() if not k.startswith("peak_")}
    assert window and all(np.isnan(v) for v in window.values())
    assert set(run.metric_reasons) == set(window)
    assert "before the end of the metrics window" in run.metric_reasons["rms_position_error"]
    assert np.isfinite(run.metrics["peak_position_error"]) and np.isfinite(run.metrics["peak_tilt_deg"])
    run.save(tmp_path / "py.h5")
    assert_same_run(tmp_path / "cli.h5", tmp_path / "py.h5")
    loaded = quadsim.load(tmp_path / "py.h5")["run"]
    assert loaded.status.name == "MAX_STEPS" and loaded.status.message == run.status.message
    assert loaded.status.t_reached == run.status.t_reached


def test_dataframe_and_pickle():
    run = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 3.0},
                                           "controller": {"switching": "sign", "switching_mode": "event"}}))
    df = run.dataframe("state")
    assert list(df.columns) == run.columns["state"] and df.index.name == "t"
    assert (df["x"].to_numpy() == run.state[:, 6]).all()
    ev = run.dataframe("events")
    assert len(ev) == len(run.events) and ev["channel"].dtype == np.int64
    with pytest.raises(ValueError, match="no dataset"):
        run.dataframe("nothing")
    back = pickle.loads(pickle.dumps(run))
    for name in ("t", "state", "aux_state", "control", "surface", "gain", "reference", "events"):
        assert getattr(back, name).tobytes() == getattr(run, name).tobytes(), name
    assert back.config == run.config and back.stats == run.stats and back.status.name == run.status.name
    assert "tracking on" in run.summary() and repr(run).startswith("<quadsim.Run 'run': ok")
