"""The loop's compiled kernels against the Python/filterpy reference: the plant's RK4 sample,
the Kalman filter's update and predict, whole closed loops; numba only when a simulation runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from control_loop.compiled import use_plant_kernels
from control_loop.controllers import build_controller
from control_loop.motor import BW500_MOTOR, MotorParams
from control_loop.params import PAPER, PAPER_DRY
from control_loop.references import square_wave
from control_loop.sensors import IdealSensor
from control_loop.simulate import MeasurementFaults, rk4_zoh, rk4_zoh_motor, simulate

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("params", [PAPER, PAPER_DRY], ids=["no friction", "dry friction"])
def test_rk4_sample_is_the_references_to_the_bit(params):
    """The same operations in the same order, the C library's sin/cos/tanh/exp in both: the
    state after a sample is identical (not merely close), from random states and forces,
    through the friction's steep region near zero beam rate."""
    rng = np.random.default_rng(0)
    for i in range(300):
        x = rng.normal(0.0, [0.2, 0.3, 0.1, 0.5])
        if i % 3 == 0:
            x[3] = rng.normal(0.0, 1e-3)          # inside the friction's regularisation
        u = float(rng.normal(0.0, 5.0))
        steps = int(rng.integers(1, 20))
        a = rk4_zoh(x, u, params, 0.05, steps)
        with use_plant_kernels("numpy"):
            b = rk4_zoh(x, u, params, 0.05, steps)
        assert np.array_equal(a, b)


@pytest.mark.parametrize("motor", [BW500_MOTOR, MotorParams(time_constant_s=0.03, slew_Nps=60.0)],
                         ids=["BW500 motor", "slow motor, slew-limited"])
def test_rk4_sample_with_the_motor_is_the_references_to_the_bit(motor):
    """Plant + motor lag: the same state after a sample, bit for bit, from random states and
    commands, with the slew limit binding (large command steps) and not."""
    rng = np.random.default_rng(2)
    for i in range(300):
        x = np.append(rng.normal(0.0, [0.2, 0.3, 0.1, 0.5]), rng.normal(0.0, 4.0))
        if i % 3 == 0:
            x[3] = rng.normal(0.0, 1e-3)
        u = float(rng.normal(0.0, 8.0))
        steps = int(rng.integers(1, 20))
        a = rk4_zoh_motor(x, u, PAPER_DRY, motor, 0.05, steps)
        with use_plant_kernels("numpy"):
            b = rk4_zoh_motor(x, u, PAPER_DRY, motor, 0.05, steps)
        assert a.shape == (5,)
        assert np.array_equal(a, b)


def test_other_right_hand_sides_take_the_reference():
    """An rhs other than the Lagrange model's is integrated by the Python loop (the kernel only
    knows that model): a linear system's exact decay checks it."""
    def rhs(state, u, params):
        return -np.asarray(state, float)

    x = rk4_zoh(np.ones(4), 0.0, PAPER, 1.0, 100, rhs)
    assert np.allclose(x, np.exp(-1.0), rtol=1e-9)          # (RK4's error at h = 0.01: ~1e-11)


@pytest.mark.parametrize("kind", ["lqg-ltr", "pole-placement", "lqg-ltr-angle"])
def test_filter_cores_agree_with_filterpy(kind):
    """correct/predict over a sequence with missed frames and an outlier: the estimate and its
    covariance within 1e-12 of filterpy's, relative to their largest entry (the products are
    summed in another order: rounding of the largest terms), the same corrections."""
    rng = np.random.default_rng(1)
    two = kind == "lqg-ltr-angle"
    zs = [np.array([0.01 * np.sin(0.1 * k) + 1e-4 * rng.normal(), 0.002 * np.cos(0.1 * k)]) for k in range(60)]
    zs[20] = zs[20] + np.array([0.05, 0.0])                   # an outlier (gated)
    out = {}
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            c = build_controller(kind)
            est = c.estimator
            trace = []
            for k, z in enumerate(zs):
                zz = (z if two else float(z[0])) if k % 7 else None
                res = est.correct(zz, np.array([1e-4, 5e-4]) if two else 1e-4)
                est.predict(0.3 * np.sin(0.2 * k))
                trace.append((res.reason, est.x.copy(), est.P.copy()))
            out[mode] = trace
    for (ra, xa, Pa), (rb, xb, Pb) in zip(out["compiled"], out["numpy"]):
        assert ra == rb
        assert np.abs(xa - xb).max() <= 1e-12 * np.abs(xb).max()
        assert np.abs(Pa - Pb).max() <= 1e-12 * np.abs(Pb).max()


def _gating_frames():
    """Frames that walk the gate's every branch: a single outlier (gated), a push (two agreeing
    outliers: reacquired, then the gate open), an angle glitch alone (that component dropped),
    a missing angle, a missing frame, per-frame sigmas as an array, a float, with a NaN."""
    rng = np.random.default_rng(3)
    frames = []
    for k in range(80):
        z = np.array([0.01 * np.sin(0.1 * k) + 1e-4 * rng.normal(), 0.002 * np.cos(0.1 * k)])
        sig = np.array([1e-4, 5e-4])
        if k in (10,):
            z[0] += 0.05                                   # an outlier
        if k in (30, 31, 32):
            z[0] += 0.04 + 0.001 * (k - 30)                # a push: consistent large innovations
        if k == 50:
            z[1] += 0.3                                    # an angle glitch
        if k == 55:
            z[1] = np.nan                                  # the angle missing
        if k == 60:
            z[:] = np.nan                                  # the frame missing
        if k == 65:
            sig = 2e-4                                     # one sigma for both
        if k == 66:
            sig = np.array([np.nan, 5e-4])                 # the nominal position sigma
        if k == 67:
            sig = None
        frames.append((z, sig))
    return frames


def test_compiled_correction_walks_the_gate_as_the_reference():
    """BallKalman.correct's compiled call (filter_kernels.stack_correct, the filter alone)
    against the Python logic with filterpy's update, frame by frame through every gating branch: the same reasons,
    use, gate state; NIS and innovation within 1e-9 relative (a sum in another order), the
    estimate and covariance within 1e-12 of their largest entry; and the kernel's reasons are
    the filter's."""
    from control_loop import filter_kernels, kalman

    assert filter_kernels.REASONS == kalman._REASONS
    out = {}
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            est = build_controller("camera-lqg", latency_samples=0.54).estimator.filters[0]
            trace = []
            for k, (z, sig) in enumerate(_gating_frames()):
                res = est.correct(z, sig)
                trace.append((res, est.x.copy(), est.P.copy(),
                              (est._rejections, est._last_gated_y, est._open_gate)))
                est.predict(0.3 * np.sin(0.2 * k))
            out[mode] = trace
    reasons = [t[0].reason for t in out["numpy"]]
    assert {"ok", "gated", "reacquired", "missing"} <= set(reasons)
    for (ra, xa, Pa, ga), (rb, xb, Pb, gb) in zip(out["compiled"], out["numpy"]):
        assert (ra.used, ra.reason) == (rb.used, rb.reason)
        assert ga[0] == gb[0] and ga[2] == gb[2]
        assert (ga[1] is None) == (gb[1] is None)
        if gb[1] is not None:
            assert ga[1] == pytest.approx(gb[1], rel=1e-9)
        for a, b in ((ra.nis, rb.nis), (ra.innovation_m, rb.innovation_m)):
            assert (np.isnan(a) and np.isnan(b)) or a == pytest.approx(b, rel=1e-9, abs=1e-15)
        assert np.abs(xa - xb).max() <= 1e-12 * np.abs(xb).max()
        assert np.abs(Pa - Pb).max() <= 1e-12 * np.abs(Pb).max()


def test_latency_bank_scores_agree_with_the_reference():
    """The bank's candidates scored by their compiled corrections (one call each) against its
    own Python score: the same switches, scores within 1e-9 relative, on frames that move the
    ball and include the gating branches."""
    out = {}
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            bank = build_controller("camera-lqg", latency_samples=0.54).estimator
            scores = []
            for k, (z, sig) in enumerate(_gating_frames()):
                bank.correct(z, sig)
                bank.predict(0.3 * np.sin(0.2 * k))
                scores.append(bank.scores.copy())
            out[mode] = (np.array(scores), list(bank.switches))
    (sa, wa), (sb, wb) = out["compiled"], out["numpy"]
    assert wa == wb
    assert np.abs(sa - sb).max() <= 1e-9 * np.abs(sb).max()


@pytest.mark.parametrize("kind", ["lqg-ltr", "pole-placement", "camera-lqg", "camera-lqg + motor"])
def test_closed_loop_agrees_with_the_reference(kind):
    """10 s with dry friction, dropped frames, outliers and a known sample of latency (the
    default controller also with the motor): the compiled loop follows the reference's
    trajectory (states within 1e-9: measured ~1e-13, the filter's rounding carried through the
    plant; a wrong kernel departs by millimetres)."""
    logs = {}
    name = kind.split()[0]
    motor = BW500_MOTOR if kind.endswith("motor") else None
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            logs[mode] = simulate(build_controller(name, latency_samples=1), square_wave(duration_s=10.0),
                                  IdealSensor(1e-4, np.random.default_rng(0)),
                                  np.random.default_rng(1), params=PAPER_DRY, motor=motor,
                                  faults=MeasurementFaults(drop_probability=0.1, outlier_probability=0.02,
                                                           extra_latency_samples=1))
    a, b = logs["compiled"], logs["numpy"]
    assert np.abs(a.state - b.state).max() < 1e-9
    assert (a.correction == b.correction).all()


def test_unknown_choice_is_refused():
    with pytest.raises(ValueError, match="kernels"):
        with use_plant_kernels("fortran"):
            pass


def test_numba_only_when_the_loop_runs():
    """Importing the simulation and building a controller import no numba; integrating does."""
    code = ("import sys, numpy as np; import control_loop.simulate as s; from control_loop.controllers import "
            "build_controller; build_controller('lqg-ltr'); a = 'numba' in sys.modules; "
            "from control_loop.params import PAPER; s.rk4_zoh(np.zeros(4), 0.0, PAPER, 0.05, 10); "
            "print(a, 'numba' in sys.modules)")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "True"]
