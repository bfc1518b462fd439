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


_a2 = nt.Array(nt.float64, 2, "C")
_a2a = nt.Array(nt.float64, 2, "A")
SIGNATURES = [
    (update, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2))(_a2, _a2, _a2, _a2, _a2)]),
    (predict, [nt.Tuple((_a2, _a2))(_a2, _a2, _a2, _a2, nt.float64, _a2)]),
]
