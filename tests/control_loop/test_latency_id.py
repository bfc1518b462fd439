"""The default controller's online identification of the camera's latency
(``control_loop.latency_id.LatencyBank``): it finds an unmodelled extra sample, it does not
move without one, and without a switch it is the plain loop to the bit."""
from __future__ import annotations

import numpy as np
import pytest

from control_loop.camera_lqg import CameraLqgDesign
from control_loop.controllers import build_controller
from control_loop.latency_id import LatencyIdentification
from control_loop.metrics import log_metrics
from control_loop.motor import BW500_MOTOR
from control_loop.params import PAPER, PAPER_DRY
from control_loop.references import square_wave
from control_loop.sensors import IdealSensor
from control_loop.simulate import MeasurementFaults, simulate
from control_loop.timing import CAMERA_TIMING

L_CAM = CAMERA_TIMING.latency_s / PAPER.Ts_s


def _run(design=None, extra=0.0, params=PAPER, seed=0, duration_s=40.0):
    ctrl = build_controller("camera-lqg", latency_samples=L_CAM, design=design)
    faults = MeasurementFaults(extra_latency_samples=extra) if extra else None
    log = simulate(ctrl, square_wave(duration_s=duration_s),
                   IdealSensor(0.11e-3, np.random.default_rng(seed), latency_s=CAMERA_TIMING.latency_s),
                   np.random.default_rng(seed + 1), params=params, motor=BW500_MOTOR, faults=faults)
    return ctrl, log


@pytest.mark.parametrize("params", [PAPER, PAPER_DRY], ids=["no friction", "dry friction"])
def test_an_unmodelled_sample_is_identified_and_the_ball_kept(params):
    """One sample of delay the camera's timing does not know: the bank ends on the +1
    candidate (its neighbours are half a sample away, the frames tell them apart while the
    ball moves: 50 ms of delay at 0.1 m/s is 5 mm against 0.11 mm of noise) and the loop keeps
    the ball; the plain loop with the same delay loses it (the reason the bank exists)."""
    ctrl, log = _run(extra=1.0, params=params)
    est = ctrl.estimator.estimate()
    assert est.extra_samples == pytest.approx(1.0)
    assert est.first_switch_s < 10.0            # the first steps of the square wave
    assert not log_metrics(log).lost
    _, plain = _run(CameraLqgDesign(identification=None), extra=1.0, params=params)
    assert log_metrics(plain).lost


def test_without_extra_delay_the_nominal_filter_stays():
    """Dry friction (stick-slip the model does not explain surprises every candidate), 40 s:
    no switch, and the loop is the one without a bank to the bit (the nominal candidate is the
    nominal latency itself, the controller reads that filter)."""
    ctrl, log = _run(params=PAPER_DRY)
    assert ctrl.estimator.switches == []
    assert ctrl.estimator.estimate().extra_samples == 0.0
    _, plain = _run(CameraLqgDesign(identification=None), params=PAPER_DRY)
    assert np.array_equal(log.state, plain.state)
    assert np.array_equal(log.u_N, plain.u_N)


@pytest.mark.parametrize("kwargs, key", [
    (dict(extra_samples=(0.5, 1.0)), "extra_samples"),
    (dict(extra_samples=(0.0, -0.5)), "extra_samples"),
    (dict(window_s=0.0), "window_s"),
    (dict(switch_nats=-1.0), "switch_nats"),
    (dict(cap_nis=float("nan")), "cap_nis"),
])
def test_bad_parameters_are_refused_by_name(kwargs, key):
    with pytest.raises(ValueError, match=key):
        LatencyIdentification(**kwargs)
