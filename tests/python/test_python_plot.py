"""quadsim.plot: scripts/plot_run.py's figures of a Run (drawn in a process of its own,
to check the caller's matplotlib backend, open pyplot figures and rcParams are kept); where they go by default and
where the script is found (QUADSIM_SCRIPTS first), with a stand-in script that records
what it is given."""
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import quadsim

ALWAYS = {"trajectory_3d", "position", "errors", "controls", "surfaces"}

STAND_IN = '''
import pathlib
calls = []
def draw(source, out_dir, run_name=None):
    calls.append((source, out_dir, run_name))
    return [str(pathlib.Path(out_dir) / "figure.png")]
'''


@pytest.fixture(scope="module")
def run():
    return quadsim.simulate({"scenario": {"t_final": 1.0}})


@pytest.fixture
def stand_in(tmp_path, monkeypatch):
    """A plot_run.py in $QUADSIM_SCRIPTS that records its calls."""
    folder = tmp_path / "my_scripts"
    folder.mkdir()
    (folder / "plot_run.py").write_text(STAND_IN)
    monkeypatch.setenv("QUADSIM_SCRIPTS", str(folder))
    return folder


def calls():
    return sys.modules["quadsim_plot_run"].calls


def test_draws_the_figures_and_keeps_the_callers_backend_and_figures(tmp_path):
    # A session with pyplot imported and a figure open, on a backend other than Agg (any
    # switch of the backend closes pyplot's figures): two plots leave all of it as it was.
    script = textwrap.dedent("""
        import matplotlib
        matplotlib.use("pdf")
        import matplotlib.pyplot as plt
        fig = plt.figure()
        plt.plot([0.0, 1.0], [1.0, 2.0])
        style = dict(matplotlib.rcParams)
        import quadsim, sys
        run = quadsim.simulate({"scenario": {"t_final": 1.0}}, record_steps=True)
        quadsim.plot(run, sys.argv[1] + "_first")
        paths = quadsim.plot(run, sys.argv[1])
        print(matplotlib.get_backend())
        print(plt.get_fignums() == [fig.number], plt.gcf() is fig, len(fig.axes[0].lines),
              dict(matplotlib.rcParams) == style)
        print(" ".join(sorted(type(p).__name__ + ":" + str(p) for p in paths)))
    """)
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "QUADSIM_SCRIPTS")}
    out = tmp_path / "figs"
    p = subprocess.run([sys.executable, "-c", script, str(out)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    backend, kept, paths = p.stdout.splitlines()
    assert backend == "pdf"
    assert kept == "True True 1 True", kept  # the one open figure, current, with its line; rcParams as they were
    paths = [Path(item.split(":", 1)[1]) for item in paths.split() if item.startswith("PosixPath:")]
    assert {q.stem for q in paths} == ALWAYS | {"controls_zoom"} and {q.parent for q in paths} == {out}
    assert all(q.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for q in paths)
    index = (out / "index.txt").read_text().splitlines()
    assert sorted(line.split(":")[0] for line in index) == sorted(q.name for q in paths)


def test_quadsim_scripts_is_searched_first(run, stand_in, tmp_path):
    assert quadsim.plot(run, tmp_path / "figs") == [tmp_path / "figs" / "figure.png"]
    assert Path(sys.modules["quadsim_plot_run"].__file__) == (stand_in / "plot_run.py").resolve()
    source, out_dir, run_name = calls()[-1]
    assert source is run and Path(out_dir) == tmp_path / "figs" and run_name is None


def test_the_default_folders_are_those_of_the_binaries(run, stand_in, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    quadsim.plot(run)
    assert Path(calls()[-1][1]) == Path("results/figures/run")
    run.save("out/paper.h5", name="nominal")
    quadsim.plot(quadsim.load("out/paper.h5")["nominal"])
    assert Path(calls()[-1][1]) == Path("results/figures/nominal")
    quadsim.plot("out/paper.h5")
    assert calls()[-1][0] == "out/paper.h5" and Path(calls()[-1][1]) == Path("out/figures/paper")
    quadsim.plot(Path("out/paper.h5"), "elsewhere", run_name="nominal")
    assert calls()[-1][1:] == ("elsewhere", "nominal")


def test_bad_input(run, tmp_path, monkeypatch):
    with pytest.raises(TypeError, match=r"quadsim.plot\(42\): expected a quadsim.Run"):
        quadsim.plot(42)
    monkeypatch.setenv("QUADSIM_SCRIPTS", str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match="QUADSIM_SCRIPTS=.*nowhere has no plot_run.py"):
        quadsim.plot(run, tmp_path / "figs")


def test_a_module_without_scripts_beside_it_says_where_it_looked(tmp_path):
    # The module copied to a folder of its own: no share/quadsim/scripts near it.
    alone = tmp_path / "lib" / "site"
    alone.mkdir(parents=True)
    shutil.copy(quadsim.__file__, alone)
    script = "import quadsim; quadsim.plot(quadsim.simulate({'scenario': {'t_final': 0.5}}), 'figs')"
    env = {k: v for k, v in os.environ.items() if k != "QUADSIM_SCRIPTS"}
    env["PYTHONPATH"] = str(alone)
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 1
    assert "FileNotFoundError: quadsim.plot: plot_run.py not found beside the module (" in p.stderr, p.stderr
    assert "QUADSIM_SCRIPTS is not set" in p.stderr and str(tmp_path / "lib/share/quadsim/scripts") in p.stderr
