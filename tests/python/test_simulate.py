"""quadsim.simulate's call forms (a Config, a dict, a TOML file or text, overrides on top),
its progress report (a callable, or a tqdm bar) and Ctrl-C (KeyboardInterrupt with the
run so far as its attribute run, status INTERRUPTED)."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
import types
from pathlib import Path

import h5py
import numpy as np
import pytest

import quadsim
from conftest import assert_python_runs_during

SHORT = {"scenario": {"t_final": 2.0}, "controller": {"reaching_law": "adaptive_integral"}}


def same_run(a, b):
    assert a.status.name == b.status.name
    for name in ("t", "state", "aux_state", "control", "surface", "gain", "reference"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.tobytes() == y.tobytes(), name


def test_a_config_a_dict_a_file_and_toml_text_give_the_same_run(tmp_path):
    reference = quadsim.simulate(quadsim.Config(SHORT))
    text = '[scenario]\nt_final = 2.0\n[controller]\nreaching_law = "adaptive_integral"\n'
    path = tmp_path / "short.toml"
    path.write_text(text)
    for form in (SHORT, {"scenario.t_final": 2.0, "controller.reaching_law": "adaptive_integral"}, path, str(path),
                 text):
        run = quadsim.simulate(form)
        same_run(run, reference)
        assert run.config == reference.config
    assert quadsim.simulate(config=quadsim.Config(SHORT)).t.shape == (201,)  # the keyword, as before


def test_overrides_are_set_on_top_and_leave_the_config_alone():
    base = quadsim.Config(SHORT)
    by_hand = base.copy()
    by_hand.set("scenario.t_final", 1.5)
    by_hand.set("controller.epsilon", 0.02)
    expected = quadsim.simulate(by_hand)
    for overrides in ({"scenario.t_final": 1.5, "controller.epsilon": 0.02},
                      {"scenario": {"t_final": 1.5}, "controller": {"epsilon": 0.02}}):
        run = quadsim.simulate(base, overrides)
        same_run(run, expected)
        assert run.t[-1] == 1.5 and run.config["controller.epsilon"] == 0.02
        assert "# set scenario.t_final = 1.5" in run.config.source
    assert base["scenario.t_final"] == 2.0  # unchanged
    same_run(quadsim.simulate(SHORT, {"scenario.t_final": 1.5, "controller.epsilon": 0.02}), expected)
    # An alias and the key it sets, the general before the particular as in a file.
    run = quadsim.simulate(quadsim.Config(), {"disturbance.x.sinusoid.amplitude": 0.5,
                                              "scenario.disturbance_amplitude": 1.0, "scenario.t_final": 1.0})
    assert run.config["disturbance.x.sinusoid.amplitude"] == 0.5
    assert run.config["disturbance.y.sinusoid.amplitude"] == 1.0


def test_bad_overrides_raise_the_messages_of_config_set():
    cfg = quadsim.Config()
    for key, value in (("controller.epsilonn", 1.0), ("controller.switching", "sgn"), ("scenario.t_final", -1.0),
                       ("controller.c", [1.0, 2.0])):
        with pytest.raises(quadsim.ConfigError) as by_set:
            cfg.copy().set(key, value)
        with pytest.raises(quadsim.ConfigError) as by_override:
            quadsim.simulate(cfg, {key: value})
        assert str(by_override.value) == str(by_set.value), key
    with pytest.raises(quadsim.ConfigError, match="did you mean"):
        quadsim.simulate({"controller": {"epsilonn": 1.0}})
    # Relations between keys: checked with the overrides in place.
    with pytest.raises(quadsim.ConfigError, match="output_dt"):
        quadsim.simulate(cfg, {"scenario.output_dt": 5.0, "scenario.t_final": 1.0})
    with pytest.raises(TypeError, match=r"overrides = \['scenario.t_final'\]: expected a dict"):
        quadsim.simulate(cfg, ["scenario.t_final"])
    with pytest.raises(TypeError, match="expected a quadsim.Config, a dict"):
        quadsim.simulate(42)
    with pytest.raises(quadsim.ConfigError, match="no-such.toml"):
        quadsim.simulate("no-such.toml")


def test_record_steps_positional_and_keyword():
    cfg = quadsim.Config({"scenario": {"t_final": 0.5}})
    assert quadsim.simulate(cfg).steps is None
    assert quadsim.simulate(cfg, True).steps is not None  # the earlier simulate(config, record_steps)
    assert quadsim.simulate(cfg, record_steps=True).steps["t"].size > 0
    assert quadsim.simulate(cfg, {"scenario.t_final": 0.2}, record_steps=True).steps["t"][-1] == 0.2


# About a second and a half of integration on this machine's kind (0.17 s per 100 s).
LONG = {"scenario": {"t_final": 1000.0, "output_dt": 0.1}}


def test_progress_is_called_a_few_times_a_second_and_at_the_end():
    calls = []
    start = time.perf_counter()
    run = quadsim.simulate(LONG, progress=lambda t, t_final: calls.append((time.perf_counter(), t, t_final)))
    elapsed = time.perf_counter() - start
    assert run.status.ok
    assert all(t_final == 1000.0 for _, _, t_final in calls)
    times = [t for _, t, _ in calls]
    assert times == sorted(times) and times[-1] == 1000.0
    assert len(calls) <= elapsed / 0.25 + 2, (len(calls), elapsed)
    if elapsed > 0.8:  # a report at least every 0.25 s + the 50 ms check (and one at the end)
        assert len(calls) >= 3, (len(calls), elapsed)
        assert 0.0 < times[0] < 1000.0
    gaps = np.diff([c[0] for c in calls[:-1]])  # the last call, at the end, may follow a report closely
    assert (gaps >= 0.2).all(), gaps  # never more often than every 0.25 s (a tick of slack)


def test_a_short_run_reports_once():
    calls = []
    quadsim.simulate({"scenario": {"t_final": 0.5}}, progress=lambda t, t_final: calls.append((t, t_final)))
    assert calls == [(0.5, 0.5)]


def test_progress_true_draws_a_tqdm_bar(capfd):
    import tqdm  # noqa: F401 (a dependency: its absence fails the test, as it should)
    run = quadsim.simulate({"scenario": {"t_final": 3.0}}, progress=True)
    assert run.status.ok
    err = capfd.readouterr().err
    assert "quadsim.simulate" in err and "100%" in err and "t = 3 / 3 s" in err, err


def test_progress_true_without_tqdm_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm raises ImportError
    with pytest.raises(ModuleNotFoundError, match="python3-tqdm.*or pass a callable progress"):
        quadsim.simulate({"scenario": {"t_final": 0.5}}, progress=True)
    with pytest.raises(TypeError, match="progress = 'yes': expected None, True"):
        quadsim.simulate({"scenario": {"t_final": 0.5}}, progress="yes")
    assert quadsim.simulate({"scenario": {"t_final": 0.5}}, progress=False).status.ok


def test_an_exception_of_the_callable_stops_the_run_and_carries_it():
    class Enough(Exception):
        pass

    def progress(t, t_final):
        raise Enough(f"at {t}")

    with pytest.raises(Enough) as caught:
        quadsim.simulate(LONG, progress=progress)
    run = caught.value.run
    assert run.status.name == "INTERRUPTED" and run.status.code == 9
    assert "INTERRUPTED: stopped on request" in run.status.message
    assert 0 < len(run.t) < 10001 and run.t[-1] < 1000.0
    assert run.status.t_reached >= run.t[-1]
    assert np.isnan(run.metrics["rms_position_error"]) and run.metric_reasons["rms_position_error"]


def test_an_exception_that_refuses_the_run_attribute_is_raised_as_it_is(monkeypatch):
    # (__slots__ would not do: an exception keeps BaseException's __dict__.)
    class Sealed(Exception):
        def __setattr__(self, name, value):
            raise AttributeError(f"Sealed takes no attribute {name}")

    def progress(t, t_final):
        raise Sealed(f"enough at {t}")

    unraisable = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    with pytest.raises(Sealed, match="enough at") as caught:
        quadsim.simulate(LONG, progress=progress)
    assert "run" not in vars(caught.value)
    assert [u.exc_type for u in unraisable] == [AttributeError], unraisable
    assert "Sealed takes no attribute run" in str(unraisable[0].exc_value)


def test_a_cpp_exception_while_reporting_stops_the_run(monkeypatch):
    # A stand-in tqdm whose bar's n (the time reported so far) is no number: reading it
    # throws in C++ (not a Python exception), which must stop the run at its next step
    # rather than wait, on leaving, for the whole run.
    class Bar:
        n = "none"

        def __init__(self, **kwargs):
            pass

        def update(self, dt):
            pass

        def close(self):
            pass

    monkeypatch.setitem(sys.modules, "tqdm", types.SimpleNamespace(tqdm=Bar))
    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="Unable to cast"):
        quadsim.simulate({"scenario": {"t_final": 50000.0, "output_dt": 1.0}}, progress=True)
    elapsed = time.perf_counter() - start
    assert elapsed < 5.0, elapsed  # the first report is at 0.25 s; the whole run takes about 50 s


def test_progress_from_a_thread_keeps_the_gil_released():
    calls = []
    assert_python_runs_during(lambda: calls.append(quadsim.simulate(LONG, progress=lambda t, tf: None)))
    assert calls[0].status.ok


CHILD = textwrap.dedent("""
    import signal, sys, time, quadsim
    signal.signal(signal.SIGINT, signal.default_int_handler)  # also when started with SIGINT ignored
    started = []
    def progress(t, t_final):
        if not started:
            started.append(time.perf_counter())
            print("started", flush=True)
    try:
        quadsim.simulate({"scenario": {"t_final": 1.0e5, "output_dt": 1.0}}, progress=progress)
    except KeyboardInterrupt as e:
        run = e.run
        stopped = time.perf_counter()
        print(run.status.name, run.status.code, len(run.t), run.t[-1], run.status.t_reached, flush=True)
        print(bool((run.t[1:] > run.t[:-1]).all()), flush=True)
        run.save(sys.argv[1])
        print("saved", flush=True)
    else:
        print("not interrupted", flush=True)
""")


def test_ctrl_c_raises_keyboard_interrupt_with_the_run_so_far(tmp_path):
    out = tmp_path / "partial" / "run.h5"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=os.environ.copy())
    try:
        assert child.stdout.readline().strip() == "started"
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=60)
        waited = time.perf_counter() - sent
    finally:
        child.kill()
    assert child.returncode == 0, stderr
    lines = stdout.splitlines()
    name, code, samples, t_last, t_reached = lines[0].split()
    assert (name, code) == ("INTERRUPTED", "9")
    assert 1 <= int(samples) < 100001 and float(t_last) < 1.0e5 and float(t_reached) >= float(t_last)
    assert lines[1:] == ["True", "saved"]
    assert waited < 5.0, waited  # stopped at its next step, not at the end of 1e5 s
    assert "quadsim.simulate: stopped at t = " in stderr and "status INTERRUPTED" in stderr, stderr
    with h5py.File(out, "r") as f:
        assert f["runs/run"].attrs["status_code"] == 9
        assert f["runs/run/t"].shape == (int(samples),)


def test_a_thread_that_is_not_the_main_one_runs_without_a_watcher():
    result = {}
    worker = threading.Thread(target=lambda: result.setdefault("run", quadsim.simulate(SHORT)))
    worker.start()
    worker.join()
    same_run(result["run"], quadsim.simulate(SHORT))
