"""The installed tree (cmake --install into QUADSIM_INSTALL_PREFIX, the fixture test
Install.Tree): its layout, the Python module imported from the prefix outside the build
tree, and an installed binary drawing with the installed plot scripts."""
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from conftest import SOURCE_DIR, assert_same_run, run_simulate  # noqa: E402

PREFIX = Path(os.environ.get("QUADSIM_INSTALL_PREFIX", "build/install-test"))


def site_dir():
    found = sorted(PREFIX.glob("lib/python3*/dist-packages"))
    assert len(found) == 1, found
    return found[0]


def clean_env(**extra):
    dropped = ("PYTHONPATH", "QUADSIM_BIN_DIR", "QUADSIM_SOURCE_DIR", "QUADSIM_SCRIPTS")
    env = {k: v for k, v in os.environ.items() if k not in dropped}
    env.update(extra)
    return env


def test_installed_tree_layout():
    for name in ("models", "controllers", "integrators", "ivp_problems", "engine", "io", "analysis", "cli"):
        assert (PREFIX / "lib" / f"libquadsim_{name}.a").is_file(), name
    for header in ("models/quadrotor.hpp", "engine/simulation.hpp", "engine/switched/event_driver.hpp",
                   "integrators/registry.hpp", "integrators/testset/problems.hpp", "io/run_schema.hpp",
                   "analysis/metrics.hpp", "config/toml.hpp"):
        assert (PREFIX / "include/quadsim" / header).is_file(), header
    for f in ("quadsimConfig.cmake", "quadsimConfigVersion.cmake", "quadsimTargets.cmake"):
        assert (PREFIX / "lib/cmake/quadsim" / f).is_file(), f
    for binary in ("simulate", "paper_reproduction", "integrator_study", "ivp_testset"):
        assert os.access(PREFIX / "bin" / binary, os.X_OK), binary
    for script in SOURCE_DIR.glob("scripts/plot_*.py"):
        assert (PREFIX / "share/quadsim/scripts" / script.name).is_file(), script.name
    assert (PREFIX / "share/quadsim/configs/paper.toml").is_file()
    assert (site_dir() / "quadsim.pyi").is_file()


def test_installed_module_imports_outside_the_build_tree(tmp_path):
    config = tmp_path / "short.toml"
    config.write_text('[scenario]\nt_final = 4.0\n[controller]\nreaching_law = "adaptive_offset"\n')
    script = tmp_path / "use_quadsim.py"
    script.write_text(
        "import sys, quadsim\n"
        "print(quadsim.__file__)\n"
        "run = quadsim.simulate(quadsim.Config(sys.argv[1]))\n"
        "run.save(sys.argv[2])\n"
        "print(run.status.name, len(run.t))\n")
    p = subprocess.run([sys.executable, str(script), str(config), str(tmp_path / "installed.h5")],
                       capture_output=True, text=True, cwd=tmp_path, env=clean_env(PYTHONPATH=str(site_dir())))
    assert p.returncode == 0, p.stderr
    module_file, status = p.stdout.splitlines()
    assert Path(module_file).resolve().parent == site_dir().resolve()
    assert status == "ok 401"
    code, _, err = run_simulate(config, "--out", tmp_path / "cli.h5", "-q")
    assert code == 0, err
    assert_same_run(tmp_path / "cli.h5", tmp_path / "installed.h5")


def test_installed_binary_draws_with_the_installed_scripts(tmp_path):
    p = subprocess.run([str(PREFIX / "bin/ivp_testset"), "--problem", "arenstorf", "--integrator", "rk45",
                        "--rtol", "1e-6", "--out", str(tmp_path / "ivp.h5")],
                       capture_output=True, text=True, cwd=tmp_path, env=clean_env())
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"plots: {tmp_path / 'ivp'}" in p.stdout, p.stdout
    assert list((tmp_path / "ivp").glob("*.png"))


def test_installed_module_plots_with_the_installed_scripts(tmp_path):
    script = tmp_path / "plot_with_quadsim.py"
    script.write_text(
        "import sys, quadsim\n"
        "paths = quadsim.plot(quadsim.simulate({'scenario': {'t_final': 1.0}}), sys.argv[1])\n"
        "print(sys.modules['quadsim_plot_run'].__file__)\n"
        "print(len(paths), all(p.is_file() for p in paths))\n")
    p = subprocess.run([sys.executable, str(script), str(tmp_path / "figures")], capture_output=True, text=True,
                       cwd=tmp_path, env=clean_env(PYTHONPATH=str(site_dir())))
    assert p.returncode == 0, p.stderr
    used, drawn = p.stdout.splitlines()
    assert Path(used) == (PREFIX / "share/quadsim/scripts/plot_run.py").resolve()
    assert drawn == "5 True"
