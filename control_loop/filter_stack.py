"""Kalman filters' states in stacked arrays, corrected and predicted by one compiled call each
per sample (a latency bank's filters), and a lone filter on the same kernels.

What this module is for: the latency bank (``control_loop.latency_id``) runs five filters that
see the same frames and the same force; called one by one, each filter's compiled correction
and prediction cost more in numba's dispatch and in boxing their results than in arithmetic.
Here every filter's estimate and covariance live in two flat arrays (filter k's ``(N, 1)`` x and
``(N, N)`` P at its offsets, row-major), its ``kf.x`` and ``kf.P`` are views of its blocks (so
they read as before, and C-contiguous, so the filter's own methods still take them), and its
gate state arrays (``BallKalman._gate_i``, ``_gate_f``) are rows of the stack's.
``control_loop.filter_kernels.stack_correct`` and ``stack_predict`` update them in place.
:class:`LoneFilter` runs one filter through the same kernels (its state copied in and out):
``BallKalman``'s own compiled correction and prediction, so a bank's filters compute exactly
what they would alone. What it is not for: the bank's logic (scores, switches, hand-overs:
``latency_id``) or the filter's (``kalman``).

What the stack keeps and what it does not: a filter whose ``kf.x`` or ``kf.P`` has been
replaced (its own ``correct``/``predict``, filterpy's, an assignment) is no longer attached
(:meth:`FilterStack.attached`); the bank then stacks its filters afresh, from their current
state. The model (``kf.F``, ``kf.B``, ``kf.H``, ``kf.Q``, the sigmas and the gate's settings)
is read when the stack is built; a model matrix replaced by another makes the bank stack
afresh (:meth:`FilterStack.current`), one changed in place is not seen. filterpy's
bookkeeping attributes (``kf.y``, ``kf.S``, ``kf.K``, ``kf.x_prior``, ...) are not refreshed by
the stacked calls (nothing reads them of a bank's filters); a lone filter's are.
"""
from __future__ import annotations

import numpy as np

__all__ = ["FilterStack", "LoneFilter", "stackable"]


def stackable(f) -> bool:
    """Whether the stacked kernels do what ``f``'s own compiled correction and prediction do:
    no fixed gain (a Kalman gain), fading memory 1, one or two outputs."""
    return f.fixed_gain is None and f.p <= 2 and f.kf._alpha_sq == 1.0


def _compressed_rows(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(values, columns, row_counts)`` of the non-zero entries of ``M``, row by row, columns
    ascending (the order the kernels sum in)."""
    rows, cols = np.nonzero(M)                   # row-major order: columns ascending per row
    counts = np.bincount(rows, minlength=M.shape[0])
    return M[rows, cols].astype(float), cols.astype(np.int64), counts.astype(np.int64)


class FilterStack:
    """The filters ``filters`` (``BallKalman``, all :func:`stackable`, the same number of
    outputs) on stacked arrays; the first ``n_scored`` are a bank's scored candidates.

    Building it copies each filter's x, P and gate state into the stack and points the filter
    at its blocks.
    """

    def __init__(self, filters, n_scored: int) -> None:
        self.filters = tuple(filters)
        self.n_scored = int(n_scored)
        p = self.filters[0].p
        if any(f.p != p for f in self.filters) or not all(stackable(f) for f in self.filters):
            raise ValueError("a filter stack needs stackable filters of one number of outputs")
        self.p = p
        sizes = [f.kf.x.shape[0] for f in self.filters]
        self.sizes = np.array(sizes, np.int64)
        self.offs_x = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.offs_P = np.concatenate([[0], np.cumsum(np.square(sizes))[:-1]]).astype(np.int64)
        n_x, n_P = int(sum(sizes)), int(sum(s * s for s in sizes))
        self.xs, self.Ps = np.empty(n_x), np.empty(n_P)
        self.xs_prior, self.Ps_prior = np.empty(n_x), np.empty(n_P)
        self.Bs, self.Qs = np.empty(n_x), np.empty(n_P)
        F_parts, H_parts = [], []
        n = len(self.filters)
        self.gate_i = np.zeros((n, 2), np.int64)
        self.gate_f = np.zeros((n, 2))
        self.cfg_i = np.zeros((n, 2), np.int64)
        self.cfg_f = np.zeros((n, 3))
        self.sigma = np.zeros((n, p))
        self.res_i = np.zeros((n, 3), np.int64)
        self.res_f = np.zeros((n, 2))
        self.upd = np.zeros((n, max(sizes) * p + p + 2 * p * p))
        self._x_views, self._P_views = [], []
        for k, f in enumerate(self.filters):
            N, ox, oP = sizes[k], int(self.offs_x[k]), int(self.offs_P[k])
            kf = f.kf
            xv = self.xs[ox:ox + N].reshape(N, 1)
            Pv = self.Ps[oP:oP + N * N].reshape(N, N)
            xv[...] = kf.x
            Pv[...] = kf.P
            self.Bs[ox:ox + N] = np.asarray(kf.B, float).reshape(N)
            self.Qs[oP:oP + N * N] = np.asarray(kf.Q, float).reshape(N * N)
            F_parts.append(_compressed_rows(np.asarray(kf.F, float)))
            H_parts.append(_compressed_rows(np.asarray(kf.H, float)))
            self.gate_i[k] = f._gate_i
            self.gate_f[k] = f._gate_f
            self.cfg_i[k] = (f.max_rejections, f.recovery_samples)
            self.cfg_f[k] = (f._gate1_or_nan, f.reacquire_tolerance_m, f.cap_nis)
            self.sigma[k] = f.sigma
            kf.x, kf.P = xv, Pv
            f._gate_i, f._gate_f = self.gate_i[k], self.gate_f[k]
            self._x_views.append(xv)
            self._P_views.append(Pv)
        self.Fval, self.Fcol, self.Fptr = self._join(F_parts)
        self.Hval, self.Hcol, self.Hptr = self._join(H_parts)
        self._attached = tuple(zip(self.filters, self._x_views, self._P_views))
        self._models = tuple((f, xv, Pv, f.kf.F, f.kf.B, f.kf.H, f.kf.Q)
                             for f, xv, Pv in self._attached)
        self._ids = frozenset(id(f) for f in self.filters)
        # the kernels' fixed operands, in their order (a call then unpacks two tuples instead
        # of looking up twenty attributes)
        self._correct_head = (self.xs, self.Ps, self.xs_prior, self.Ps_prior, self.Hval,
                              self.Hcol, self.Hptr, self.sizes, self.offs_x, self.offs_P,
                              self.sigma)
        self._correct_mid = (self.gate_i, self.gate_f, self.cfg_i, self.cfg_f, self.res_i,
                             self.res_f, self.upd)
        self._predict_head = (self.xs, self.Ps, self.Fval, self.Fcol, self.Fptr, self.Bs,
                              self.Qs, self.sizes, self.offs_x, self.offs_P)

    @staticmethod
    def _join(parts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The filters' compressed rows one after the other, with one row pointer array."""
        vals = np.concatenate([v for v, _, _ in parts])
        cols = np.concatenate([c for _, c, _ in parts])
        counts = np.concatenate([n for _, _, n in parts])
        return vals, cols, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    def attached(self) -> bool:
        """Every filter still reads its x and P from the stack (none was replaced)."""
        # (the gate arrays are replaced only by another stack, which replaces x and P too)
        for f, xv, Pv in self._attached:
            kf = f.kf
            if kf.x is not xv or kf.P is not Pv:
                return False
        return True

    def current(self) -> bool:
        """:meth:`attached`, and every filter's ``kf.F``, ``kf.B``, ``kf.H``, ``kf.Q`` the
        arrays the stack was built from (one replaced: stack afresh; changed in place: not
        seen)."""
        for f, xv, Pv, F, B, H, Q in self._models:
            kf = f.kf
            if (kf.x is not xv or kf.P is not Pv or kf.F is not F or kf.B is not B
                    or kf.H is not H or kf.Q is not Q):
                return False
        return True

    def holds(self, f) -> bool:
        """Whether ``f`` is one of the stack's filters (which it keeps alive: ids are safe)."""
        return id(f) in self._ids

    def prior(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Filter ``k``'s ``(x, P)`` before the last :meth:`correct` (views: copy to keep)."""
        N, ox, oP = int(self.sizes[k]), int(self.offs_x[k]), int(self.offs_P[k])
        return self.xs_prior[ox:ox + N].reshape(N, 1), self.Ps_prior[oP:oP + N * N].reshape(N, N)

    def correct(self, kern, z: np.ndarray, s_in: np.ndarray, scores: np.ndarray, forget: float,
                switch_nats: float, active: int) -> tuple:
        """Every filter corrected by the frame ``z`` (p,) with this frame's sigmas ``s_in``
        (p,), the candidates' ``scores`` updated (in place): ``filter_kernels.stack_correct``'s
        ``(switch_to, code, used, nis, y0)``."""
        return kern.filt.stack_correct(*self._correct_head, s_in, z, *self._correct_mid, scores,
                                       forget, switch_nats, active, self.n_scored)

    def predict(self, kern, u: float) -> None:
        """Every filter's time update with the force ``u`` (N)."""
        kern.filt.stack_predict(*self._predict_head, u)


class LoneFilter:
    """One filter (``BallKalman``, :func:`stackable`) through the stacked kernels: its x and P
    copied in, the results assigned as new arrays (as filterpy's own update and predict do),
    filterpy's ``K``, ``y``, ``S``, ``SI``, ``z``, ``x_post``, ``P_post`` set when every
    component was used, ``x_prior``, ``P_prior`` after a prediction. The filter's own
    compiled correction and prediction: one kernel of each for a lone filter and a bank.

    The model is read at construction; :meth:`fits` tells whether the filter still has it.
    """

    def __init__(self, f) -> None:
        kf = f.kf
        N, p = kf.x.shape[0], f.p
        self.N, self.p = N, p
        self.F, self.B, self.H, self.Q = kf.F, kf.B, kf.H, kf.Q
        self.xs, self.Ps = np.empty(N), np.empty(N * N)
        self.xs_prior, self.Ps_prior = np.empty(N), np.empty(N * N)
        Hval, Hcol, Hn = _compressed_rows(np.asarray(kf.H, float))
        Fval, Fcol, Fn = _compressed_rows(np.asarray(kf.F, float))
        self.sizes = np.array([N], np.int64)
        self.offs = np.zeros(1, np.int64)
        self.sigma = np.asarray(f.sigma, float).reshape(1, p).copy()
        self.cfg_i = np.zeros((1, 2), np.int64)
        self.cfg_f = np.zeros((1, 3))
        self.res_i = np.zeros((1, 3), np.int64)
        self.res_f = np.zeros((1, 2))
        self.upd = np.zeros((1, N * p + p + 2 * p * p))
        self.scores = np.zeros(0)
        self._gates = (None, None, None)          # (the filter's gate arrays, their (1, 2) views)
        self._correct_head = (self.xs, self.Ps, self.xs_prior, self.Ps_prior, Hval, Hcol,
                              np.concatenate([[0], np.cumsum(Hn)]).astype(np.int64),
                              self.sizes, self.offs, self.offs, self.sigma)
        self._predict_head = (self.xs, self.Ps, Fval, Fcol,
                              np.concatenate([[0], np.cumsum(Fn)]).astype(np.int64),
                              np.asarray(kf.B, float).reshape(N).copy(),
                              np.asarray(kf.Q, float).reshape(N * N).copy(),
                              self.sizes, self.offs, self.offs)

    def fits(self, f) -> bool:
        """Whether ``f`` still has the model (and sigmas) this was built from."""
        kf = f.kf
        return (kf.F is self.F and kf.B is self.B and kf.H is self.H and kf.Q is self.Q
                and kf.x.shape[0] == self.N and np.array_equal(f.sigma, self.sigma[0]))

    def correct(self, kern, f, z: np.ndarray, s_in: np.ndarray) -> tuple:
        """``f`` corrected by the frame ``z`` (p,), this frame's sigmas ``s_in`` (p,); its gate
        state updated in place: ``(code, used, nis, y0)``."""
        kf = f.kf
        N, p = self.N, self.p
        self.xs[:] = kf.x.reshape(N)
        self.Ps[:] = kf.P.reshape(N * N)
        gi, gf = f._gate_i, f._gate_f
        if self._gates[0] is not gi or self._gates[1] is not gf:
            self._gates = (gi, gf, (gi.reshape(1, 2), gf.reshape(1, 2)))
        gi2, gf2 = self._gates[2]
        self.cfg_i[0, 0], self.cfg_i[0, 1] = f.max_rejections, f.recovery_samples
        self.cfg_f[0, 0], self.cfg_f[0, 1], self.cfg_f[0, 2] = (
            f._gate1_or_nan, f.reacquire_tolerance_m, f.cap_nis)
        _, code, used, nis, y0 = kern.filt.stack_correct(
            *self._correct_head, s_in, z, gi2, gf2, self.cfg_i, self.cfg_f, self.res_i,
            self.res_f, self.upd, self.scores, 1.0, 0.0, 0, 0)
        if used:
            kf.x = self.xs.reshape(N, 1).copy()
            kf.P = self.Ps.reshape(N, N).copy()
            if self.res_i[0, 2] == p:          # every component used: filterpy's attributes
                u = self.upd[0]
                kf.K = u[:N * p].reshape(N, p).copy()
                kf.y = u[N * p:N * p + p].reshape(p, 1).copy()
                kf.S = u[N * p + p:N * p + p + p * p].reshape(p, p).copy()
                kf.SI = u[N * p + p + p * p:N * p + p + 2 * p * p].reshape(p, p).copy()
                kf.z = z.reshape(-1, 1).copy()
                kf.x_post, kf.P_post = kf.x.copy(), kf.P.copy()
                kf._log_likelihood = kf._likelihood = kf._mahalanobis = None
        return code, used, nis, y0

    def predict(self, kern, f, u: float) -> None:
        """``f``'s time update with the force ``u`` (filterpy's predict, fading memory 1)."""
        kf = f.kf
        N = self.N
        self.xs[:] = kf.x.reshape(N)
        self.Ps[:] = kf.P.reshape(N * N)
        kern.filt.stack_predict(*self._predict_head, u)
        kf.x = self.xs.reshape(N, 1).copy()
        kf.P = self.Ps.reshape(N, N).copy()
        kf.x_prior, kf.P_prior = kf.x.copy(), kf.P.copy()
