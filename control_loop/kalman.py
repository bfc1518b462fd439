"""Discrete Kalman filter for the ball-and-beam: procedural core plus a thin runtime class.

What this module is for: estimating the paper's state ``[x', x'dot, alpha, alphadot]`` from the
camera's ball position, one sample at a time, with the faults a camera brings: a missed frame
(predict only), an outlier (chi-square gate on the innovation), a per-frame variance (the
vision's ``sigma_m``), and latency (the measurement describes the state ``d + f`` samples ago).
What it is not for: choosing the controller (``control_loop.controllers``) or the LTR design
(``control_loop.ltr``).

Two estimator forms (Franklin, Powell & Workman, *Digital Control*, ch. 8):

* **current** ``x(k|k)``: at sample k the measurement y(k) corrects the prediction before the
  control is computed, ``x(k|k) = x(k|k-1) + M (y(k) - C x(k|k-1))`` and ``u(k) = -K x(k|k)``.
  ``M`` is the *current* (filtered) gain, what filterpy calls ``K``. The control uses the newest
  frame, at the price of computing u(k) inside the sample (vision + filter + control < Ts).
* **predictor** ``x(k|k-1)``: ``u(k) = -K x(k|k-1)`` uses only y(k-1) and older, so a whole
  sample is available for the computation; ``x(k+1|k) = A x(k|k-1) + B u(k) + L (y(k) - C
  x(k|k-1))`` with the *predictor* gain ``L = A M`` - what ``control.dlqe`` returns. Costs one
  sample of phase lag; it is also the form in which loop-transfer recovery is never exact.

Latency is handled by state augmentation: the state is extended with the last ``d`` outputs
``[x(k), y(k-1), ..., y(k-d)]`` and the camera measures the last of them; a fraction of a
sample (the camera's 27 ms of 50, ``control_loop.timing``) adds one block: the output at the
exposure instant between two samples, from the zero-order hold over the part of the sample
before it (``augment_latency``). The augmented filter is exact for a known, constant latency;
with no latency it is the plain filter of the plant.

Shapes: ``x`` is always an ``(n, 1)`` column (filterpy's convention; a 1-D ``x`` with an
``(n, 1)`` ``B`` would silently broadcast into an ``n x n`` matrix), ``P`` and ``Q`` are
``(n, n)``, ``H`` is ``(p, n)``, ``R`` is ``(p, p)`` (p = 1: ball position; p = 2: position
and the camera's beam angle, or the encoder's; p = 3: both angles). A missing component (NaN)
is left out of that sample's update.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.stats

from control_loop.compiled import plant_kernels
from control_loop.filter_stack import LoneFilter

__all__ = [
    "predict",
    "update",
    "innovation",
    "chi2_gate_threshold",
    "SteadyStateGain",
    "steady_state_gain",
    "AugmentedModel",
    "augment_latency",
    "partial_zoh",
    "CorrectionResult",
    "BallKalman",
]


# --------------------------------------------------------------------------- procedural core
def predict(x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray,
            B: np.ndarray | None = None, u: float | np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Time update ``x(k+1|k) = F x + B u``, ``P(k+1|k) = F P F^T + Q``.

    Parameters
    ----------
    x : (n, 1) array
    P, F, Q : (n, n) arrays
    B : (n, m) array, optional
    u : float or (m, 1) array, optional
        Input applied over the coming sample (the *saturated* force, newtons).

    Returns
    -------
    x, P : (n, 1) and (n, n) arrays
    """
    x = F @ x
    if B is not None and u is not None:
        x = x + B @ np.atleast_2d(np.asarray(u, dtype=float)).reshape(B.shape[1], 1)
    P = F @ P @ F.T + Q
    return x, P


def innovation(x: np.ndarray, P: np.ndarray, z: float, H: np.ndarray, R: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Innovation ``y = z - H x`` and its covariance ``S = H P H^T + R`` for the *current* prior.

    Computed here, not read from filterpy: after ``update(None)`` filterpy leaves ``S`` from the
    last real update, so a gate built on it would test against a stale covariance.

    Returns
    -------
    y : (p, 1) array
    S : (p, p) array
    """
    y = np.asarray(z, float).reshape(-1, 1) - H @ x
    S = H @ P @ H.T + R
    return y, S


def update(x: np.ndarray, P: np.ndarray, z: float, H: np.ndarray, R: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Measurement update (Joseph form, which keeps P symmetric positive semi-definite).

    Returns
    -------
    x, P : (n, 1), (n, n) arrays
        Posterior ``x(k|k)``, ``P(k|k)``.
    y, S, M : (p, 1), (p, p), (n, p) arrays
        Innovation, its covariance, and the current gain used.
    """
    y, S = innovation(x, P, z, H, R)
    M = P @ H.T @ np.linalg.inv(S)
    x = x + M @ y
    I_MH = np.eye(P.shape[0]) - M @ H
    P = I_MH @ P @ I_MH.T + M @ R @ M.T
    return x, P, y, S, M


def chi2_gate_threshold(probability: float = 0.999, dof: int = 1) -> float:
    """Normalised-innovation-squared threshold: accept when ``y^T S^-1 y <= threshold``.

    ``probability`` is the fraction of good measurements that pass (0.999 -> 10.83 for one
    degree of freedom, i.e. a 3.29-sigma gate).
    """
    if not 0.0 < probability < 1.0:
        raise ValueError(f"probability must be in (0, 1), got {probability}")
    return float(scipy.stats.chi2.ppf(probability, dof))


@dataclass(frozen=True)
class SteadyStateGain:
    """Steady-state Kalman filter of ``x(k+1) = A x + w, y = C x + v`` (cov Q, R).

    Attributes
    ----------
    P_pred : (n, n) array
        Prior covariance ``P(k|k-1)``, the solution of the filter DARE.
    P_filt : (n, n) array
        Posterior covariance ``P(k|k)``.
    M : (n, p) array
        Current (filtered) gain ``P_pred C^T (C P_pred C^T + R)^-1`` - filterpy's ``K``.
    L : (n, p) array
        Predictor gain ``A M`` - what ``control.dlqe`` returns.
    """

    P_pred: np.ndarray
    P_filt: np.ndarray
    M: np.ndarray
    L: np.ndarray


def steady_state_gain(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray
                      ) -> SteadyStateGain:
    """Steady-state gains from ``scipy.linalg.solve_discrete_are`` (the filter's Riccati).

    scipy rather than ``control.dlqe``: python-control's symmetry check has an absolute
    tolerance and rejects a large ``q^2 B B^T`` (the LTR sweep) as "not symmetric".
    """
    A = np.asarray(A, float)
    C = np.atleast_2d(np.asarray(C, float))
    Q = np.asarray(Q, float)
    Q = 0.5 * (Q + Q.T)
    R = np.atleast_2d(np.asarray(R, float))
    P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, R)
    P = 0.5 * (P + P.T)
    S = C @ P @ C.T + R
    M = P @ C.T @ np.linalg.inv(S)
    P_filt = (np.eye(A.shape[0]) - M @ C) @ P
    return SteadyStateGain(P_pred=P, P_filt=0.5 * (P_filt + P_filt.T), M=M, L=A @ M)


# --------------------------------------------------------------------------- latency
@dataclass(frozen=True)
class AugmentedModel:
    """The plant with measurement latency, as one state model the filter runs on.

    Whole samples (``f = 0``), state ``[x(k) (n), y(k-1) (q), ..., y(k-d) (q)]``: the sensor
    delivers ``y(k-d) = C_d x(k-d)``. With a fraction ``0 < f < 1`` of a sample on top, the
    frame shows the plant at ``t_k - (d + f) Ts``, between two samples; the state is
    ``[x(k), w(k), w(k-1), ..., w(k-d)]`` with ``w(k) = C_d x(t_k - f Ts) = C_d (Phi_a x(k-1) +
    Gamma_a u(k-1))``, ``Phi_a = e^{A_c a}``, ``Gamma_a = int_0^a e^{A_c s} ds B_c``,
    ``a = (1 - f) Ts`` (the zero-order hold of the force over the part of the sample before
    the exposure), and the sensor delivers ``w(k-d)``. ``q`` is the number of delayed outputs
    (rows of ``C`` marked ``delayed``); the others are read at the sample instant (an encoder
    latched by the board).

    Attributes
    ----------
    F : (N, N) array, N = n + q (d + [f > 0])
    B : (N, 1) array
    H : (p, N) array
    Q : (N, N) array
        Process noise only on the plant block (the delayed outputs are exact copies).
    n_plant : int
    latency_samples : float
        ``d + f``.
    delayed : (p,) bool array
    """

    F: np.ndarray
    B: np.ndarray
    H: np.ndarray
    Q: np.ndarray
    n_plant: int
    latency_samples: float
    delayed: np.ndarray = None


def partial_zoh(A_c: np.ndarray, B_c: np.ndarray, a_s: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi_a, Gamma_a)``: the zero-order hold of ``(A_c, B_c)`` over ``a_s`` seconds."""
    A_c = np.asarray(A_c, float)
    n = A_c.shape[0]
    B_c = np.asarray(B_c, float).reshape(n, -1)
    m = B_c.shape[1]
    Mx = np.zeros((n + m, n + m))
    Mx[:n, :n] = A_c
    Mx[:n, n:] = B_c
    E = scipy.linalg.expm(Mx * float(a_s))
    return E[:n, :n], E[:n, n:]


def augment_latency(A: np.ndarray, B: np.ndarray, C: np.ndarray, Q: np.ndarray,
                    latency_samples: float, partial_step: tuple | None = None,
                    delayed=None) -> AugmentedModel:
    """Augment ``(A, B, C, Q)`` with the measurement latency (see :class:`AugmentedModel`).

    Parameters
    ----------
    A, B, C, Q : arrays (n, n), (n, 1), (p, n), (n, n)
        Discrete model at Ts.
    latency_samples : float
        ``d + f`` >= 0; a fraction needs ``partial_step``.
    partial_step : (Phi_a, Gamma_a), optional
        The zero-order hold over ``(1 - f) Ts`` (:func:`partial_zoh` of the continuous model).
    delayed : (p,) bools, optional
        Which outputs carry the latency (default: all).
    """
    L = float(latency_samples)
    if not L >= 0:
        raise ValueError(f"latency_samples must be >= 0, got {latency_samples}")
    d = int(np.floor(L + 1e-9))
    f = L - d
    frac = f > 1e-9
    if frac and partial_step is None:
        raise ValueError(f"a fractional latency ({L:g} samples) needs partial_step "
                         "(the zero-order hold over the part of a sample before the exposure)")
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    C = np.atleast_2d(np.asarray(C, float))
    n = A.shape[0]
    p = C.shape[0]
    dl = np.ones(p, bool) if delayed is None else np.asarray(delayed, bool).reshape(p)
    Cd = C[dl]
    q = Cd.shape[0]
    blocks = d + (1 if frac else 0)
    N = n + q * blocks
    F = np.zeros((N, N))
    F[:n, :n] = A
    Ba = np.zeros((N, B.shape[1]))
    Ba[:n] = B
    H = np.zeros((p, N))
    H[~dl, :n] = C[~dl]
    if blocks == 0:
        H[dl, :n] = Cd
    else:
        if frac:
            Phi_a, Gam_a = (np.asarray(v, float) for v in partial_step)
            F[n:n + q, :n] = Cd @ Phi_a              # w(k+1) from x(k), u(k)
            Ba[n:n + q] = Cd @ Gam_a.reshape(n, -1)
        else:
            F[n:n + q, :n] = Cd                      # y(k) becomes the newest delayed output
        for j in range(1, blocks):
            F[n + j * q:n + (j + 1) * q, n + (j - 1) * q:n + j * q] = np.eye(q)   # shift
        H[dl, N - q:] = np.eye(q)
    Qa = np.zeros((N, N))
    Qa[:n, :n] = Q
    return AugmentedModel(F=F, B=Ba, H=H, Q=Qa, n_plant=n, latency_samples=L, delayed=dl)


# --------------------------------------------------------------------------- runtime class
@dataclass(frozen=True)
class CorrectionResult:
    """What happened to one measurement.

    Attributes
    ----------
    used : bool
        True when the measurement corrected the state.
    reason : str
        "ok", "missing" (no valid frame: predict only), "gated" (innovation beyond the chi-square
        gate), or "reacquired" (accepted after ``max_rejections`` consecutive gated frames).
    nis : float
        Normalised innovation squared ``y^2 / S`` (NaN when missing).
    innovation_m : float
    """

    used: bool
    reason: str
    nis: float = float("nan")
    innovation_m: float = float("nan")


#: the reasons of a correction, indexed by the compiled correction's code
#: (``control_loop.filter_kernels.REASONS``, kept equal by a test)
_REASONS = ("ok", "reacquired", "gated", "missing")


class BallKalman:
    """Runtime Kalman filter around ``filterpy.kalman.KalmanFilter``.

    One sample of the loop, current form::

        res = kf.correct(z, sigma_m)   # x(k|k); z None or NaN = missed frame
        u = controller(kf.x_plant)     # the plant block of x(k|k)
        kf.predict(u_saturated)        # x(k+1|k)

    Parameters
    ----------
    A, B, C : arrays (n, n), (n, 1), (p, n)
        Discrete design model (Ts already applied). p = 1: ball position only (the paper);
        p = 2: ball position and beam angle (encoder).
    Q : (n, n) array
        Process noise covariance of the plant block (for LTR: ``Q0 + q^2 B B^T``).
    sigma_m : float or (p,) sequence
        Nominal one-sigma noise of each output (m, rad), used when ``correct`` gets none.
    latency_samples : float
        Known latency of the measurement, in samples (state augmentation; a fraction needs
        ``partial_step``).
    partial_step : (Phi_a, Gamma_a), optional
        Zero-order hold of the plant over ``(1 - f) Ts`` for a fractional latency ``d + f``
        (:func:`partial_zoh`).
    delayed_outputs : (p,) bools, optional
        Which outputs carry the latency (default all; an encoder read at the sample does not).
    gate_probability : float or None
        Chi-square gate acceptance probability; None disables gating. Each component is gated
        on its own (one degree of freedom): the camera and the encoder fail independently.
    max_rejections : int
        After this many consecutive gated frames a frame that *agrees* with the last gated one
        is accepted ("reacquired"). An outlier is a single frame; a real push on the ball (a
        sudden state change the model does not know) keeps the innovation large and
        consistent on consecutive frames, so 1 gates isolated outliers while delaying a real
        push by one sample only.
    reacquire_tolerance_m : float
        "Agrees": same sign, and the position innovations of the two frames differ by at most
        this plus 3 sigma of the innovation. 1 cm covers a hard push (0.15 m/s moves the ball
        7.5 mm per sample); two independent 10 cm outliers agree by chance about 4% of the time.
    recovery_samples : int
        After a reacquisition (the model was wrong: the ball was pushed) the position gate is
        open for this many samples, while the estimate re-converges; otherwise the gate keeps
        refusing the frames that would correct it.
    fixed_gain : (N, p) array, optional
        Use this constant current gain M instead of the Kalman gain (a Luenberger observer in
        current form, e.g. from pole placement). ``P`` is then the error covariance of that
        observer under the given Q and sigma_m (propagated, so the gate widens after missed
        frames), starting from its steady state.
    x0 : (n,) array, optional
    P0 : (N, N) array, optional
        Initial covariance (default: the steady-state prior, so the filter starts in steady state).
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, Q: np.ndarray,
                 sigma_m, latency_samples: float = 0,
                 gate_probability: float | None = 0.999, max_rejections: int = 1,
                 fixed_gain: np.ndarray | None = None, x0: np.ndarray | None = None,
                 P0: np.ndarray | None = None, reacquire_tolerance_m: float = 0.01,
                 recovery_samples: int = 10, partial_step: tuple | None = None,
                 delayed_outputs=None) -> None:
        from filterpy.kalman import KalmanFilter

        C = np.atleast_2d(np.asarray(C, float))
        p = C.shape[0]
        sig = np.broadcast_to(np.asarray(sigma_m, float), (p,)).copy()
        if np.any(sig <= 0):
            raise ValueError(f"sigma_m must be > 0, got {sigma_m}")
        self.model = augment_latency(A, B, C, Q, latency_samples, partial_step, delayed_outputs)
        m = self.model
        N = m.F.shape[0]
        self.p = p
        self.sigma = sig
        self.sigma_m = float(sig[0])
        self.gate_probability = gate_probability
        self._gates = {} if gate_probability is None else {
            k: chi2_gate_threshold(gate_probability, k) for k in range(1, p + 1)}
        self.gate = self._gates.get(1)
        self.max_rejections = int(max_rejections)
        self.reacquire_tolerance_m = float(reacquire_tolerance_m)
        self.recovery_samples = int(recovery_samples)
        # The gate's state and the last score in two small arrays, read and written through
        # the properties below: a latency bank's stacked kernels (control_loop.filter_stack)
        # make them rows of the stack's arrays and update them in place.
        self._gate_i = np.zeros(2, np.int64)           # rejections, open-gate samples left
        self._gate_f = np.array([np.nan, 0.0])         # last gated innovation (NaN: none), loglik
        self._gate1_or_nan = float("nan") if self.gate is None else float(self.gate)
        self._no_sigma = np.full(p, np.nan)
        #: cap of a component's NIS in :attr:`last_loglik` (a latency bank's score)
        self.cap_nis = 16.0
        self._lone_filter: LoneFilter | None = None
        R = np.diag(sig ** 2)
        # A tiny regulariser keeps the DARE solvable on the exact (noise-free) delay states.
        Qreg = m.Q + 1e-12 * np.eye(N)
        self.steady = steady_state_gain(m.F, m.H, Qreg, R)
        self.fixed_gain = None if fixed_gain is None else np.asarray(fixed_gain, float).reshape(N, p)
        if self.fixed_gain is not None:
            # Prior error covariance of the fixed-gain current observer:
            # e+ = F (I - M H) e + F M v + w.
            I_MH = np.eye(N) - self.fixed_gain @ m.H
            Acl = m.F @ I_MH
            Qcl = m.F @ self.fixed_gain @ R @ self.fixed_gain.T @ m.F.T + Qreg
            self._P_fixed = scipy.linalg.solve_discrete_lyapunov(Acl, Qcl)
        kf = KalmanFilter(dim_x=N, dim_z=p, dim_u=1)
        kf.F = m.F.copy()
        kf.B = m.B.copy()
        kf.H = m.H.copy()
        kf.Q = m.Q.copy()
        kf.R = R
        kf.x = np.zeros((N, 1))
        if x0 is not None:
            x0 = np.asarray(x0, float).reshape(-1)
            kf.x[: m.n_plant, 0] = x0
            y0 = (C @ x0)[m.delayed]
            q = len(y0)
            for j in range((N - m.n_plant) // max(q, 1)):   # at rest before t = 0
                kf.x[m.n_plant + j * q:m.n_plant + (j + 1) * q, 0] = y0
        kf.P = self.steady.P_pred.copy() if P0 is None else np.asarray(P0, float).copy()
        if self.fixed_gain is not None:
            kf.P = self._P_fixed.copy()
        self.kf = kf

    # ------------------------------------------------------------------ gate state
    @property
    def _rejections(self) -> int:
        """Consecutive gated position frames."""
        return int(self._gate_i[0])

    @_rejections.setter
    def _rejections(self, value: int) -> None:
        self._gate_i[0] = value

    @property
    def _open_gate(self) -> int:
        """Samples the position gate stays open after a reacquisition."""
        return int(self._gate_i[1])

    @_open_gate.setter
    def _open_gate(self, value: int) -> None:
        self._gate_i[1] = value

    @property
    def _last_gated_y(self) -> float | None:
        """The last gated position innovation (None: none since the last used frame)."""
        v = float(self._gate_f[0])
        return None if v != v else v

    @_last_gated_y.setter
    def _last_gated_y(self, value: float | None) -> None:
        self._gate_f[0] = np.nan if value is None else value

    @property
    def last_loglik(self) -> float:
        """The last correction's log-likelihood of its prior (compiled paths only; 0: none)."""
        return float(self._gate_f[1])

    @last_loglik.setter
    def last_loglik(self, value: float) -> None:
        self._gate_f[1] = value

    # ------------------------------------------------------------------ state access
    @property
    def x(self) -> np.ndarray:
        """Full (augmented) state estimate, (N, 1)."""
        return self.kf.x

    @property
    def x_plant(self) -> np.ndarray:
        """Plant block of the estimate, (n,) - ``x(k|k)`` after ``correct``, ``x(k|k-1)`` before."""
        return self.kf.x[: self.model.n_plant, 0].copy()

    @property
    def P(self) -> np.ndarray:
        return self.kf.P

    # ------------------------------------------------------------------ one sample
    def correct(self, z, sigma_m=None) -> CorrectionResult:
        """Measurement update with gating; ``z`` None (or all NaN) = missed frame.

        Parameters
        ----------
        z : float, (p,) array or None
            Outputs in the model's coordinates: ball position from the beam centre (m; the
            sensor's ``position_m`` minus ``pivot_from_left_m``), then the beam angle (rad) when
            p = 2. NaN components are missing (e.g. the encoder read but the ball not found).
        sigma_m : float or (p,) array, optional
            This frame's one-sigma uncertainties; R = diag(sigma^2) for this update only.
        """
        self.last_loglik = 0.0
        if z is None:
            return CorrectionResult(used=False, reason="missing")
        z = np.atleast_1d(np.asarray(z, float)).reshape(-1)
        if z.shape[0] != self.p:
            raise ValueError(f"expected {self.p} measurement components, got {z.shape[0]}")
        if self.fixed_gain is None and self.p <= 2 and self.kf._alpha_sq == 1.0:
            kern = plant_kernels()
            if kern is not None:
                return self._correct_compiled(kern, z, sigma_m)
        ok = np.isfinite(z)
        if not np.any(ok):
            return CorrectionResult(used=False, reason="missing")
        sig = self.sigma.copy()
        if sigma_m is not None:
            s_in = np.broadcast_to(np.asarray(sigma_m, float), (self.p,))
            good = np.isfinite(s_in) & (s_in > 0)
            sig[good] = s_in[good]
        # With a fixed gain, kf.P is still the true error covariance of that observer
        # (propagated below), so the gate stays right after missed frames.
        y_all, S_all = innovation(self.kf.x, self.kf.P, np.where(ok, z, 0.0), self.kf.H,
                                  np.diag(sig ** 2))
        nis_all = y_all[:, 0] ** 2 / np.diag(S_all)
        use = ok.copy()
        reason = "ok"
        gate1 = self._gates.get(1)
        recovering = self._open_gate > 0
        if recovering:
            self._open_gate -= 1
        if gate1 is not None:
            # One chi-square(1) gate per component: the camera and the encoder fail
            # independently, so an outlier in the position must not discard the angle.
            for j in np.nonzero(ok)[0]:
                if nis_all[j] <= gate1:
                    continue
                if j != 0:
                    use[j] = False                 # an encoder glitch: drop that reading only
                    continue
                if recovering:
                    continue
                y_pos = float(y_all[0, 0])
                last = self._last_gated_y
                agrees = (self._rejections >= self.max_rejections and last is not None
                          and np.sign(y_pos) == np.sign(last)
                          and abs(y_pos - last) <= self.reacquire_tolerance_m
                          + 3.0 * float(np.sqrt(S_all[0, 0])))
                if agrees:
                    reason = "reacquired"
                    self._open_gate = self.recovery_samples
                else:
                    use[0] = False
                    self._rejections += 1
                    self._last_gated_y = y_pos
        if ok[0] and use[0]:
            self._rejections = 0
            self._last_gated_y = None
        if not np.any(use):
            return CorrectionResult(used=False, reason="gated", nis=float(np.sum(nis_all[ok])),
                                    innovation_m=float(y_all[0, 0]))
        if ok[0] and not use[0]:
            reason = "gated"                       # position gated, the angle still used
        H = self.kf.H[use]
        R = np.diag(sig[use] ** 2)
        zc = z[use].reshape(-1, 1)
        y = y_all[use]
        nis = float(np.sum(nis_all[use]))
        if self.fixed_gain is not None:
            Mu = self.fixed_gain[:, use]
            self.kf.x = self.kf.x + Mu @ y
            I_MH = np.eye(self.kf.P.shape[0]) - Mu @ H
            self.kf.P = I_MH @ self.kf.P @ I_MH.T + Mu @ R @ Mu.T
        elif use.all():
            # (with the loop's kernels the filters this code serves take _correct_compiled)
            self.kf.update(z.reshape(-1, 1), R=R)
        else:
            self.kf.x, self.kf.P, _, _, _ = update(self.kf.x, self.kf.P, zc, H, R)
        return CorrectionResult(used=True, reason=reason, nis=nis,
                                innovation_m=float(y_all[0, 0]))

    def _lone(self) -> LoneFilter:
        """This filter on the stacked kernels (``control_loop.filter_stack.LoneFilter``), built
        again when its model has been replaced."""
        lone = self._lone_filter
        if lone is None or not lone.fits(self):
            lone = self._lone_filter = LoneFilter(self)
        return lone

    def _correct_compiled(self, kern, z: np.ndarray, sigma_m) -> CorrectionResult:
        """:meth:`correct` by one compiled call (``control_loop.filter_kernels.stack_correct``
        for this filter alone: the same logic, filterpy's update to rounding); also sets
        :attr:`last_loglik`."""
        p = self.p
        if sigma_m is None:
            s_in = self._no_sigma
        else:
            s_in = np.asarray(sigma_m, float)
            if s_in.shape != (p,) or not (s_in.flags.c_contiguous and s_in.flags.writeable):
                s_in = np.array(np.broadcast_to(s_in, (p,)))
        if not (z.flags.c_contiguous and z.flags.writeable):
            z = np.array(z)
        code, used, nis, y0 = self._lone().correct(kern, self, z, s_in)
        return CorrectionResult(bool(used), _REASONS[code], nis, y0)

    def predict(self, u: float) -> None:
        """Time update with the force actually applied over the coming sample (newtons)."""
        if self.fixed_gain is not None:
            self.kf.x = self.kf.F @ self.kf.x + self.kf.B * float(u)
            self.kf.P = self.kf.F @ self.kf.P @ self.kf.F.T + self.kf.Q
        else:
            kern = plant_kernels() if self.kf._alpha_sq == 1.0 else None
            if kern is not None:      # filterpy's predict, compiled
                self._lone().predict(kern, self, float(u))
            else:
                self.kf.predict(u=np.array([[float(u)]]))
