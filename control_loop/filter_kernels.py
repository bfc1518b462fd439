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
def _matmul(A, B):
    n, k = A.shape
    m = B.shape[1]
    C = np.zeros((n, m))
    for i in range(n):
        for q in range(k):
            a = A[i, q]
            for j in range(m):
                C[i, j] += a * B[q, j]
    return C


@njit(**_JIT)
def update(x, P, z, H, R):
    """filterpy's update: (x, P, y, S, SI, K) for (N, 1) x, (N, N) P, (p, 1) z, (p, N) H,
    (p, p) R, p = 1 or 2."""
    N, p = x.shape[0], z.shape[0]
    y = z - _matmul(H, x)
    PHT = _matmul(P, H.T.copy())
    S = _matmul(H, PHT) + R
    SI = np.empty((p, p))
    if p == 1:
        SI[0, 0] = 1.0 / S[0, 0]
    else:
        det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
        SI[0, 0], SI[0, 1] = S[1, 1] / det, -S[0, 1] / det
        SI[1, 0], SI[1, 1] = -S[1, 0] / det, S[0, 0] / det
    K = _matmul(PHT, SI)
    x2 = x + _matmul(K, y)
    I_KH = np.eye(N) - _matmul(K, H)
    P2 = _matmul(_matmul(I_KH, P), I_KH.T.copy()) + _matmul(_matmul(K, R), K.T.copy())
    return x2, P2, y, S, SI, K


@njit(**_JIT)
def predict(x, P, F, B, u, Q):
    """filterpy's predict with a scalar input u (fading memory 1): (x, P)."""
    x2 = _matmul(F, x) + B * u
    P2 = _matmul(_matmul(F, P), F.T.copy()) + Q
    return x2, P2


_a2 = nt.Array(nt.float64, 2, "C")
_a2a = nt.Array(nt.float64, 2, "A")
SIGNATURES = [
    (update, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2))(_a2, _a2, _a2, _a2, _a2)]),
    (predict, [nt.Tuple((_a2, _a2))(_a2, _a2, _a2, _a2, nt.float64, _a2)]),
]
