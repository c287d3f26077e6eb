"""The named quantities of a Run (position, position_error, error_norm, rms_position_error,
signal, run["U2"]) against the indexing users wrote by hand (docs/model.md §1: state
columns 6, 8, 10 are x, y, z; reference columns 3..5 are x_d, y_d, z_d)."""
import numpy as np
import pytest

import quadsim


@pytest.fixture(scope="module")
def run():
    return quadsim.simulate({"scenario": {"t_final": 4.0}, "controller": {"reaching_law": "adaptive_integral"}})


def test_positions_velocities_and_attitude_are_views_of_the_state(run):
    for method, columns in (("position", [6, 8, 10]), ("velocity", [7, 9, 11]), ("attitude", [0, 2, 4])):
        v = getattr(run, method)()
        assert v.shape == (len(run.t), 3), method
        assert (v == run.state[:, columns]).all(), method
        assert np.shares_memory(v, run.state) and not v.flags.writeable, method
    assert [run.columns["state"][c] for c in (6, 8, 10)] == ["x", "y", "z"]
    p = run.reference_position()
    assert (p == run.reference[:, 3:6]).all() and np.shares_memory(p, run.reference)
    assert [run.columns["reference"][c] for c in (3, 4, 5)] == ["x_d", "y_d", "z_d"]


def test_position_error_and_its_norm_are_the_hand_computed_ones(run):
    by_hand = run.reference[:, 3:6] - run.state[:, [6, 8, 10]]  # the quickstart's indexing
    e = run.position_error()
    assert e.shape == (len(run.t), 3) and e.tobytes() == by_hand.tobytes()
    assert e.flags.writeable  # a new array, not a view
    np.testing.assert_allclose(run.error_norm(), np.linalg.norm(by_hand, axis=1), rtol=1e-15, atol=0)
    assert np.abs(e).max() > 1e-3  # a real tracking error, not zeros


def test_rms_position_error_is_the_metric_on_its_window(run):
    assert run.rms_position_error() == run.metrics["rms_position_error"]
    norm = np.linalg.norm(run.position_error(), axis=1)
    inside = (run.t >= 0.5) & (run.t <= 3.0)
    np.testing.assert_allclose(run.rms_position_error((0.5, 3.0)), np.sqrt(np.mean(norm[inside] ** 2)), rtol=1e-13)
    assert run.rms_position_error((0.0, 4.0)) != run.rms_position_error()
    with pytest.raises(ValueError, match="rms_position_error"):
        run.rms_position_error((3.0, 9.0))  # beyond the run's 4 s


def test_signals_by_name(run):
    assert (run.signal("U2") == run.control[:, 1]).all()
    assert (run["x"] == run.state[:, 6]).all()
    assert (run["S_z"] == run.surface[:, 5]).all()
    assert (run["x_d"] == run.reference[:, 3]).all()
    assert (run["q_phi"] == run.gain[:, 0]).all()  # the gain in use, before the law's state
    aux_q = run.columns["aux_state"].index("q_phi")
    assert (run["aux_state/q_phi"] == run.aux_state[:, aux_q]).all()
    assert (run["phi_f"] == run.aux_state[:, run.columns["aux_state"].index("phi_f")]).all()
    u2 = run["U2"]
    assert u2.shape == (len(run.t),) and np.shares_memory(u2, run.control) and not u2.flags.writeable
    with pytest.raises(KeyError, match="no signal 'U5' \\(did you mean 'U1'\\?\\).*control: U1, U2, U3, U4"):
        run["U5"]
    with pytest.raises(KeyError, match="no dataset 'controls'"):
        run.signal("controls/U1")


def test_a_loaded_run_has_the_same_quantities(run, tmp_path):
    run.save(tmp_path / "run.h5")
    loaded = quadsim.load(tmp_path / "run.h5")["run"]
    assert loaded.position_error().tobytes() == run.position_error().tobytes()
    assert loaded.rms_position_error() == run.rms_position_error()
    assert (loaded["U4"] == run["U4"]).all()


def test_a_run_that_ends_at_its_first_sample():
    # Outside the envelope at t = 0: one sample, recorded where the run stopped.
    r = quadsim.simulate({"scenario": {"t_final": 1.0, "initial_state": [0.5] + [0.0] * 11},
                          "envelope": {"tilt_max_deg": 10.0}})
    assert r.status.name == "ENVELOPE" and len(r.t) == 1
    assert r.position().shape == (1, 3) and r.error_norm().shape == (1,)
    assert r["phi"][0] == 0.5
