"""Controllers: paper's poles placed, LQR vs DARE, tracking gains, anti-windup."""
import numpy as np
import pytest
import scipy.linalg

from control_loop import controllers as ctl
from control_loop.paper import K_PAPER, POLES_PAPER_EXACT


@pytest.fixture(scope="module")
def model():
    return ctl.design_model()


def test_pole_placement_places_paper_poles(model):
    K = ctl.pole_placement_gain(model.A, model.B, POLES_PAPER_EXACT)
    poles = np.sort_complex(np.linalg.eigvals(model.A - model.B @ K))
    # A repeated pole is sensitive: eigenvalues of a double root move as sqrt(rounding) ~ 1e-7.
    np.testing.assert_allclose(poles.real, np.sort(POLES_PAPER_EXACT), atol=1e-6)
    # Our gains beside the paper's: K2..K4 agree to 1.3%, K1 differs by ~10% (paper's K1 = 27.17).
    np.testing.assert_allclose(K[0, 1:], K_PAPER[0, 1:], rtol=0.013)
    assert K[0, 0] == pytest.approx(29.94, abs=0.02)


def test_lqr_gain_is_the_dare_gain(model):
    import control

    Q = np.diag([1.0, 0.3, 10.0, 0.0])
    K = ctl.lqr_gain(model.A, model.B, Q, 0.01)
    Kc, _, _ = control.dlqr(model.A, model.B, Q, 0.01)
    np.testing.assert_allclose(K, Kc, rtol=1e-8)
    assert np.max(np.abs(np.linalg.eigvals(model.A - model.B @ K))) < 1


def test_observer_placement_current_form(model):
    poles = np.exp(0.05 * np.array([-10.0, -10.5, -12.0, -12.5]))
    M = ctl.observer_gain_placement(model.A, model.C, poles)
    err = (np.eye(4) - M @ model.C) @ model.A
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(err).real), np.sort(poles), atol=1e-8)


def test_tracking_gains_give_unit_output(model):
    Nx, Nu = ctl.tracking_gains(model.A, model.B, model.C)
    np.testing.assert_allclose(model.A @ Nx + model.B.ravel() * Nu, Nx, atol=1e-12)
    assert (model.C @ Nx).item() == pytest.approx(1.0)


def test_linear_loop_tracks_step_without_offset(model):
    c = ctl.build_controller("lqg-ltr", model, u_limit_N=None, gate_probability=None)
    x = np.zeros(4)
    for _ in range(200):
        out = c.step((model.C @ x).item(), None, 0.1)
        x = model.A @ x + model.B.ravel() * out.u_N
    # Prefilter on the exact design model: zero steady-state error (rounding only).
    assert x[0] == pytest.approx(0.1, abs=1e-6)


def test_saturation_feeds_observer_and_freezes_integrator(model):
    from control_loop.kalman import BallKalman
    from control_loop.ltr import ltr_process_noise

    Aa, Ba = ctl.integral_augment(model.A, model.B, model.C, 0.05)
    Ka = ctl.lqr_gain(Aa, Ba, np.diag([1, 0.3, 10, 0, 5]), 0.01)
    est = BallKalman(model.A, model.B, model.C, ltr_process_noise(model.B, 3.0), 0.5e-3,
                     gate_probability=None)
    c = ctl.ObserverController("pi", Ka[:, :4], est, model.A, model.B, model.C,
                               u_limit_N=0.01, tracking="integral", Ki=Ka[0, 4])
    c.step(0.0, None, 0.1)          # u = 0 (xi starts at 0): not saturated, integrates
    assert c.xi == pytest.approx(0.05 * -0.1)
    x_prior = est.x_plant
    out = c.step(0.0, None, 0.1)
    assert abs(out.u_unsat_N) > 0.01 and abs(out.u_N) == pytest.approx(0.01)
    # Observer anti-windup: the estimator was told the force actually applied.
    x_post = out.x_hat
    np.testing.assert_allclose(est.x_plant, model.A @ x_post + model.B.ravel() * out.u_N,
                               atol=1e-15)
    assert x_prior.shape == (4,)
    # Conditional integration: now saturated, and the error (y - r < 0) would push u further
    # into the limit, so the integrator did not move.
    assert c.xi == pytest.approx(0.05 * -0.1)


def test_unknown_controller_raises(model):
    with pytest.raises(ValueError, match="unknown controller"):
        ctl.build_controller("pid", model)


def test_predictor_form_tracks_too(model):
    # u(k) from x(k|k-1): one sample more lag, same steady state on the design model.
    c = ctl.build_controller("lqg-ltr", model, u_limit_N=None, gate_probability=None,
                             form="predictor")
    x = np.zeros(4)
    for _ in range(300):
        out = c.step((model.C @ x).item(), None, 0.1)
        x = model.A @ x + model.B.ravel() * out.u_N
    assert x[0] == pytest.approx(0.1, abs=1e-6)
    with pytest.raises(ValueError, match="form"):
        ctl.build_controller("lqg-ltr", model, form="filtered")
