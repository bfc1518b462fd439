"""The Kalman filter's compiled cores (numba, nopython, ``cache=True``): filterpy's update
(Joseph form) with ``BallKalman``'s gate, and its predict, for one filter or a stack of them.

What this module is for: ``BallKalman``'s measurement and time updates when the loop's kernels
are in force (:mod:`control_loop.compiled`), for a lone filter and for a latency bank's five
(``control_loop.filter_stack``: each filter's x and P in one flat array, filter k's block at
its offsets, row-major). The same equations as ``filterpy.kalman.KalmanFilter.update`` and
``predict`` and the same logic as ``BallKalman.correct`` (gating, reacquisition, missing
components), in loops over the entries instead of numpy calls on small arrays (whose call
overhead is most of their cost), all the filters in one call (one call each cost more in
numba's dispatch and boxing than in arithmetic). The structural zeros of H and F (and of I - K
H, which differs from the identity only in H's columns) are left out: a left-out term is an
exact +-0 (its other factor finite), the sums that remain are taken in index order, so the
results are those of dense products summed in index order to the bit (the kernels these
replaced; the tests compare a bank with lone filters), and agree with filterpy's (numpy's BLAS
groups its sums otherwise) to rounding. The products of I - K H with P are O(N^2). Not for the
filter's design (``kalman``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

_JIT = dict(cache=True, nogil=True, error_model="numpy")


#: reason codes of :func:`stack_correct` (``BallKalman.correct``'s reasons)
REASONS = ("ok", "reacquired", "gated", "missing")


# --------------------------------------------------------------------------- the stack


@njit(**_JIT)
def _sign(v):
    """np.sign of a finite float (math's functions and comparisons here: numpy's scalar
    functions cost seconds of compiling in a kernel this long)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@njit(**_JIT)
def stack_correct(xs, Ps, xs_prior, Ps_prior, Hval, Hcol, Hptr, sizes, offs_x, offs_P, sigma,
                  s_in, z, gate_i, gate_f, cfg_i, cfg_f, res_i, res_f, upd, scores, forget,
                  switch_nats, active, n_scored):
    """Every filter of a stack corrected by one frame (``BallKalman.correct``'s logic,
    filterpy's update's arithmetic, in place) and a latency bank's decision from its
    candidates' scores (none when ``n_scored`` is 0: a lone filter).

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
    res_i, res_f : (n, 3), (n, 2) arrays
        Receive each filter's (code: an index into :data:`REASONS`, used, components used),
        (nis of the components used, or of all present when none was; the position's
        innovation).
    upd : (n, N_max p + p + 2 p^2) array
        Receives, for each filter that used every component, filterpy's ``K`` (N, p), ``y``,
        ``S``, ``SI`` (p, p), row-major, one after the other.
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
        # filter k: BallKalman.correct's logic, its gate state in gate_i[k] = (rejections, open_gate)
        # and gate_f[k, 0] = last_y, its result into res_i[k] = (code, used), res_f[k] = (nis, y0),
        # its prior's log-likelihood into gate_f[k, 1]
        N, p = sizes[k], z.shape[0]
        ox, oP = offs_x[k], offs_P[k]
        n_ok = 0
        for j in range(p):
            ok[j] = math.isfinite(z[j])
            n_ok += ok[j]
        gate_f[k, 1] = 0.0
        res_i[k, 2] = 0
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
        # the gate (its state in gate_i[k] = (rejections, open_gate) and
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
        res_i[k, 0], res_i[k, 1], res_i[k, 2] = code, 1, n_use
        res_f[k, 0] = nis
        # filterpy's update on the used components: S, its inverse, K = P H^T S^-1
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
        if n_use == p:             # filterpy's K, y, S, SI (a lone filter keeps them)
            for i in range(N):
                for a in range(p):
                    upd[k, i * p + a] = K[i, a]
            for a in range(p):
                upd[k, N * p + a] = yv[a]
                for b in range(p):
                    upd[k, N * p + p + a * p + b] = S[a, b]
                    upd[k, N * p + p + p * p + a * p + b] = SI[a, b]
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
    if n_scored and best != active and scores[best] - scores[active] > switch_nats:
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
_a1 = nt.Array(nt.float64, 1, "C")
_i1 = nt.Array(nt.int64, 1, "C")
_i2 = nt.Array(nt.int64, 2, "C")
SIGNATURES = [
    # (the largest first: a first run's helpers take the loop's list from its end)
    (stack_correct, [nt.Tuple((nt.int64, nt.int64, nt.boolean, nt.float64, nt.float64))(
        _a1, _a1, _a1, _a1, _a1, _i1, _i1, _i1, _i1, _i1, _a2, _a1, _a1, _i2, _a2, _i2, _a2,
        _i2, _a2, _a2, _a1, nt.float64, nt.float64, nt.int64, nt.int64)]),
    (stack_predict, [nt.none(_a1, _a1, _a1, _i1, _i1, _a1, _a1, _i1, _i1, _i1, nt.float64)]),
]
