"""The plot scripts of the binaries (scripts/plot_*.py): every one takes --out (argparse
would refuse it with a usage message otherwise) and turns bad input into one line and
exit code 2; and the figures show what their titles claim:
plot_paper.py's files are named after the law they show and its controls and surfaces
are drawn per run on their own scales, its and plot_chattering_study.py's zooms mark
every accepted step of the file, plot_robustness.py's failure map is a grid of panels
with a legend each."""
import importlib.util
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import BIN_DIR, SOURCE_DIR

SCRIPTS = ("plot_paper", "plot_robustness", "plot_integrator_study", "plot_ivp_testset", "plot_chattering_study",
           "plot_run")


def module(name):
    spec = importlib.util.spec_from_file_location(name, SOURCE_DIR / "scripts" / f"{name}.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def script(name, *args):
    p = subprocess.run([sys.executable, str(SOURCE_DIR / "scripts" / f"{name}.py"), *map(str, args)],
                       capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def binary(name, *args):
    p = subprocess.run([str(BIN_DIR / name), *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


class Saved:
    """A stand-in for a script's Figures: keeps what would be saved."""

    def __init__(self):
        self.figures = {}

    def save(self, fig, name, caption, **_):
        self.figures[name] = (fig, caption)


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "paper.h5"
    binary("paper_reproduction", "--set", "scenario.t_final=11", "--threads", "2", "--no-plots", "--out", out)
    return out


@pytest.mark.parametrize("name", SCRIPTS)
def test_bad_input_is_one_line_and_exit_2(tmp_path, name):
    (tmp_path / "text.h5").write_text("not hdf5\n")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["program"] = "something_else"
        f.create_group("nothing")
    # (a folder for the file: test_plot_run.py; each case is a process, half a second of imports)
    for path, what in ((tmp_path / "missing.h5", "no such file"), (tmp_path / "text.h5", "not an HDF5 file"),
                       (tmp_path / "other.h5", "")):
        code, out, err = script(name, path, "--out", tmp_path / "figures")
        assert code == 2, (path, out, err)
        assert len(err.splitlines()) == 1 and err.startswith(f"{name}.py: {path}: {what}"), (path, err)
    assert not (tmp_path / "figures").exists()


def test_ivp_testset_keeps_out_dir_as_another_name_of_out(tmp_path):
    binary("ivp_testset", "--problem", "hires", "--integrator", "rk45", "--rtol", "1e-6", "--no-plots",
           "--out", tmp_path / "ivp.h5")
    for flag, folder in (("--out", "new"), ("--out-dir", "old")):
        code, out, err = script("plot_ivp_testset", tmp_path / "ivp.h5", flag, tmp_path / folder)
        assert code == 0, err
        assert (tmp_path / folder / "hires.png").is_file()


def test_paper_figures_are_named_after_the_law_they_show(paper, tmp_path):
    code, _, err = script("plot_paper", paper, "--out", tmp_path, "--dpi", "30")
    assert code == 0, err
    drawn = {p.stem for p in tmp_path.glob("*.png")}
    assert {"fig3_trajectory_3d_adaptive_integral", "fig3b_trajectory_3d_adaptive",
            "fig3b_trajectory_3d_adaptive_offset", "fig6_x_adaptive_integral", "fig7_y_adaptive_integral"} <= drawn
    assert not drawn & {"fig3_trajectory_3d_adaptive", "fig6_x_adaptive", "fig7_y_adaptive"}
    captions = dict(line.split(": ", 1) for line in (tmp_path / "index.txt").read_text().splitlines())
    assert "adaptive law adaptive_integral" in captions["fig3_trajectory_3d_adaptive_integral.png"]
    assert captions["fig3b_trajectory_3d_adaptive.png"].endswith("adaptive law adaptive")
    assert "adaptive_integral run" in captions["fig6_x_adaptive_integral.png"]


def test_paper_controls_are_drawn_per_run_on_their_own_scales(paper):
    plot_paper = module("plot_paper")
    _, runs = plot_paper.load(str(paper))
    saved = Saved()
    plot_paper.fig_per_run(saved, runs, "control", "controls", "title", "caption")
    fig, _ = saved.figures["controls"]
    axes = np.array(fig.axes).reshape(len(runs), 4)
    spans = []
    for row, (name, run) in zip(axes, runs.items()):
        for i, ax in enumerate(row):
            data = run["control"].data[:, i]
            np.testing.assert_array_equal(ax.lines[0].get_ydata(), data)
            low, high = ax.get_ylim()
            # its own data fills the panel (matplotlib's 5 % margins), whatever the other runs do
            assert low <= data.min() and data.max() <= high
            assert high - low <= 1.2 * (data.max() - data.min()) + 1e-12, (name, i)
            spans.append(high - low)
    assert max(spans[1::4]) > 2 * min(spans[1::4])  # the runs' U2 differ: one shared axis would flatten some


def test_paper_zoom_marks_every_accepted_step(paper):
    plot_paper = module("plot_paper")
    _, runs = plot_paper.load(str(paper))
    saved = Saved()
    plot_paper.fig_per_run(saved, runs, "control", "controls_zoom", "title", "caption", window=plot_paper.ZOOM,
                           steps=True)
    fig, _ = saved.figures["controls_zoom"]
    axes = np.array(fig.axes).reshape(len(runs), 4)
    a, b = plot_paper.ZOOM
    with h5py.File(paper, "r") as f:
        for row, name in zip(axes, runs):
            t, u = f[f"runs/{name}/steps/t"][()], f[f"runs/{name}/steps/control"][()]
            inside = (t >= a) & (t <= b)
            assert inside.sum() > 10
            for i, ax in enumerate(row):
                line = ax.lines[0]
                assert line.get_marker() == "."
                np.testing.assert_array_equal(line.get_xdata(), t[inside])
                np.testing.assert_array_equal(line.get_ydata(), u[inside, i])
                assert f"{inside.sum()} accepted steps" in ax.texts[0].get_text()


def test_chattering_zoom_draws_each_cell_on_its_accepted_steps_and_scale(tmp_path):
    out = tmp_path / "chattering.h5"
    binary("chattering_study", "--quick", "--no-plots", "--threads", "2", "--out", out)
    plot_chattering_study = module("plot_chattering_study")
    saved = Saved()
    with h5py.File(out, "r") as f:
        cells = plot_chattering_study.zoom_cells(f)
        paths = [path for path, _ in cells]
        assert "zoom/nominal/sign/rk4_h1e-3" in paths and "zoom/nominal/sampled_1kHz/rk45" in paths
        fig = plot_chattering_study.zoom_figure(saved, f)
        assert "chattering_zoom" in saved.figures
        axes = np.array(fig.axes).reshape(len(cells), 2)
        u2_span = {}
        for row, path in zip(axes, paths):
            t, u = f[path]["t"][()], f[path]["control"][()]
            for col, ax in enumerate(row):
                line = ax.lines[0]
                assert line.get_marker() == "."
                np.testing.assert_array_equal(line.get_xdata(), t)
                np.testing.assert_array_equal(line.get_ydata(), u[:, col])
            low, high = row[1].get_ylim()
            u2_span[path] = high - low
            assert high - low <= 1.2 * np.ptp(u[:, 1]) + 1e-12
    # The integrator-made chattering (hundredths of a newton) keeps its own axis beside
    # the sampled sign's (tenths).
    assert u2_span["zoom/nominal/sign/rk4_h1e-3"] < 0.1 < u2_span["zoom/nominal/sampled_1kHz/rk45"]
    code, _, err = script("plot_chattering_study", out, "--out", tmp_path / "figures", "--dpi", "30")
    assert code == 0, err
    assert (tmp_path / "figures" / "chattering_zoom.png").is_file()


ROBUSTNESS_SWEEP = """
[scenario]
t_final = 2.0
[integrator]
name = "rk45"
[envelope]
tilt_max_deg = 60.0
position_error_max = 3.0
[sweep]
seed = 7
samples = 3
save_trajectories = "none"
[sweep.variants]
nominal = { "controller.reaching_law" = "nominal" }
adaptive = { "controller.reaching_law" = "adaptive" }
adaptive_offset = { "controller.reaching_law" = "adaptive_offset" }
adaptive_integral = { "controller.reaching_law" = "adaptive_integral" }
sign_event = { "controller.reaching_law" = "nominal", "controller.switching" = "sign", "controller.switching_mode" = "event" }
[sweep.grid]
"scenario.disturbance_amplitude" = [0.0, 1.0, 2.0]
[sweep.random]
"scenario.disturbance_frequency" = { distribution = "uniform", low = 0.5, high = 5.0 }
"""


def test_robustness_failure_map_is_a_grid_with_a_legend_per_panel(tmp_path):
    spec = tmp_path / "robustness.toml"
    spec.write_text(ROBUSTNESS_SWEEP)
    binary("sweep", spec, "--threads", "2", "--out", tmp_path / "robustness.h5")
    code, _, err = script("plot_robustness", tmp_path / "robustness.h5", "--out", tmp_path / "figures")
    assert code == 0, err
    width, height = png_size(tmp_path / "figures" / "robustness_failures.png")
    assert width <= 2000 and width / height < 2.0, (width, height)  # it was a 1920 x 432 strip
    plot_robustness = module("plot_robustness")
    cols, _, q0 = plot_robustness.load(str(tmp_path / "robustness.h5"))
    laws, _, _ = plot_robustness.summarize(cols, q0)
    fig = plot_robustness.failure_map(cols, laws, q0)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 5 and len(fig.axes) == 6  # two rows of three, the sixth hidden
    for ax, law in zip(panels, laws):
        runs = int(np.sum(cols["variant"] == law))
        assert ax.get_title().endswith(f"of {runs} lost")
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        ok = int(np.sum((cols["variant"] == law) & (cols["status_code"] == 0)))
        assert legend[0] == f"ok ({ok})" and legend[1].startswith("left the envelope ("), legend
