"""scripts/plot_run.py, the figures of one run: on simulate's files with and without
accepted steps and events, on a file of several runs, on a quadsim.Run, through
simulate --plot; its errors are one line and exit code 2; the data it draws is the
file's (the errors are reference - position, the markers the accepted steps)."""
import importlib.util
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

import quadsim
from conftest import BIN_DIR, SOURCE_DIR, run_simulate

SCRIPT = SOURCE_DIR / "scripts" / "plot_run.py"
ALWAYS = {"trajectory_3d", "position", "errors", "controls", "surfaces"}


def plot_run_module():
    spec = importlib.util.spec_from_file_location("plot_run", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_script(*args):
    p = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def png_size(path):
    """(width, height) from the PNG header."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Three short simulate runs: with steps/, plain, and event mode."""
    d = tmp_path_factory.mktemp("plot_run")
    made = {
        "steps": ("--set", "scenario.t_final=2", "--record-steps"),
        "plain": ("--set", "scenario.t_final=2"),
        "event": ("--set", "scenario.t_final=2", "--set", "controller.switching=sign",
                  "--set", "controller.switching_mode=event"),
    }
    for name, args in made.items():
        code, _, err = run_simulate(*args, "--out", d / f"{name}.h5", "-q")
        assert code == 0, err
    return {name: d / f"{name}.h5" for name in made}


@pytest.mark.parametrize("kind, expected", [("steps", ALWAYS | {"controls_zoom"}), ("plain", ALWAYS),
                                            ("event", ALWAYS | {"events"})])
def test_draws_the_named_figures(files, tmp_path, kind, expected):
    code, out, err = run_script(files[kind], "--out", tmp_path / "figs", "--dpi", "60")
    assert code == 0, err
    assert out == f"plot_run.py: wrote {len(expected)} figures of /runs/run and index.txt to {tmp_path / 'figs'}\n"
    drawn = {p.stem for p in (tmp_path / "figs").glob("*.png")}
    assert drawn == expected
    index = (tmp_path / "figs" / "index.txt").read_text().splitlines()
    assert sorted(line.split(".png: ")[0] for line in index) == sorted(expected)
    for p in (tmp_path / "figs").glob("*.png"):
        width, height = png_size(p)
        # at 60 dpi, half the default 120: figures of 7-12 in by 5-9.5 in
        assert 400 <= width <= 800 and 275 <= height <= 650, (p.name, width, height)


def test_a_file_of_several_runs_gets_a_folder_per_run_or_the_run_asked_for(files, tmp_path):
    two = tmp_path / "two.h5"
    quadsim.save(two, {"run": quadsim.read_runs(files["steps"])["run"],
                       "second": quadsim.read_runs(files["plain"])["run"]})
    code, out, err = run_script(two, "--out", tmp_path / "all", "--dpi", "30")
    assert code == 0, err
    assert len(out.splitlines()) == 2
    assert {p.stem for p in (tmp_path / "all" / "run").glob("*.png")} == ALWAYS | {"controls_zoom"}
    assert {p.stem for p in (tmp_path / "all" / "second").glob("*.png")} == ALWAYS
    code, _, err = run_script(two, "--run", "second", "--out", tmp_path / "one", "--dpi", "30")
    assert code == 0, err
    assert {p.stem for p in (tmp_path / "one").glob("*.png")} == ALWAYS


def test_bad_input_is_one_line_and_exit_2(files, tmp_path, capsys):
    """In process (main), for speed; test_plot_scripts.py runs the script for some of these."""
    plot_run = plot_run_module()
    (tmp_path / "text.h5").write_text("not hdf5\n")
    with h5py.File(tmp_path / "noruns.h5", "w") as f:
        f.create_group("problems")
    with h5py.File(tmp_path / "partial.h5", "w") as f:
        f.create_dataset("runs/broken/t", data=np.arange(3.0))
    (tmp_path / "blocker").write_text("")
    # A state whose columns attribute lacks x, a control of 3 columns, events that are not
    # rows of four: what the figures need, missing or misshapen, named.
    for name in ("no_x", "narrow", "events"):
        shutil.copy(files["plain"], tmp_path / f"{name}.h5")
    with h5py.File(tmp_path / "no_x.h5", "r+") as f:
        f["runs/run/state"].attrs["columns"] = "phi,phi_dot,theta,theta_dot,psi,psi_dot,x_dot,y,y_dot,z,z_dot"
    with h5py.File(tmp_path / "narrow.h5", "r+") as f:
        control = f["runs/run/control"][()]
        del f["runs/run/control"]
        f["runs/run/control"] = control[:, :3]
        n = len(control)
    with h5py.File(tmp_path / "events.h5", "r+") as f:
        if "events" in f["runs/run"]:
            del f["runs/run/events"]
        f["runs/run/events"] = np.zeros(5)
    cases = [
        ((tmp_path / "missing.h5", "--out", tmp_path / "o"), f"{tmp_path / 'missing.h5'}: no such file"),
        ((tmp_path / "text.h5", "--out", tmp_path / "o"), f"{tmp_path / 'text.h5'}: not an HDF5 file"),
        ((tmp_path, "--out", tmp_path / "o"), f"{tmp_path}: not a file"),
        ((tmp_path / "noruns.h5", "--out", tmp_path / "o"), f"{tmp_path / 'noruns.h5'}: no /runs group"),
        ((files["plain"], "--run", "nope", "--out", tmp_path / "o"), f"{files['plain']}: no run 'nope' (runs: run)"),
        ((tmp_path / "partial.h5", "--out", tmp_path / "o"),
         f"{tmp_path / 'partial.h5'}: run 'broken' has no dataset 'state'"),
        ((tmp_path / "no_x.h5", "--out", tmp_path / "o"),
         f"{tmp_path / 'no_x.h5'}: run 'run': state has no column x (its columns: phi, phi_dot, theta, "),
        ((tmp_path / "narrow.h5", "--out", tmp_path / "o"),
         f"{tmp_path / 'narrow.h5'}: run 'run': control has shape ({n}, 3), expected ({n}, 4): a row per sample "
         "of t, a column each of U1, U2, U3, U4"),
        ((tmp_path / "events.h5", "--out", tmp_path / "o"),
         f"{tmp_path / 'events.h5'}: run 'run' cannot be read as a run (ValueError: cannot reshape array of size 5"),
        ((files["plain"], "--out", tmp_path / "blocker" / "o"), f"{tmp_path / 'blocker' / 'o'}: cannot make the "
                                                                  "figures folder (Not a directory)"),
    ]
    for args, message in cases:
        code = plot_run.main([str(a) for a in args])
        out, err = capsys.readouterr()
        assert code == 2, (args, err)
        assert len(err.splitlines()) == 1 and err.startswith(f"plot_run.py: {message}"), (args, err)
        assert out == ""
    assert not (tmp_path / "o").exists()
    with pytest.raises(plot_run.PlotInputError, match="state has no column x"):
        plot_run.draw(tmp_path / "no_x.h5", tmp_path / "o")


def test_the_drawn_data_is_the_files(files):
    """The errors drawn are reference - position, the norm panel their 3-D norm, the
    controls the output grid and, as markers, the accepted steps of steps/."""
    plot_run = plot_run_module()
    (run,) = plot_run.read_runs(files["steps"])
    with h5py.File(files["steps"], "r") as f:
        g = f["runs/run"]
        state, ref, control = g["state"][()], g["reference"][()], g["control"][()]
        step_t, step_u = g["steps/t"][()], g["steps/control"][()]
    expected = ref[:, [3, 4, 5]] - state[:, [6, 8, 10]]  # x_d - x, y_d - y, z_d - z
    assert np.abs(expected).max() > 1e-3  # a run that tracks, not zeros
    np.testing.assert_array_equal(plot_run.position_error(run), expected)
    drawn = {stem: fig for stem, fig, _ in plot_run.figures(run)}
    for i in range(3):
        np.testing.assert_array_equal(drawn["errors"].axes[i].lines[0].get_ydata(), expected[:, i])
    norm = drawn["errors"].axes[3].lines[0].get_ydata()
    np.testing.assert_allclose(norm, np.linalg.norm(expected, axis=1), rtol=1e-15)
    for i, ax in enumerate(drawn["controls"].axes):
        steps_line, grid_line = ax.lines[0], ax.lines[1]
        np.testing.assert_array_equal(steps_line.get_xdata(), step_t)
        np.testing.assert_array_equal(steps_line.get_ydata(), step_u[:, i])
        np.testing.assert_array_equal(grid_line.get_ydata(), control[:, i])
    # The zoom: 1 s from the metrics window's start (the second half: 1 s), one marker a step.
    a, b = plot_run.zoom_window(run)
    assert (a, b) == (1.0, 2.0)
    inside = (step_t >= a) & (step_t <= b)
    for i, ax in enumerate(drawn["controls_zoom"].axes):
        line = ax.lines[0]
        assert line.get_marker() == "."
        np.testing.assert_array_equal(line.get_xdata(), step_t[inside])
        np.testing.assert_array_equal(line.get_ydata(), step_u[inside, i])


def test_draw_takes_a_quadsim_run(tmp_path):
    plot_run = plot_run_module()
    run = quadsim.simulate(quadsim.Config({"scenario.t_final": 1.0}), record_steps=True)
    written = plot_run.draw(run, tmp_path / "run", dpi=30)
    assert sorted(p.stem for p in written) == sorted(ALWAYS | {"controls_zoom"})
    assert all(p.is_file() and p.parent == tmp_path / "run" for p in written)
    np.testing.assert_array_equal(plot_run.position_error(plot_run.run_from_object(run)),
                                  run.reference[:, 3:6] - run.state[:, [6, 8, 10]])
    event = quadsim.simulate(quadsim.Config({"scenario.t_final": 1.0, "controller.switching": "sign",
                                             "controller.switching_mode": "event"}))
    written = plot_run.draw(event, tmp_path / "event", run_name="sign_event", dpi=30)
    assert sorted(p.stem for p in written) == sorted(ALWAYS | {"events"})
    assert "run sign_event (nominal, sign, event" in (plot_run.run_from_object(event, "sign_event").title())
    with pytest.raises(plot_run.PlotInputError, match="object has no t, state"):
        plot_run.draw(object(), tmp_path / "nothing")
    with pytest.raises(FileNotFoundError, match="no such file"):
        plot_run.draw(tmp_path / "missing.h5", tmp_path / "nothing")


def test_simulate_plot_draws_beside_the_results_file(tmp_path):
    out = tmp_path / "results" / "hover.h5"
    code, stdout, err = run_simulate("--set", "scenario.t_final=1", "--record-steps", "--plot", "--out", out)
    assert code == 0, err
    figures = tmp_path / "results" / "figures" / "hover"
    assert f"plot_run.py: wrote 6 figures of /runs/run and index.txt to {figures}" in stdout
    assert {p.stem for p in figures.glob("*.png")} == ALWAYS | {"controls_zoom"}
    # --figures names the folder (and implies --plot); -q keeps the script quiet too.
    code, stdout, err = run_simulate("--set", "scenario.t_final=1", "--run-name", "short", "--figures",
                                     tmp_path / "mine", "-q", "--out", tmp_path / "short.h5")
    assert code == 0, err
    assert stdout == "" and err == ""
    assert {p.stem for p in (tmp_path / "mine").glob("*.png")} == ALWAYS
    # The script the binary ran is the build's copy beside it, not the source tree's.
    assert (BIN_DIR / ".." / "share" / "quadsim" / "scripts" / "plot_run.py").resolve().read_text() == \
        SCRIPT.read_text()
