"""A latency bank's filters stacked (``control_loop.filter_stack``, one compiled call per sample
for their corrections and scores, one for their predictions) against the same filters run
alone (each its own compiled call, ``LoneFilter``) and the Python/filterpy reference; the
default controller's compiled law against its Python law."""
from __future__ import annotations

import numpy as np
import pytest

from control_loop.camera_lqg import CameraLqgDesign
from control_loop.compiled import use_plant_kernels
from control_loop.controllers import build_controller
from control_loop.filter_stack import FilterStack
from control_loop.latency_id import LatencyIdentification
from control_loop.timing import CAMERA_TIMING

L_CAM = CAMERA_TIMING.latency_s / 0.05


def _frames(n: int = 120, seed: int = 3, delay: int = 0):
    """Frames of a ball that moves (a sine, ``delay`` samples late), with every gating branch:
    an outlier, a push (three agreeing outliers), an angle glitch, a missing angle, a missed
    frame, per-frame sigmas as an array, a float, with a NaN, none."""
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n):
        t = max(k - delay, 0)
        z = np.array([0.03 * np.sin(0.15 * t) + 1e-4 * rng.normal(),
                      0.004 * np.cos(0.15 * t) + 1e-4 * rng.normal()])
        sig = np.array([1e-4, 1.3e-4])
        if k == 10:
            z[0] += 0.05
        if k in (30, 31, 32):
            z[0] += 0.04 + 0.001 * (k - 30)
        if k == 50:
            z[1] += 0.3
        if k == 55:
            z[1] = np.nan
        if k == 60:
            z[:] = np.nan
        if k == 65:
            sig = 2e-4
        if k == 66:
            sig = np.array([np.nan, 5e-4])
        if k == 67:
            sig = None
        frames.append((None if k == 70 else z, sig))
    return frames


def _same(a, b) -> bool:
    """Two corrections equal, NaN equal to NaN (a missed frame's NIS)."""
    return ((a.used, a.reason) == (b.used, b.reason)
            and np.array_equal([a.nis, a.innovation_m], [b.nis, b.innovation_m], equal_nan=True))


def _bank(switch_nats: float = 10.0):
    design = CameraLqgDesign(identification=LatencyIdentification(switch_nats=switch_nats))
    return build_controller("camera-lqg", latency_samples=L_CAM, design=design).estimator


def _trace(bank, frames):
    """Per frame: the correction, every filter's x, P and gate state, the scores, the state of
    the filter the controller reads."""
    out = []
    for k, (z, sig) in enumerate(frames):
        res = bank.correct(z, sig)
        bank.predict(0.4 * np.sin(0.1 * k))
        out.append((res, [(f.kf.x.copy(), f.kf.P.copy(), f._rejections, f._last_gated_y,
                           f._open_gate, f.last_loglik) for f in bank.filters],
                    bank.scores.copy(), bank.x.copy(), bank.P.copy()))
    return out


@pytest.mark.parametrize("switch_nats", [10.0, 0.5], ids=["no switch", "switching"])
def test_the_stack_is_the_per_filter_kernels_to_the_bit(switch_nats):
    """The bank's filters stacked against the same filters corrected and predicted one by one
    (a stack of one each, their state copied in and out): the same estimates, covariances,
    gate states, scores, switches and hand-overs, bit for bit, through every gating branch
    (the views, the offsets and the scores' bookkeeping change nothing); with a small switching margin the bank changes candidates (the late
    design's control filter handed the prior of the candidate taking over)."""
    frames = _frames(delay=1)
    traces, switches = {}, {}
    for stacked in (True, False):
        bank = _bank(switch_nats)
        bank._stackable = stacked
        traces[stacked] = _trace(bank, frames)
        switches[stacked] = list(bank.switches)
        assert (bank._stack is not None) == stacked
        if stacked and bank._control is not None:
            assert bank._stack.holds(bank._control)     # the late design's filter stacked too
    assert switches[True] == switches[False]
    if switch_nats < 1:
        assert switches[True], "the frames should make the bank switch"
    for a, b in zip(traces[True], traces[False]):
        assert _same(a[0], b[0])
        for fa, fb in zip(a[1], b[1]):
            assert np.array_equal(fa[0], fb[0]) and np.array_equal(fa[1], fb[1])
            assert fa[2:] == fb[2:]
        assert np.array_equal(a[2], b[2])
        assert np.array_equal(a[3], b[3]) and np.array_equal(a[4], b[4])


def test_the_stack_agrees_with_the_reference():
    """Stacked bank against the Python/filterpy bank on the same frames: the same corrections
    and switches, every filter's estimate and covariance within 1e-12 of their largest entry
    (the kernels' sums in index order against numpy's BLAS: rounding), scores within
    1e-9 relative."""
    frames = _frames(delay=1)
    out = {}
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            bank = _bank(0.5)
            out[mode] = (_trace(bank, frames), list(bank.switches))
    (ta, wa), (tb, wb) = out["compiled"], out["numpy"]
    assert wa == wb
    for a, b in zip(ta, tb):
        assert (a[0].used, a[0].reason) == (b[0].used, b[0].reason)
        for fa, fb in zip(a[1], b[1]):
            assert np.abs(fa[0] - fb[0]).max() <= 1e-12 * np.abs(fb[0]).max()
            assert np.abs(fa[1] - fb[1]).max() <= 1e-12 * np.abs(fb[1]).max()
            assert fa[2] == fb[2] and fa[4] == fb[4]
        assert np.abs(a[2] - b[2]).max() <= 1e-9 * max(np.abs(b[2]).max(), 1.0)


def test_filters_read_their_state_from_the_stack():
    """``kf.x``, ``kf.P`` are views of the stack (C-contiguous, so the filter's own compiled
    correction takes them) and the gate state its rows: what the rest of the code reads."""
    bank = _bank()
    z, sig = _frames()[0]
    bank.correct(z, sig)
    stack = bank._stack
    assert isinstance(stack, FilterStack) and stack.attached()
    for k, f in enumerate(bank.filters):
        assert np.shares_memory(f.kf.x, stack.xs) and np.shares_memory(f.kf.P, stack.Ps)
        assert f.kf.x.flags.c_contiguous and f.kf.P.flags.c_contiguous
        assert f.kf.x.shape == (f.model.F.shape[0], 1)
        stack.gate_i[k, 0] = 3
        assert f._rejections == 3
        f._rejections = 0
        assert stack.gate_i[k, 0] == 0


def test_a_replaced_filter_is_stacked_afresh():
    """A filter corrected and predicted on its own between two of the bank's samples (its x
    and P replaced), later a filter's Q replaced: the bank stacks its filters again from their
    current state and model, and goes on as the unstacked bank does, bit for bit."""
    frames = _frames()
    traces = {}
    for stacked in (True, False):
        bank = _bank()
        bank._stackable = stacked
        tr = _trace(bank, frames[:20])
        f = bank.filters[2]
        f.correct(np.array([0.011, 0.002]), None)
        f.predict(0.1)
        f.kf.P = f.kf.P * 1.5                        # an assignment too
        tr += _trace(bank, frames[20:40])
        bank.filters[1].kf.Q = 2.0 * bank.filters[1].kf.Q       # a model matrix replaced
        tr += _trace(bank, frames[40:60])
        traces[stacked] = tr
    for a, b in zip(traces[True], traces[False]):
        assert _same(a[0], b[0])
        for fa, fb in zip(a[1], b[1]):
            assert np.array_equal(fa[0], fb[0]) and np.array_equal(fa[1], fb[1])
        assert np.array_equal(a[2], b[2])



def _law_rows(zs) -> np.ndarray:
    """camera-lqg stepped through the frames ``zs`` (a square reference, the limit binding): its
    command, unsaturated command, estimate and law state per step."""
    c = build_controller("camera-lqg", latency_samples=L_CAM, u_limit_N=2.0)
    rows = []
    for k, z in enumerate(zs):
        o = c.step(z, np.array([1e-4, 1.3e-4]), 0.1 if (k // 40) % 2 else -0.1)
        rows.append([o.u_N, o.u_unsat_N, *o.x_hat, c.xi, c.v, c.v_ref, *c.x_ref, c.friction.level_N])
    return np.array(rows)

def test_compiled_law_agrees_with_the_python_law():
    """The default controller step by step, compiled (bank, law) against the Python reference,
    through saturation (a 2 N limit: the anti-windup's branch) and with the friction
    compensation learning (the beam turning faster than its threshold): the same forces and
    controller states within 1e-9 relative (rounding carried through the estimator and the
    dot products' order), the learnt level the same."""
    rng = np.random.default_rng(5)
    zs = [np.array([0.05 * np.sin(0.2 * k) + 1e-4 * rng.normal(), 0.03 * np.sin(0.3 * k)])
          for k in range(150)]
    out = {}
    for mode in ("compiled", "numpy"):
        with use_plant_kernels(mode):
            out[mode] = _law_rows(zs)
    a, b = out["compiled"], out["numpy"]
    assert (np.abs(b[:, 1]) > 2.0).any(), "the limit should bind"
    assert (b[:, -1] > 0).any(), "the compensation should learn"
    scale = np.maximum(np.abs(b).max(axis=0), 1e-12)
    assert (np.abs(a - b) <= 1e-9 * scale).all()


def test_compiled_law_is_the_python_law_on_the_same_estimates(monkeypatch):
    """The law alone: the same (compiled) estimator, the law compiled or in Python (the module's
    kernels hidden from the controller only). Its products are numpy's BLAS routines in both
    (``np.dot`` in numba, ``@`` in numpy) and its pow is libm's: bit for bit where numba's and
    numpy's OpenBLAS builds agree (they do here); allowed 1e-12 relative for builds that group
    a 5-term sum otherwise."""
    import control_loop.camera_lqg as camera_lqg

    rng = np.random.default_rng(6)
    zs = [np.array([0.05 * np.sin(0.2 * k) + 1e-4 * rng.normal(), 0.03 * np.sin(0.3 * k)])
          for k in range(150)]
    out = {}
    for law in ("compiled", "python"):
        if law == "python":
            monkeypatch.setattr(camera_lqg, "plant_kernels", lambda: None)
        out[law] = _law_rows(zs)
    a, b = out["compiled"], out["python"]
    assert (np.abs(b[:, 1]) > 2.0).any() and (b[:, -1] > 0).any()
    scale = np.maximum(np.abs(b).max(axis=0), 1e-12)
    assert (np.abs(a - b) <= 1e-12 * scale).all()


def test_the_stack_takes_frames_in_any_array_form():
    """Lists, read-only arrays (a broadcast sigma), strided views and scalars where the bank
    takes arrays: copied to what the kernel's signature takes, the same corrections as from
    fresh arrays; a frame of the wrong size refused by name."""
    z = np.array([[0.002, 0.0015], [0.0, 0.0]])[:, 0]                 # strided
    forms = [([0.002, 0.0], np.broadcast_to(1e-4, (2,))), (z, 1e-4),
             (np.array([0.002, 0.0]), np.array([1e-4, 1e-4]))]
    results = []
    for zz, sig in forms:
        bank = _bank()
        results.append((bank.correct(zz, sig), bank.x.copy()))
    for res, x in results[1:]:
        assert _same(res, results[0][0]) and np.array_equal(x, results[0][1])
    with pytest.raises(ValueError, match="measurement components"):
        _bank().correct(np.zeros(3), None)
