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

import math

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



# --------------------------------------------------------------------------- a bank of filters
# A latency bank (control_loop.latency_id) corrects and predicts five filters per sample; one
# call each per filter costs more in numba's dispatch and boxing than in arithmetic. The kernels
# below run every filter of a stack (control_loop.filter_stack: each filter's x, P in one flat
# array, filter k's block at its offset, row-major) in one call, in place. They are
# gated_correct's and predict's arithmetic with the structural zeros of H and F (and of I - K H,
# which differs from the identity only in H's columns) left out: every sum that remains is taken
# in the order of _matmul's, and a left-out term is an exact +-0 (its other factor finite), so
# the results are those of the per-filter kernels to the bit (the tests compare). It also makes
# the products of I - K H with P O(N^2) instead of O(N^3).


@njit(**_JIT)
def _sign(v):
    """np.sign of a finite float (math's functions and comparisons here: numpy's scalar
    functions cost seconds of compiling in a kernel this long)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@njit(**_JIT)
def stack_correct(xs, Ps, xs_prior, Ps_prior, Hval, Hcol, Hptr, sizes, offs_x, offs_P, sigma,
                  s_in, z, gate_i, gate_f, cfg_i, cfg_f, res_i, res_f, scores, forget,
                  switch_nats, active, n_scored):
    """Every filter of a stack corrected by one frame (gated_correct's logic and arithmetic,
    in place) and a latency bank's decision from its candidates' scores.

    Parameters
    ----------
    xs, Ps : (sum N,), (sum N^2,) arrays
        The filters' estimates and covariances (filter k's at ``offs_x[k]``, ``offs_P[k]``,
        row-major), updated in place.
    xs_prior, Ps_prior : arrays like xs, Ps
        Receive the priors (a candidate taking over hands its prior on).
    Hval, Hcol, Hptr : arrays
        The filters' H in compressed rows (row ``k p + j``: filter k's output j).
    sizes, offs_x, offs_P : (n,) int arrays
        Each filter's state size N and offsets.
    sigma : (n, p) array
        Nominal sigmas; ``s_in`` (p,): this frame's (NaN or <= 0: the nominal one).
    z : (p,) array
        The frame's outputs, NaN = missing (all NaN: a missed frame).
    gate_i, gate_f : (n, 2) arrays
        Each filter's gate state (rejections, open_gate), (last_y (NaN: none), the prior's
        log-likelihood), in place.
    cfg_i, cfg_f : (n, 2), (n, 3) arrays
        (max_rejections, recovery_samples), (gate1 (NaN: none), reacquire_tol, cap_nis).
    res_i, res_f : (n, 2) arrays
        Receive each filter's (code, used), (nis, y0): gated_correct's.
    scores : (n_scored,) array
        The candidates' scores, forgotten by ``forget`` and added this frame's log-likelihood,
        in place.
    switch_nats : float
    active : int
        The candidate in use. The filters from ``n_scored`` on are corrected but not scored.

    Returns
    -------
    switch_to : int
        The candidate that takes over (its score leads the one in use by more than
        ``switch_nats``; -1: none).
    code, used, nis, y0 : int, bool, float, float
        The correction of the filter the controller reads: ``switch_to``'s after a switch,
        else the first unscored one's if there is one, else the candidate's in use.
    """
    n = sizes.shape[0]
    p = z.shape[0]
    n_max = 0
    for k in range(n):
        n_max = max(n_max, sizes[k])
    for e in range(xs.shape[0]):
        xs_prior[e] = xs[e]
    for e in range(Ps.shape[0]):
        Ps_prior[e] = Ps[e]
    m = 0
    for k in range(n):
        m = max(m, Hptr[k * p + p] - Hptr[k * p])
    PHT = np.empty((n_max, p))
    T = np.empty((n_max, n_max))
    K = np.empty((n_max, p))
    KRt = np.empty((p, n_max))
    row, krow = np.empty(n_max), np.empty(n_max)
    coef = np.empty((n_max, m + 1))
    cidx = np.empty((n_max, m + 1), np.int64)
    ok, use = np.empty(p, np.bool_), np.empty(p, np.bool_)
    sig, yv, sv, nis_all = np.empty(p), np.empty(p), np.empty(p), np.empty(p)
    S, SI = np.empty((p, p)), np.empty((p, p))
    used = np.empty(p, np.int64)
    cols = np.empty(max(m, 1), np.int64)
    hv = np.empty((p, max(m, 1)))
    for k in range(n):
        # filter k: gated_correct's logic, its gate state in gate_i[k] = (rejections, open_gate)
        # and gate_f[k, 0] = last_y, its result into res_i[k] = (code, used), res_f[k] = (nis, y0),
        # its prior's log-likelihood into gate_f[k, 1]
        N, p = sizes[k], z.shape[0]
        ox, oP = offs_x[k], offs_P[k]
        n_ok = 0
        for j in range(p):
            ok[j] = math.isfinite(z[j])
            n_ok += ok[j]
        gate_f[k, 1] = 0.0
        if n_ok == 0:
            res_i[k, 0], res_i[k, 1] = 3, 0
            res_f[k, 0], res_f[k, 1] = np.nan, np.nan
            continue
        for j in range(p):
            sig[j] = s_in[j] if (math.isfinite(s_in[j]) and s_in[j] > 0) else sigma[k, j]
        # the prior's innovation: H x, P H^T, H P H^T + R over H's non-zeros (H's rows: k p + j)
        loglik = 0.0
        for j in range(p):
            r0, r1 = Hptr[k * p + j], Hptr[k * p + j + 1]
            hx = 0.0
            for e in range(r0, r1):
                hx += Hval[e] * xs[ox + Hcol[e]]
            for i in range(N):
                acc = 0.0
                for e in range(r0, r1):
                    acc += Ps[oP + i * N + Hcol[e]] * Hval[e]
                PHT[i, j] = acc
            sj = 0.0
            for e in range(r0, r1):
                sj += Hval[e] * PHT[Hcol[e], j]
            yv[j] = (z[j] if ok[j] else 0.0) - hx
            sv[j] = sj + sig[j] * sig[j]
            nis_all[j] = yv[j] * yv[j] / sv[j]
            if ok[j]:
                loglik += -0.5 * (min(nis_all[j], cfg_f[k, 2]) + math.log(sv[j]))
        gate_f[k, 1] = loglik
        # the gate (gated_correct's logic, its state in gate_i[k] = (rejections, open_gate) and
        # gate_f[k, 0] = last_y)
        gate1, reacquire_tol = cfg_f[k, 0], cfg_f[k, 1]
        max_rejections, recovery_samples = cfg_i[k, 0], cfg_i[k, 1]
        rejections, open_gate, last_y = gate_i[k, 0], gate_i[k, 1], gate_f[k, 0]
        for j in range(p):
            use[j] = ok[j]
        code = 0
        recovering = open_gate > 0
        if recovering:
            open_gate -= 1
        if math.isfinite(gate1):
            for j in range(p):
                if not ok[j] or nis_all[j] <= gate1:
                    continue
                if j != 0:
                    use[j] = False
                    continue
                if recovering:
                    continue
                y_pos = yv[0]
                agrees = (rejections >= max_rejections and math.isfinite(last_y)
                          and _sign(y_pos) == _sign(last_y)
                          and abs(y_pos - last_y) <= reacquire_tol + 3.0 * math.sqrt(sv[0]))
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
        gate_i[k, 0], gate_i[k, 1], gate_f[k, 0] = rejections, open_gate, last_y
        n_use = 0
        nis = 0.0
        for j in range(p):
            if use[j]:
                n_use += 1
                nis += nis_all[j]
        res_f[k, 1] = yv[0]
        if n_use == 0:
            nis = 0.0
            for j in range(p):
                if ok[j]:
                    nis += nis_all[j]
            res_i[k, 0], res_i[k, 1] = 2, 0
            res_f[k, 0] = nis
            continue
        if ok[0] and not use[0]:
            code = 2
        res_i[k, 0], res_i[k, 1] = code, 1
        res_f[k, 0] = nis
        # update's arithmetic on the used components: S, its inverse, K = P H^T S^-1
        a = 0
        for j in range(p):
            if use[j]:
                used[a] = j
                a += 1
        for a in range(n_use):
            ja = used[a]
            for b in range(n_use):
                acc = 0.0
                for e in range(Hptr[k * p + ja], Hptr[k * p + ja + 1]):
                    acc += Hval[e] * PHT[Hcol[e], used[b]]
                S[a, b] = acc + (sig[ja] * sig[ja] if a == b else 0.0)
        if n_use == 1:
            SI[0, 0] = 1.0 / S[0, 0]
        else:
            det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
            SI[0, 0], SI[0, 1] = S[1, 1] / det, -S[0, 1] / det
            SI[1, 0], SI[1, 1] = -S[1, 0] / det, S[0, 0] / det
        for i in range(N):
            for b in range(n_use):
                acc = 0.0
                for a in range(n_use):
                    acc += PHT[i, used[a]] * SI[a, b]
                K[i, b] = acc
        for i in range(N):
            ky = 0.0
            for a in range(n_use):
                ky += K[i, a] * yv[used[a]]
            xs[ox + i] = xs[ox + i] + ky
        # the columns where I - K H differs from the identity: the used rows' non-zeros, ascending
        m = 0
        for a in range(n_use):
            for e in range(Hptr[k * p + used[a]], Hptr[k * p + used[a] + 1]):
                c = Hcol[e]
                at = m
                for q in range(m):
                    if cols[q] >= c:
                        at = q
                        break
                if at < m and cols[at] == c:
                    continue
                for q in range(m, at, -1):
                    cols[q] = cols[q - 1]
                cols[at] = c
                m += 1
        for a in range(n_use):                     # hv[a, q]: used row a of H at column cols[q]
            for q in range(m):
                hv[a, q] = 0.0
                for e in range(Hptr[k * p + used[a]], Hptr[k * p + used[a] + 1]):
                    if Hcol[e] == cols[q]:
                        hv[a, q] = Hval[e]
        # row r of I - K H as (column, value) pairs in ascending columns: its diagonal and H's columns
        for r in range(N):
            n_c = 0
            diag_done = False
            for q in range(m):
                c = cols[q]
                if not diag_done and r < c:
                    cidx[r, n_c], coef[r, n_c] = r, 1.0
                    n_c += 1
                    diag_done = True
                kh = 0.0
                for a in range(n_use):
                    if hv[a, q] != 0.0:
                        kh += K[r, a] * hv[a, q]
                cidx[r, n_c], coef[r, n_c] = c, (1.0 if r == c else 0.0) - kh
                n_c += 1
                if r == c:
                    diag_done = True
            if not diag_done:
                cidx[r, n_c], coef[r, n_c] = r, 1.0
                n_c += 1
            if n_c < coef.shape[1]:
                cidx[r, n_c] = -1                      # end of the row
        # P = (I - K H) P (I - K H)^T + K R K^T. Each product as a sum of scaled rows (the inner
        # loops independent: no chain of additions to wait on), the first one stored transposed
        # so that the second also runs along rows.
        for i in range(N):
            for j in range(N):
                row[j] = 0.0
            for q in range(coef.shape[1]):
                c = cidx[i, q]
                if c < 0:
                    break
                w, base = coef[i, q], oP + c * N
                for j in range(N):
                    row[j] += w * Ps[base + j]
            for j in range(N):
                T[j, i] = row[j]                       # T: ((I - K H) P) transposed
        for a in range(n_use):
            for i in range(N):
                KRt[a, i] = K[i, a] * (sig[used[a]] * sig[used[a]])  # (K R)^T, R diagonal
        for j in range(N):
            for i in range(N):
                row[i] = 0.0
            for q in range(coef.shape[1]):
                c = cidx[j, q]
                if c < 0:
                    break
                w = coef[j, q]
                for i in range(N):
                    row[i] += T[c, i] * w
            for i in range(N):
                krow[i] = 0.0
            for a in range(n_use):
                kja = K[j, a]
                for i in range(N):
                    krow[i] += KRt[a, i] * kja         # column j of K R K^T
            for i in range(N):
                Ps[oP + i * N + j] = row[i] + krow[i]
    best = 0
    for k in range(n_scored):
        scores[k] = forget * scores[k] + gate_f[k, 1]
    for k in range(n_scored):                      # np.argmax's choice (the first; NaN wins)
        if scores[k] != scores[k]:
            best = k
            break
        if scores[k] > scores[best]:
            best = k
    switch_to = -1
    if best != active and scores[best] - scores[active] > switch_nats:
        switch_to = best
    slot = switch_to if switch_to >= 0 else (n_scored if n > n_scored else active)
    return switch_to, res_i[slot, 0], res_i[slot, 1] != 0, res_f[slot, 0], res_f[slot, 1]


@njit(**_JIT)
def stack_predict(xs, Ps, Fval, Fcol, Fptr, Bs, Qs, sizes, offs_x, offs_P, u):
    """predict for every filter of a stack with the same input ``u``, in place: ``x = F x + B
    u``, ``P = F P F^T + Q`` (F in compressed rows, row ``offs_x[k] + r``: filter k's row r;
    ``Bs`` like xs, ``Qs`` like Ps)."""
    n = sizes.shape[0]
    n_max = 0
    for k in range(n):
        n_max = max(n_max, sizes[k])
    x2 = np.empty(n_max)
    col = np.empty(n_max)
    FPt = np.empty((n_max, n_max))
    for k in range(n):
        N, ox, oP = sizes[k], offs_x[k], offs_P[k]
        # F P as sums of scaled rows of P (independent inner loops), stored transposed
        for i in range(N):
            acc = 0.0
            for e in range(Fptr[ox + i], Fptr[ox + i + 1]):
                acc += Fval[e] * xs[ox + Fcol[e]]
            x2[i] = acc + Bs[ox + i] * u
            for j in range(N):
                col[j] = 0.0
            for e in range(Fptr[ox + i], Fptr[ox + i + 1]):
                f, base = Fval[e], oP + Fcol[e] * N
                for j in range(N):
                    col[j] += f * Ps[base + j]
            for j in range(N):
                FPt[j, i] = col[j]
        # column j of (F P) F^T: the rows of (F P)^T that F's row j picks, scaled
        for j in range(N):
            xs[ox + j] = x2[j]
            for i in range(N):
                col[i] = 0.0
            for e in range(Fptr[ox + j], Fptr[ox + j + 1]):
                f, c = Fval[e], Fcol[e]
                for i in range(N):
                    col[i] += FPt[c, i] * f
            for i in range(N):
                Ps[oP + i * N + j] = col[i] + Qs[oP + i * N + j]


_a2 = nt.Array(nt.float64, 2, "C")
_a2a = nt.Array(nt.float64, 2, "A")
_a1 = nt.Array(nt.float64, 1, "C")
_i1 = nt.Array(nt.int64, 1, "C")
_i2 = nt.Array(nt.int64, 2, "C")
SIGNATURES = [
    # (the largest first: a first run's helpers take the loop's list from its end)
    (stack_correct, [nt.Tuple((nt.int64, nt.int64, nt.boolean, nt.float64, nt.float64))(
        _a1, _a1, _a1, _a1, _a1, _i1, _i1, _i1, _i1, _i1, _a2, _a1, _a1, _i2, _a2, _i2, _a2,
        _i2, _a2, _a1, nt.float64, nt.float64, nt.int64, nt.int64)]),
    (update, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2))(_a2, _a2, _a2, _a2, _a2)]),
    (gated_correct, [nt.Tuple((_a2, _a2, _a2, _a2, _a2, _a2, nt.int64, nt.boolean, nt.float64,
                               nt.float64, nt.int64, nt.float64, nt.int64, nt.float64))(
        _a2, _a2, _a2, _a1, _a1, _a1, nt.float64, nt.int64, nt.float64, nt.int64, nt.int64,
        nt.float64, nt.int64, nt.float64)]),
    (predict, [nt.Tuple((_a2, _a2))(_a2, _a2, _a2, _a2, nt.float64, _a2)]),
    (stack_predict, [nt.none(_a1, _a1, _a1, _i1, _i1, _a1, _a1, _i1, _i1, _i1, nt.float64)]),
]
