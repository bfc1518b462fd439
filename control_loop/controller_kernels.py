"""The default controller's feedback law in one compiled call (numba, nopython, ``cache=True``).

What this module is for: ``camera_lqg.IncrementalController.step`` between the estimator's
correction and its prediction (the feedback on the command's increment, the disturbance's
cancellation, the friction compensation and its learning, the saturation, the reference model
and the position integrator) when the loop's kernels are in force. In Python these are some
twenty numpy calls on 5-element arrays, whose call overhead is most of their cost. The same
operations in the same order, and the dot products and the matrix-vector product are numpy's
(numba's ``np.dot`` calls BLAS, as numpy's ``@`` does: OpenBLAS's ``ddot`` and ``dgemv``, whose
sums are grouped otherwise than in index order), so the forces are the Python law's bit for
bit where the two BLAS builds agree (here they do: the demo's run is unchanged), to rounding
otherwise (the tests compare). Import it only through :data:`control_loop.compiled.PLANT_KERNELS` (it imports
numba; ``plant_kernels.ctl``). Not for the design (``camera_lqg``) or the compensation's
rationale (``friction_comp``).

``fr`` packs a :class:`control_loop.friction_comp.CoulombCompensator`'s parameters
(:data:`FRICTION_FIELDS`' order).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: CoulombCompensator parameters in the order of the packed array (horizon_s: its own)
FRICTION_FIELDS = ("adapt", "adapt_above_radps", "max_N", "static_ratio", "stribeck_radps",
                   "rate_radps", "horizon_s", "stribeck_exponent")


@njit(**_JIT)
def _dot_minus(K, x, Nx, r):
    """``K @ (x - Nx r)``, the dot product numpy's (both are OpenBLAS's ``ddot``)."""
    t = np.empty(K.shape[0])
    for i in range(K.shape[0]):
        t[i] = x[i] - Nx[i] * r
    return np.dot(K, t)


@njit(**_JIT)
def incremental_law(xk, K, Nx, Nu, Kv, Ki, xi, v, v_ref, x_ref, A, B, C, extra_gain, r,
                    friction_on, level, fr, accel_row, dither_on, dither, u_limit, Ts):
    """One sample of ``IncrementalController.step`` after the correction.

    Parameters
    ----------
    xk : (N, 1) array
        The corrected estimate (the plant's states first: the design's n, then the extra
        gain's m, e.g. the input disturbance).
    K, Nx : (n,) arrays
        Feedback gain and the reference's state; ``Nu``, ``Kv``, ``Ki``: floats.
    xi, v, v_ref : float
        The integrator, the command and the reference model's command before this sample.
    x_ref : (n,) array
        The reference model's state, advanced in place.
    A, B, C : (n, n), (n,), (n,) arrays
        The design model (``B``, ``C``: its single column and row).
    extra_gain : (m,) array
    r : float
        The filtered reference, m.
    friction_on : bool
        Whether a compensation runs; ``level`` its learnt level, ``fr`` its parameters
        (:data:`FRICTION_FIELDS`), ``accel_row`` (5,) the beam's acceleration row.
    dither_on, dither : bool, float
        Whether a dither is added, and its value this sample.
    u_limit : float
        The actuator limit (inf: none).
    Ts : float

    Returns
    -------
    u_sat, u, comp, extra : float
        The applied force, the force before saturation, the compensation, the open-loop part.
    xi, v_ref, level : float
        The new integrator, reference command and compensation level.
    x_used : (n,) array
        The estimate the feedback used.
    """
    n = K.shape[0]
    m = extra_gain.shape[0]
    x_used = np.empty(n)
    for i in range(n):
        x_used[i] = xk[i, 0]
    dv = -_dot_minus(K, x_used, Nx, r) - Kv * (v - Nu * r) - Ki * xi
    v_new = v + dv
    extra = 0.0
    if m:
        x_extra = np.empty(m)
        for i in range(m):
            x_extra[i] = xk[n + i, 0]
        extra = -np.dot(extra_gain, x_extra)
    comp = 0.0
    if friction_on:
        if m:                                       # CoulombCompensator.learn
            rate, d_hat = xk[3, 0], xk[n, 0]
            if fr[0] and abs(rate) > fr[1]:
                step = -fr[0] * d_hat * math.copysign(1.0, rate)
                level = min(max(level + step, 0.0), fr[2])
        if level != 0.0:                            # CoulombCompensator.force
            a4, x4 = np.empty(4), np.empty(4)
            for i in range(4):
                a4[i], x4[i] = accel_row[i], xk[i, 0]
            w = xk[3, 0] + fr[6] * (np.dot(a4, x4) + accel_row[4] * v_new)
            # fr[7] = 2: Python's ``** 2`` is libm's pow, not always q * q (a constant
            # exponent here would be folded into the product)
            lvl = level * (1.0 + fr[3] * math.exp(-math.pow(w / fr[4], fr[7])))
            comp = lvl * math.tanh(w / fr[5])
    extra += comp
    if dither_on:
        extra += dither
    u = v_new + extra
    u_sat = min(max(u, -u_limit), u_limit)
    # the reference model of the nominal loop (no integrator, no disturbance)
    dv_ref = -_dot_minus(K, x_ref, Nx, r) - Kv * (v_ref - Nu * r)
    v_ref = v_ref + dv_ref
    d = np.empty(n)
    for i in range(n):
        d[i] = x_used[i] - x_ref[i]
    e = np.dot(C, d)
    Ax = np.dot(A, x_ref)                           # (numpy's gemv, as A @ x_ref)
    for i in range(n):
        x_ref[i] = Ax[i] + B[i] * v_ref
    pushing = (u != u_sat) and np.sign(-Ki * e) == np.sign(u - u_sat)
    if not pushing:
        xi = xi + Ts * e
    return u_sat, u, comp, extra, xi, v_ref, level, x_used


_f64 = nt.float64
_a1 = nt.Array(_f64, 1, "C")
_a2 = nt.Array(_f64, 2, "C")
SIGNATURES = [
    (incremental_law, [nt.Tuple((_f64, _f64, _f64, _f64, _f64, _f64, _f64, _a1))(
        _a2, _a1, _a1, _f64, _f64, _f64, _f64, _f64, _f64, _a1, _a2, _a1, _a1, _a1, _f64,
        nt.boolean, _f64, _a1, _a1, nt.boolean, _f64, _f64, _f64)]),
]
