"""The results files opened with xarray (docs/results_format.md §8): the dimension scales,
column coordinates and units that xr.open_dataset(..., engine="h5netcdf") reads, in the
files of simulate, of quadsim.save and of a sweep (its summary table and its kept runs,
after an interrupted sweep was resumed); Run.to_xarray() is the file opened with xarray,
and Run.dataframe carries the units."""
import sys

import h5netcdf  # noqa: F401 (the engine of xr.open_dataset: a dependency, not optional)
import h5py
import pytest
import xarray as xr

import quadsim
from conftest import run_simulate, sweep_stopped_by_ctrl_c

EVENT_TOML = ('[scenario]\nt_final = 2.0\n[controller]\nswitching = "sign"\nswitching_mode = "event"\n'
              '[integrator]\nname = "rk45"\n')
STATE_UNITS = ["rad", "rad/s", "rad", "rad/s", "rad", "rad/s", "m", "m/s", "m", "m/s", "m", "m/s"]


def open_run(path, group="runs/run"):
    return xr.open_dataset(path, group=group, engine="h5netcdf").load()


@pytest.fixture
def event_file(tmp_path, write_toml):
    cfg = write_toml(EVENT_TOML)
    out = tmp_path / "event.h5"
    code, _, err = run_simulate(cfg, "--out", out, "--record-steps", "-q")
    assert code == 0, err
    return cfg, out


def test_a_simulate_file_opens_with_labelled_dimensions_coordinates_and_units(event_file):
    _, path = event_file
    ds = open_run(path)
    with h5py.File(path, "r") as f:
        g = f["runs/run"]
        t = g["t"][()]
        assert ds["t"].values.tobytes() == t.tobytes()  # the coordinate is the file's t, bit for bit
        assert ds.sizes["t"] == len(t) == 201
        for name in ("state", "aux_state", "control", "surface", "gain", "reference"):
            var = ds[name]
            assert var.dims == ("t", f"{name}_column"), name
            assert list(ds[f"{name}_column"].values) == g[name].attrs["columns"].split(","), name
            assert list(ds[f"{name}_unit"].values) == g[name].attrs["units"].split(","), name
            assert var.attrs["units"] == g[name].attrs["units"], name  # the attributes as before
            assert var.values.tobytes() == g[name][()].tobytes(), name
        assert list(ds["state_unit"].values) == STATE_UNITS
        assert ds["t"].attrs == {"columns": "t", "units": "s"}
        # A column by its name, with its unit beside it.
        x = ds["state"].sel(state_column="x")
        assert x.values.tobytes() == g["state"][:, 6].tobytes() and str(x["state_unit"].values) == "m"
        assert str(ds["control_unit"].sel(control_column="U4").values) == "N m"
        # Events: rows along `event` (their index), columns time, channel, kind.
        events = ds["events"]
        assert events.dims == ("event", "events_column") and ds.sizes["event"] == len(g["events"]) > 0
        assert list(ds["event"].values) == list(range(ds.sizes["event"]))
        assert list(ds["events_column"].values) == ["time", "channel", "kind", "projection"]
        assert list(ds["events_unit"].values) == ["s", "", "", ""]
        assert events.attrs["kind_codes"] == g["events"].attrs["kind_codes"]
        assert events.sel(events_column="time").values.tobytes() == g["events"][:, 0].tobytes()
        # The run attributes are the Dataset's.
        assert ds.attrs["status"] == "ok" and ds.attrs["rhs_evals"] == g.attrs["rhs_evals"]
        assert ds.attrs["controller.switching_mode"] == "event"
        # h5py sees the same dimension scales.
        assert [s.name for s in g["state"].dims[0].values()] == ["/runs/run/t"]
        assert [s.name for s in g["state"].dims[1].values()] == ["/runs/run/state_column"]
        # The steps group opens the same way, along its own t.
        steps = open_run(path, "runs/run/steps")
        assert steps["t"].values.tobytes() == g["steps/t"][()].tobytes() and steps.sizes["t"] > 201
        assert set(steps.data_vars) == {"control", "surface", "surface_rate"}
        assert steps["surface_rate"].dims == ("t", "surface_rate_column")
        assert list(steps["surface_rate_unit"].values) == ["rad/s^2"] * 3 + ["m/s^2"] * 3
        assert steps["surface"].values.tobytes() == g["steps/surface"][()].tobytes()


def test_to_xarray_is_the_file_opened_with_xarray(event_file, tmp_path):
    cfg, path = event_file
    loaded = quadsim.load(path)["run"]
    xr.testing.assert_identical(loaded.to_xarray(), open_run(path))
    xr.testing.assert_identical(loaded.to_xarray(steps=True), open_run(path, "runs/run/steps"))
    # A run simulated here, and the file it saves.
    run = quadsim.simulate(quadsim.Config(cfg), record_steps=True)
    run.save(tmp_path / "py.h5")
    xr.testing.assert_identical(run.to_xarray(), open_run(tmp_path / "py.h5"))
    xr.testing.assert_identical(run.to_xarray(steps=True), open_run(tmp_path / "py.h5", "runs/run/steps"))
    # Smooth mode: no events; the units of every table.
    smooth = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 1.0}}))
    smooth.save(tmp_path / "smooth.h5")
    xr.testing.assert_identical(smooth.to_xarray(), open_run(tmp_path / "smooth.h5"))
    assert "events" not in smooth.to_xarray() and "event" not in smooth.to_xarray().dims
    with pytest.raises(ValueError, match="record_steps=True"):
        smooth.to_xarray(steps=True)


def test_to_xarray_without_xarray_names_the_package(monkeypatch):
    run = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 0.1}}))
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    with pytest.raises(ImportError, match="python3-xarray"):
        run.to_xarray()


def test_dataframes_carry_the_units_of_their_columns():
    run = quadsim.simulate(quadsim.Config({"scenario": {"t_final": 0.5}}), record_steps=True)
    state = run.dataframe("state")
    assert state.attrs["units"] == dict(zip(run.columns["state"], STATE_UNITS))
    assert run.dataframe("control").attrs["units"]["U4"] == "N m"
    assert run.dataframe("events").attrs["units"] == {"time": "s", "channel": "", "kind": "", "projection": ""}
    rate = run.dataframe("steps/surface_rate")
    assert list(rate.columns) == run.columns["steps/surface_rate"] and rate.index.name == "t"
    assert rate.attrs["units"]["S_z_dot"] == "m/s^2" and len(rate) == len(run.steps["t"])
    assert rate.to_numpy().tobytes() == run.steps["surface_rate"].tobytes()
    with pytest.raises(ValueError, match="steps/surface_rate"):
        run.dataframe("steps/nothing")


def test_a_resumed_sweep_file_opens_with_xarray(tmp_path, capsys):
    # Ten runs of about 0.2 s each on one thread (rk4 at h = 2e-4), Ctrl-C after 0.3 s,
    # then resumed: the final file's summary table and its kept runs, written from the
    # partial file and the kept runs' own files.
    spec = {"scenario": {"t_final": 4.0}, "integrator": {"name": "rk4", "h": 5e-5},
            "sweep": {"samples": 10, "save_trajectories": "all"}}
    out = tmp_path / "sweep.h5"
    sweep_stopped_by_ctrl_c(spec, out, 0.3, threads=1)
    assert "resume=True" in capsys.readouterr().err
    frame = quadsim.sweep(spec, threads=2, out=out, resume=True)
    table = xr.open_dataset(out, group="sweep", engine="h5netcdf").load()
    assert list(table.dims) == ["index"] and list(table["index"].values) == list(range(10))
    with h5py.File(out, "r") as f:
        names = f["sweep"].attrs["columns"].split(",")
        assert set(table.variables) == set(names)
        for name in names:
            assert table[name].dims == ("index",), name
            assert table[name].attrs["units"] == f["sweep"][name].attrs["units"], name
        assert f["sweep"].attrs["rows"] == 10
    assert table["t_reached"].attrs["units"] == "s" and table["rms_position_error"].attrs["units"] == "m"
    assert table["rms_position_error"].values.tobytes() == frame["rms_position_error"].to_numpy().tobytes()
    assert list(table["status"].values) == list(frame["status"])
    runs = quadsim.read_runs(out)
    assert len(runs) == 10
    for name in ("run_0", "run_9"):
        kept = open_run(out, f"runs/{name}")
        assert kept.sizes["t"] == 401 and list(kept["state_unit"].values) == STATE_UNITS
        xr.testing.assert_identical(runs[name].to_xarray(), kept)
