"""Margins on the simulated plant: the sampled plant's delays exact, the controller's matrices
equal to its runtime, our grid against python-control and closed-loop eigenvalues."""
import numpy as np
import pytest

from control_loop import loop_margins as lm
from control_loop.controllers import build_controller
from control_loop.motor import BW500_MOTOR
from control_loop.sensors import NOISE
from control_loop.timing import CAMERA_TIMING, CameraTiming, latency_samples

L_CAM = CAMERA_TIMING.latency_s / 0.05
SIG2 = (NOISE.camera_position_sigma_m, NOISE.camera_angle_sigma_rad)


def test_camera_timing_and_latency_in_samples():
    t = CameraTiming(exposure_s=0.004, readout_s=0.020, processing_s=0.005)
    assert t.latency_s == pytest.approx(0.027)          # 2 ms half exposure + 20 + 5
    assert latency_samples(0.1, 0.05) == 2.0            # whole samples stay whole
    assert latency_samples(0.027, 0.05) == pytest.approx(0.54)
    with pytest.raises(ValueError, match="readout_s"):
        CameraTiming(readout_s=-1)


def test_one_extra_sample_is_z_to_the_minus_one():
    # The sampled plant with the camera one sample later is z^-1 times the nominal one on the
    # delayed outputs, at every frequency (exact: both from the same hold).
    w = np.array([0.3, 3.0, 12.0, 40.0])
    z = np.exp(1j * w * 0.05)
    outs = ("position", "camera_angle")
    P0 = lm._freq(*lm.sampled_plant(outs, L_CAM, motor=BW500_MOTOR), 0.0, z)
    P1 = lm._freq(*lm.sampled_plant(outs, L_CAM + 1.0, motor=BW500_MOTOR), 0.0, z)
    np.testing.assert_allclose(P1, P0 / z[:, None, None], rtol=1e-9)


@pytest.mark.parametrize("kind", ["camera-lqg", "camera-lqg late", "lqg-ltr", "pole-placement"])
def test_controller_matrices_reproduce_the_runtime_controller(kind):
    # Drive the runtime controller (steady-state filter gain, no gate, zero reference, linear
    # range) and its state-space (y -> -u) with the same measurements: same forces. The
    # default's latency identification is a switch between such loops: "camera-lqg" is the
    # nominal loop (no bank), "camera-lqg late" the loop once one extra sample has been
    # identified (filter and gains of the late design; the bank's switching held off).
    design = None
    if kind.startswith("camera-lqg"):
        from control_loop.camera_lqg import CameraLqgDesign
        from control_loop.latency_id import LatencyIdentification

        ident = None if kind == "camera-lqg" else LatencyIdentification(switch_nats=1e12)
        design = CameraLqgDesign(identification=ident)
    ctrl = build_controller(kind.split()[0], latency_samples=L_CAM, gate_probability=None,
                            u_limit_N=None, design=design)
    if kind == "camera-lqg late":
        ctrl.use_latency(L_CAM + 1.0)
        assert ctrl.estimator.latency_samples == pytest.approx(L_CAM + 1.0)
    sig = np.asarray(SIG2[:len(ctrl.outputs)])
    parts = lm.controller_parts(ctrl, sig)
    Ac, Bc, Cc, Dc = lm.observer_controller_ss(parts)
    # start the runtime filter in its steady state at these sigmas: the gain the matrices use
    from control_loop.kalman import steady_state_gain

    m = ctrl.estimator.model
    Q = m.Q + 1e-12 * np.eye(m.F.shape[0])      # the regulariser the steady state uses
    ctrl.estimator.kf.Q = Q
    ctrl.estimator.kf.P = steady_state_gain(m.F, m.H, Q, np.diag(sig ** 2)).P_pred
    if kind.startswith("camera-lqg"):
        ctrl.friction = None                           # nonlinear: the margins leave it out
    rng = np.random.default_rng(0)
    xc = np.zeros(Ac.shape[0])
    for k in range(40):
        y = rng.normal(0, 1e-3, len(ctrl.outputs))
        z = y if len(y) > 1 else float(y[0])
        u_rt = ctrl.step(z, sig if len(sig) > 1 else float(sig[0]), 0.0).u_N
        u_ss = -(Cc @ xc + Dc @ y).item()
        xc = Ac @ xc + Bc @ y
        # the runtime's gain stays the steady one (P at the DARE's fixed point): rounding only
        assert u_rt == pytest.approx(u_ss, rel=1e-6, abs=1e-12)


def test_grid_disk_margin_matches_python_control_and_eigenvalues():
    ctrl = build_controller("camera-lqg", latency_samples=L_CAM)
    a = lm.loop_margins(ctrl, SIG2, L_CAM, 0.0, motor=BW500_MOTOR)
    assert a.stable and a.max_abs_eig < 1
    # same loop, same grid: python-control's balanced disk margin agrees to rounding
    assert a.margins.disk_margin == pytest.approx(a.disk_margin_control, rel=1e-6)
    # the delay margin by eigenvalues: stable just below it, unstable just above
    dm = lm.delay_margin_samples(ctrl, SIG2, L_CAM, motor=BW500_MOTOR, tol=0.005)
    assert 0.5 < dm < 3.0
    assert lm.loop_margins(ctrl, SIG2, L_CAM, dm - 0.02, motor=BW500_MOTOR).stable
    assert not lm.loop_margins(ctrl, SIG2, L_CAM, dm + 0.02, motor=BW500_MOTOR).stable


def test_unstable_loop_is_flagged_while_disk_margins_reports_a_number():
    # Pole placement with the camera 1.5 samples later than its filter believes: unstable
    # by eigenvalues; control.disk_margins still returns a margin for the frequency response
    # (PAPER-NOTES: spurious margins on this unstable discrete loop). The report says so.
    ctrl = build_controller("pole-placement", latency_samples=L_CAM)
    b = lm.loop_margins(ctrl, NOISE.camera_position_sigma_m, L_CAM, 1.0, motor=BW500_MOTOR)
    assert not b.stable and b.max_abs_eig > 1
    assert b.disk_margin_control > 0
