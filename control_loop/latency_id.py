"""The camera's true latency identified online: a bank of filters, one per candidate latency.

What this module is for: the delay from a frame's exposure to its use that a real rig has and
its user does not know (the frames' time stamps give the camera's own timing; the grabber's
buffering, the USB stack, the PC's scheduling add to it unseen). A filter told too little
latency turns the loop's phase margin at crossover into an unmodelled lag: the default
controller keeps the ball with at most one extra sample (delay margin 1.03 samples,
``ballbeam design --loop``) and loses it with one sample more in ~4 s.

How: the same filter (model, noise, gate) runs once per candidate latency, all fed the same
frames and the same force; each filter's innovations are scored by their Gaussian
log-likelihood, forgotten over a window, and the controller uses the filter whose score leads
the one in use by a margin (a multiple-model identifier with hysteresis). A filter with the
wrong latency sees the ball where its model put it one delay too early or too late: while the
ball moves at 0.1 m/s, 50 ms of delay is 5 mm against the camera's 0.1 mm, so a step of the
reference identifies the latency within a few samples. While the ball rests nothing tells the
candidates apart, and nothing needs to: an unmodelled delay that matters makes the loop
oscillate, and the oscillation is the excitation. An outlier (a gross error every filter
gates) would score every candidate by its own luck: each component's score is capped at the
gate.

What it is not for: the latency the camera's timing gives (``control_loop.timing``: the
nominal candidate) or the filter itself (``control_loop.kalman``). The class here has the
estimator's interface (``correct``, ``predict``, ``x_plant``, ``model``, ``p``), so any
controller of this package runs on it unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control_loop.compiled import plant_kernels
from control_loop.filter_stack import FilterStack, stackable
from control_loop.kalman import _REASONS, BallKalman, CorrectionResult, innovation

__all__ = ["LatencyIdentification", "LatencyEstimate", "LatencyBank"]


@dataclass(frozen=True)
class LatencyIdentification:
    """Parameters of :class:`LatencyBank`.

    Attributes
    ----------
    extra_samples : tuple of float
        Candidate latencies as offsets from the nominal one, samples; 0 (the nominal filter,
        in use at the start) must be among them. None below 0: the nominal latency is what the
        frames' own timing gives (exposure, readout, processing), and what a rig adds to it
        (buffering, transfer, scheduling) is delay, never less. Half a sample apart: the
        default loop keeps its ball with up to 1.03 samples unmodelled, and half a sample
        apart the nearest candidate is at most a quarter of a sample off. Up to 2 samples
        (100 ms more than the camera's 27 ms).
    window_s : float
        Time constant of the scores' forgetting, s: 20 s, four of the square wave's level
        changes' worth of evidence. While the loop is quiet the candidates' scores hardly
        differ, and a long window keeps what the last transient told; a shorter one (5 s)
        lets the lead of the true latency over its neighbour half a sample away (1-1.6 nats
        per second of a settled loop) saturate below the switching margin.
    switch_nats : float
        The lead (log-likelihood, nats) a candidate needs over the filter in use to take over:
        10 (a likelihood ratio of 22 000). In nominal runs (ideal sensor, dry friction, 4
        seeds, 40 s) no other candidate led the nominal one by more than 1.2 nats.
    cap_nis : float
        Cap of one component's normalised innovation squared in a score, 16 (4 sigma): an
        outlier that every filter gates then costs them all about the same.
    """

    extra_samples: tuple = (0.0, 0.5, 1.0, 1.5, 2.0)
    window_s: float = 20.0
    switch_nats: float = 10.0
    cap_nis: float = 16.0

    def __post_init__(self) -> None:
        extra = tuple(float(v) for v in self.extra_samples)
        if 0.0 not in extra or min(extra) < 0 or not all(math.isfinite(v) for v in extra):
            raise ValueError(f"LatencyIdentification.extra_samples must be finite, >= 0 and "
                             f"contain 0, got {self.extra_samples!r}")
        for name in ("window_s", "switch_nats", "cap_nis"):
            if not getattr(self, name) > 0:
                raise ValueError(f"LatencyIdentification.{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class LatencyEstimate:
    """What a bank identified over a run.

    Attributes
    ----------
    nominal_samples : float
        The latency it started from (the camera's timing), samples.
    latency_samples : float
        The latency of the filter in use at the end, samples.
    first_switch_s : float
        When it first left the nominal filter, s from the run's start (NaN: never).
    settled_s : float
        When it switched to the filter in use at the end, s (NaN: never switched).
    switches : tuple of (float, float)
        ``(t_s, latency_samples)`` of every switch.
    Ts_s : float
    """

    nominal_samples: float
    latency_samples: float
    first_switch_s: float
    settled_s: float
    switches: tuple
    Ts_s: float

    @property
    def extra_samples(self) -> float:
        """Identified latency beyond the nominal one, samples (rounded to 1e-9)."""
        return round(self.latency_samples - self.nominal_samples, 9)

    def describe(self) -> str:
        """One line for a report."""
        ms = 1e3 * self.Ts_s
        if not self.switches:
            return (f"camera latency: the nominal {self.nominal_samples * ms:.0f} ms "
                    f"({self.nominal_samples:.2f} samples) kept; no other candidate led")
        return (f"camera latency identified: {self.latency_samples * ms:.0f} ms "
                f"({self.latency_samples:.2f} samples, {self.extra_samples:+.2f} beyond the "
                f"camera's own {self.nominal_samples * ms:.0f} ms), first change at "
                f"{self.first_switch_s:.2f} s, the final one at {self.settled_s:.2f} s "
                f"({len(self.switches)} switch{'es' if len(self.switches) != 1 else ''})")


class LatencyBank:
    """Filters at several latencies; the controller reads the one the frames favour.

    The candidates are scored with one filter design (only the latency differs: a score then
    compares latencies, not noise models). The filter the controller reads can be another
    design's at the identified latency (``control_filter``): it takes over the identifying
    filter's estimate and covariance when that candidate takes the lead, and runs beside the
    bank from then on.

    Parameters
    ----------
    make_filter : callable
        ``make_filter(latency_samples) -> BallKalman``: the identifying filter at a latency.
    nominal_latency_samples : float
        The latency the camera's timing gives (the filter in use at the start).
    params : LatencyIdentification
    Ts_s : float
        Sample time.
    control_filter : callable, optional
        ``control_filter(latency_samples) -> BallKalman or None``: the filter the controller
        reads at that latency (None: the identifying one). Same state layout (the same model
        at the same latency).
    """

    def __init__(self, make_filter, nominal_latency_samples: float,
                 params: LatencyIdentification = LatencyIdentification(), Ts_s: float = 0.05,
                 control_filter=None) -> None:
        self.params = params
        self.Ts_s = float(Ts_s)
        L0 = float(nominal_latency_samples)
        if not (math.isfinite(L0) and L0 >= 0):
            raise ValueError(f"nominal latency must be finite and >= 0 samples, got {L0!r}")
        self.nominal_latency_samples = L0
        # L0 + 0.0 is L0 itself: the nominal filter is the one the loop would run without a bank
        cands = [L0 + e for e in sorted({float(e) for e in params.extra_samples})]
        self.latencies_samples = np.array(cands)
        self.filters = [make_filter(L) for L in cands]
        ps = {f.p for f in self.filters}
        if len(ps) != 1:
            raise ValueError(f"the bank's filters take different numbers of outputs: {sorted(ps)}")
        self._control_filter = control_filter
        self.nominal_index = cands.index(L0)
        self.active = self.nominal_index
        self._control = self._hand_over(self.active)
        self.scores = np.zeros(len(cands))
        self._forget = math.exp(-self.Ts_s / params.window_s)
        self._k = 0
        #: (sample, index) of every switch of the filter in use
        self.switches: list[tuple[int, int]] = []
        self.p = self.filters[0].p
        self.sigma = self.filters[0].sigma
        # the filters' own compiled corrections score them (the score's R is each filter's
        # nominal sigma, so the same as the bank's only when they all share it)
        self._scored_by_filters = all(
            f.fixed_gain is None and np.array_equal(f.sigma, self.sigma) for f in self.filters)
        for f in self.filters:
            f.cap_nis = params.cap_nis
        # with the loop's kernels the filters run stacked: one compiled call per sample for
        # all their corrections and the scores, one for their predictions (filter_stack)
        self._stackable = self._scored_by_filters and all(stackable(f) for f in self.filters)
        self._stack: FilterStack | None = None
        self._stack_control: BallKalman | None = None   # the control filter when stacked
        self._no_z = np.full(self.p, np.nan)

    def _hand_over(self, index: int, prior: tuple | None = None) -> BallKalman | None:
        """The control filter for candidate ``index``, started from its identifying filter's
        estimate (``prior``: its ``(x, P)`` before this frame's correction, when it has been
        corrected already; None: that filter itself)."""
        if self._control_filter is None:
            return None
        f = self._control_filter(float(self.latencies_samples[index]))
        if f is None:
            return None
        src = self.filters[index]
        if f.kf.x.shape != src.kf.x.shape or f.p != src.p:
            raise ValueError("a control filter must have its identifying filter's state layout")
        x, P = (src.kf.x, src.kf.P) if prior is None else prior
        f.kf.x = x.copy()
        f.kf.P = P.copy()
        return f

    # the estimator interface ---------------------------------------------------------------
    @property
    def estimator(self) -> BallKalman:
        """The filter the controller reads."""
        return self.filters[self.active] if self._control is None else self._control

    @property
    def model(self):
        return self.estimator.model

    @property
    def fixed_gain(self):
        return self.estimator.fixed_gain

    @property
    def steady(self):
        return self.estimator.steady

    @property
    def kf(self):
        return self.estimator.kf

    @property
    def x(self) -> np.ndarray:
        return self.estimator.x

    @property
    def P(self) -> np.ndarray:
        return self.estimator.P

    @property
    def x_plant(self) -> np.ndarray:
        return self.estimator.x_plant

    @property
    def latency_samples(self) -> float:
        """The latency of the filter in use, samples."""
        return float(self.latencies_samples[self.active])

    def _switch(self, index: int, prior: tuple | None = None) -> None:
        self.active = index
        self._control = self._hand_over(index, prior)

    def use(self, latency_samples: float) -> None:
        """Put the candidate nearest ``latency_samples`` in use (an analysis of the loop after
        identification; the run itself switches on evidence only)."""
        self._switch(int(np.argmin(np.abs(self.latencies_samples - float(latency_samples)))))

    def correct(self, z, sigma_m=None) -> CorrectionResult:
        """Score every filter on this frame (before its update), switch if one leads by
        ``switch_nats``, correct them all; returns the correction of the filter in use.

        With the loop's kernels in force the filters run stacked: one compiled call corrects
        them all and scores them (:meth:`_correct_stacked`); filters the stack cannot take
        (``filter_stack.stackable``) are corrected one by one, each filter's compiled
        correction also returning its prior's score. Either way the candidate taking over
        hands its prior on, as the reference order does."""
        kern = plant_kernels() if self._scored_by_filters else None
        if kern is not None and self._stackable:
            return self._correct_stacked(kern, z, sigma_m)
        if kern is not None:
            priors = [(f.kf.x, f.kf.P) for f in self.filters]
            results = [f.correct(z, sigma_m) for f in self.filters]
            ll = np.array([f.last_loglik for f in self.filters])
        else:
            priors, results, ll = None, None, self._loglik(z, sigma_m)
        self.scores = self._forget * self.scores + ll
        best = int(np.argmax(self.scores))
        if best != self.active and self.scores[best] - self.scores[self.active] > self.params.switch_nats:
            self._switch(best, None if priors is None else priors[best])
            self.switches.append((self._k, best))
        self._k += 1
        if results is None:
            results = [f.correct(z, sigma_m) for f in self.filters]
        if self._control is not None:
            return self._control.correct(z, sigma_m)
        return results[self.active]

    def _correct_stacked(self, kern, z, sigma_m) -> CorrectionResult:
        """:meth:`correct` by one compiled call for all the filters
        (``filter_kernels.stack_correct``: each filter's compiled correction and the scores,
        the same arithmetic); the filters are stacked afresh when one has been replaced."""
        stack = self._stack
        if stack is None or self._stack_control is not self._control or not stack.current():
            stack = self._restack()
        p = self.p
        if z is None:
            zz = self._no_z
        else:
            # (the kernel's signature takes writeable C-contiguous (p,) arrays: others copied)
            zz = np.asarray(z, float)
            if zz.shape != (p,) or not (zz.flags.c_contiguous and zz.flags.writeable):
                zz = np.array(np.atleast_1d(zz).reshape(-1))
                if zz.shape[0] != p:
                    raise ValueError(f"expected {p} measurement components, got {zz.shape[0]}")
        if sigma_m is None:
            s_in = self._no_z
        else:
            s_in = np.asarray(sigma_m, float)
            if s_in.shape != (p,) or not (s_in.flags.c_contiguous and s_in.flags.writeable):
                s_in = np.array(np.broadcast_to(s_in, (p,)))
        switch_to, code, used, nis, y0 = stack.correct(
            kern, zz, s_in, self.scores, self._forget, self.params.switch_nats, self.active)
        if switch_to >= 0:
            self._switch(switch_to, stack.prior(switch_to))
            self.switches.append((self._k, switch_to))
        self._k += 1
        if self._control is not None and not stack.holds(self._control):
            return self._control.correct(z, sigma_m)     # (one that took over just now)
        return CorrectionResult(used, _REASONS[code], nis, y0)

    def _restack(self) -> FilterStack:
        """The filters (and the control filter, when the stack can take it) stacked afresh
        from their current state."""
        filters = list(self.filters)
        c = self._control
        if c is not None and stackable(c) and c.p == self.p:
            filters.append(c)                             # (corrected, not scored)
        self._stack = FilterStack(filters, len(self.filters))
        self._stack_control = c
        return self._stack

    def predict(self, u: float) -> None:
        """Every filter's time update with the same force."""
        stack = self._stack
        kern = plant_kernels() if stack is not None else None
        c = self._control
        if kern is not None and stack.attached():
            stack.predict(kern, float(u))
            if c is not None and not stack.holds(c):
                c.predict(u)
        else:
            for f in self.filters:
                f.predict(u)
            if c is not None:
                c.predict(u)

    def estimate(self) -> LatencyEstimate:
        """What has been identified so far."""
        sw = tuple((k * self.Ts_s, float(self.latencies_samples[i])) for k, i in self.switches)
        return LatencyEstimate(nominal_samples=self.nominal_latency_samples,
                               latency_samples=self.latency_samples,
                               first_switch_s=sw[0][0] if sw else float("nan"),
                               settled_s=sw[-1][0] if sw else float("nan"),
                               switches=sw, Ts_s=self.Ts_s)

    # scoring ------------------------------------------------------------------------------
    def _loglik(self, z, sigma_m) -> np.ndarray:
        """Each filter's log-likelihood of this frame (components apart, each capped)."""
        out = np.zeros(len(self.filters))
        if z is None:
            return out
        z = np.atleast_1d(np.asarray(z, float)).reshape(-1)
        ok = np.isfinite(z)
        if not np.any(ok):
            return out
        sig = self.sigma.copy()
        if sigma_m is not None:
            s_in = np.broadcast_to(np.asarray(sigma_m, float), (self.p,))
            good = np.isfinite(s_in) & (s_in > 0)
            sig[good] = s_in[good]
        R = np.diag(sig ** 2)
        zz = np.where(ok, z, 0.0)
        cap = self.params.cap_nis
        for i, f in enumerate(self.filters):
            y, S = innovation(f.kf.x, f.kf.P, zz, f.kf.H, R)
            s = np.diag(S)[ok]
            nis = np.minimum(y[ok, 0] ** 2 / s, cap)
            out[i] = -0.5 * float(np.sum(nis + np.log(s)))
        return out
