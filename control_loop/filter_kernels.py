"""The Kalman filter's compiled cores (numba, nopython, ``cache=True``): filterpy's update and
predict for the small matrices of this loop.

What this module is for: ``BallKalman``'s measurement and time updates when the loop's kernels
are in force (:mod:`control_loop.compiled`): the same equations as
``filterpy.kalman.KalmanFilter.update`` (Joseph form) and ``predict``, in loops over the
entries instead of numpy calls on 4 x 4 arrays (whose call overhead is most of their cost). The
products are summed in a fixed order where numpy's BLAS may group them otherwise: the results
agree with filterpy's to rounding (the tests compare). ``BallKalman``'s logic (gating,
reacquisition, missing components) is untouched. Not for the filter's design (``kalman``).
"""
from __future__ import annotations

import numpy as np
from numba import njit
from numba import types as nt

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _matmul(A, B, tb):
    """A @ B (tb: B transposed), summed in index order. (Loops rather than array arithmetic:
    numba's array operators bring its error formatting and seconds of compiling.)"""
    n, k = A.shape
    m = B.shape[0] if tb else B.shape[1]
    C = np.zeros((n, m))
    for i in range(n):
        for q in range(k):
            a = A[i, q]
            for j in range(m):
                C[i, j] += a * (B[j, q] if tb else B[q, j])
    return C


@njit(**_JIT)
def update(x, P, z, H, R):
    """filterpy's update: (x, P, y, S, SI, K) for (N, 1) x, (N, N) P, (p, 1) z, (p, N) H,
    (p, p) R, p = 1 or 2."""
    N, p = x.shape[0], z.shape[0]
    Hx = _matmul(H, x, False)
    y = np.empty((p, 1))
    for i in range(p):
        y[i, 0] = z[i, 0] - Hx[i, 0]
    PHT = _matmul(P, H, True)
    S = _matmul(H, PHT, False)
    for i in range(p):
        for j in range(p):
            S[i, j] += R[i, j]
    SI = np.empty((p, p))
    if p == 1:
        SI[0, 0] = 1.0 / S[0, 0]
    else:
        det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
        SI[0, 0], SI[0, 1] = S[1, 1] / det, -S[0, 1] / det
        SI[1, 0], SI[1, 1] = -S[1, 0] / det, S[0, 0] / det
    K = _matmul(PHT, SI, False)
    Ky = _matmul(K, y, False)
    x2 = np.empty((N, 1))
    for i in range(N):
        x2[i, 0] = x[i, 0] + Ky[i, 0]
    I_KH = _matmul(K, H, False)
    for i in range(N):
        for j in range(N):
            I_KH[i, j] = (1.0 if i == j else 0.0) - I_KH[i, j]
    P2 = _matmul(_matmul(I_KH, P, False), I_KH, True)
    KRK = _matmul(_matmul(K, R, False), K, True)
    for i in range(N):
        for j in range(N):
            P2[i, j] += KRK[i, j]
    return x2, P2, y, S, SI, K


@njit(**_JIT)
def predict(x, P, F, B, u, Q):
    """filterpy's predict with a scalar input u (fading memory 1): (x, P)."""
    N = x.shape[0]
    x2 = _matmul(F, x, False)
    for i in range(N):
        x2[i, 0] += B[i, 0] * u
    P2 = _matmul(_matmul(F, P, False), F, True)
    for i in range(N):
        for j in range(N):
            P2[i, j] += Q[i, j]
    return x2, P2


#: reason codes of :func:`gated_correct` (``BallKalman.correct``'s reasons)
REASONS = ("ok", "reacquired", "gated", "missing")


@njit(**_JIT)
def gated_correct(x, P, H, z, sigma, s_in, gate1, rejections, last_y, open_gate,
                  max_rejections, reacquire_tol, recovery_samples, cap_nis):
    """``BallKalman.correct`` in one call (no fixed gain, fading memory 1, p = 1 or 2): the
    prior's innovation, the per-component chi-square(1) gates with reacquisition, and
    filterpy's update of the components used.

    Parameters
    ----------
    x, P, H : (N, 1), (N, N), (p, N) arrays
    z : (p,) array
        The frame's outputs, NaN = missing.
    sigma, s_in : (p,) arrays
        The filter's nominal sigmas and this frame's (NaN or <= 0: the nominal one).
    gate1 : float
        The chi-square(1) threshold (NaN: no gating).
    rejections, last_y, open_gate : int, float, int
        The gate's state (``last_y`` NaN: none).
    max_rejections, reacquire_tol, recovery_samples : int, float, int
    cap_nis : float
        Cap of a component's NIS in the log-likelihood (a latency bank's score).

    Returns
    -------
    x2, P2 : arrays
        The posterior (the prior itself when nothing was used).
    K, y, S, SI : arrays
        filterpy's update attributes when every component was used (else 0 x 0).
    code : int
        Index into :data:`REASONS`; ``used`` is ``code < 2`` or (code 2 and an angle used).
    used : bool
    nis, y0 : float
        NIS of the components used (of all present ones when none was), the position's innovation.
    rejections, last_y, open_gate : the gate's new state.
    loglik : float
        The prior's Gaussian log-likelihood of the present components, each NIS capped.
    """
    N, p = x.shape[0], z.shape[0]
    e2 = np.zeros((0, 0))
    ok = np.empty(p, np.bool_)
    n_ok = 0
    for j in range(p):
        ok[j] = np.isfinite(z[j])
        n_ok += ok[j]
    if n_ok == 0:
        return (x, P, e2, e2, e2, e2, 3, False, np.nan, np.nan, rejections, last_y, open_gate, 0.0)
    sig = sigma.copy()
    for j in range(p):
        if np.isfinite(s_in[j]) and s_in[j] > 0:
            sig[j] = s_in[j]
    zz = np.empty((p, 1))
    for j in range(p):
        zz[j, 0] = z[j] if ok[j] else 0.0
    Hx = _matmul(H, x, False)
    PHT = _matmul(P, H, True)
    yv = np.empty(p)
    sv = np.empty(p)
    nis_all = np.empty(p)
    loglik = 0.0
    for j in range(p):
        yv[j] = zz[j, 0] - Hx[j, 0]
        sj = 0.0
        for q in range(N):
            sj += H[j, q] * PHT[q, j]
        sv[j] = sj + sig[j] * sig[j]
        nis_all[j] = yv[j] * yv[j] / sv[j]
        if ok[j]:
            loglik += -0.5 * (min(nis_all[j], cap_nis) + np.log(sv[j]))
    use = ok.copy()
    code = 0
    recovering = open_gate > 0
    if recovering:
        open_gate -= 1
    if np.isfinite(gate1):
        for j in range(p):
            if not ok[j] or nis_all[j] <= gate1:
                continue
            if j != 0:
                use[j] = False
                continue
            if recovering:
                continue
            y_pos = yv[0]
            agrees = (rejections >= max_rejections and np.isfinite(last_y)
                      and np.sign(y_pos) == np.sign(last_y)
                      and abs(y_pos - last_y) <= reacquire_tol + 3.0 * np.sqrt(sv[0]))
            if agrees:
                code = 1
                open_gate = recovery_samples
            else:
                use[0] = False
                rejections += 1
                last_y = y_pos
    if ok[0] and use[0]:
        rejections = 0
        last_y = np.nan
    n_use = 0
    nis = 0.0
    for j in range(p):
        if use[j]:
            n_use += 1
            nis += nis_all[j]
    if n_use == 0:
        nis = 0.0
        for j in range(p):
            if ok[j]:
                nis += nis_all[j]
        return (x, P, e2, e2, e2, e2, 2, False, nis, yv[0], rejections, last_y, open_gate, loglik)
    if ok[0] and not use[0]:
        code = 2
    Hu = np.empty((n_use, N))
    Ru = np.zeros((n_use, n_use))
    zu = np.empty((n_use, 1))
    i = 0
    for j in range(p):
        if use[j]:
            for q in range(N):
                Hu[i, q] = H[j, q]
            Ru[i, i] = sig[j] * sig[j]
            zu[i, 0] = z[j]
            i += 1
    x2, P2, y, S, SI, K = update(x, P, zu, Hu, Ru)
    if n_use < p:
        return (x2, P2, e2, e2, e2, e2, code, True, nis, yv[0], rejections, last_y, open_gate, loglik)
    return (x2, P2, K, y, S, SI, code, True, nis, yv[0], rejections, last_y, open_gate, loglik)


_a2 = nt.Array(nt.float64, 2, "C")
_a2a = nt.Array(nt.float64, 2, "A")
_a1 = nt.Array(nt.float64, 1, "C")
SIGNATURES = [
    (update, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2))(_a2, _a2, _a2, _a2, _a2)]),
    (gated_correct, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2, nt.int64, nt.boolean, nt.float64,
                               nt.float64, nt.int64, nt.float64, nt.int64, nt.float64))(
        _a2, _a2, _a2, _a1, _a1, _a1, nt.float64, nt.int64, nt.float64, nt.int64, nt.int64,
        nt.float64, nt.int64, nt.float64)]),
    (predict, [nt.Tuple((_a2, _a2))(_a2, _a2, _a2, _a2, nt.float64, _a2)]),
]
