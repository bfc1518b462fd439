"""The default controller: LQG on the camera's two outputs, with the motor, the latency and the
bearing's friction in its model.

What this module is for: the design ``ballbeam demo`` runs by default (``camera-lqg``). Not in
the paper; it uses what the camera gives and the paper's two controllers leave unused:

* **Two outputs.** The camera measures the beam angle in every frame (0.13 mrad RMS, from the
  beam's edges), beside the ball's position (0.1 mm). With the angle measured, the plant seen
  by the filter, ``u -> [x', alpha]``, has no transmission zero outside the unit circle (the
  +19 rad/s zero of ``u -> x'`` alone does not block the angle), and the filter sees the beam
  stick in its bearing instead of guessing it from the ball.
* **The real timing.** The frames are ``CameraTiming.latency_s`` late (27 ms, 0.54 sample):
  the filter runs on the latency-augmented model (``kalman.augment_latency``, fractional).
* **The motor.** Its lag (``control_loop.motor``) is a state of the design model, and the LQR
  is designed on the command's increment (the previous command is a state): the loop rolls off
  above its crossover and the force does not chatter.
* **Friction handled twice over.** The filter carries a sixth state ``d``, a force at the belt
  the model does not explain (random walk), cancelled by the control (``u -= d``): integral
  action at the plant input, seen through the measured angle. It is kept slow, for the
  margins; the fast part is a Coulomb compensation from the rate the loop is about to give the
  beam, its level learnt online from ``d`` (``control_loop.friction_comp``): it breaks a stuck
  beam loose in the sample the loop asks it to move, and stays off on a rig without dry
  friction. An integrator on the position (against a reference model of the nominal loop, so
  the steps do not wind it up) removes what is left (the camera's angle bias, rolling
  resistance); a first-order filter on the reference shapes the steps.

The design model is the linearisation of the derived Lagrange model (``linearize(PAPER)``),
not eq. 35 as printed: eq. 35's ``A[1,0] = -0.0342`` is ten times smaller than the physics
gives, and a filter that trusts a measured angle turns that misfit into an offset. The numbers
the defaults reach (and the search behind them) are in :class:`CameraLqgDesign`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from control_loop.compiled import plant_kernels
from control_loop.controllers import (ControllerOutput, DesignModel, ObserverController,
                                      lqr_gain, saturate)
from control_loop.friction_comp import CoulombCompensator, FrictionCompensation
from control_loop.kalman import BallKalman
from control_loop.latency_id import LatencyBank, LatencyIdentification
from control_loop.linearize import discretize, linearize
from control_loop.motor import BW500_MOTOR, MotorParams, with_motor
from control_loop.params import PAPER, PlantParams
from control_loop.sensors import NOISE

__all__ = ["CameraLqgDesign", "LATE_LATENCY_DESIGN", "CameraModel", "camera_model",
           "incremental_model", "camera_lqg_gains", "estimator_noise", "GainSet",
           "IncrementalController", "build_camera_lqg"]


@dataclass(frozen=True)
class CameraLqgDesign:
    """Weights and noise levels of the default controller.

    Attributes
    ----------
    Q_diag : tuple of 5 float
        LQR weights on ``[x', x'dot, alpha, alphadot, F]`` (1/m^2, s^2/m^2, 1/rad^2,
        s^2/rad^2, 1/N^2).
    command_weight : float
        LQR weight on the force command itself, 1/N^2.
    R_lqr : float
        LQR weight on the command's change per sample, 1/N^2: the LQR is designed on the
        model with the previous command as a state and its increment as the input, so the
        loop rolls off one order faster above its crossover and the force does not chatter.
        The knob of the trade-off between the dry-friction limit cycle and the margins
        (see below).
    integral_weight : float
        LQR weight on the integral of the position error, 1/(m s)^2.
    motor : MotorParams
        The motor the model includes (the simulated rig's).
    position_sigma_m, angle_sigma_rad : float
        Nominal camera noise (the runtime uses each frame's own sigmas).
    force_noise_N : float
        Process noise on the force command, ``q^2 B B^T`` with ``q`` this (N). Small: larger
        values let the filter explain the stuck beam by white noise instead of by ``d``.
    disturbance_sigma_N : float
        Random-walk step of the input disturbance ``d`` per sample, N: what the friction
        compensation misses (its learning reads ``d``). Faster walks (0.3-1 N) cancel the
        friction by feedback alone, but that fast loop through the late camera frames costs
        the delay margin (0.4 samples at 1 N against 1.0 at 0.1 N).
    ball_velocity_sigma_mps : float
        Process noise on the ball's velocity per sample, m/s: pushes and rolling resistance
        act on the ball directly; without it a filter that trusts the measured angle refuses a
        push as an outlier.
    disturbance_gain : float
        Gain of the cancellation ``u -= disturbance_gain * d_hat`` (1: cancel it).
    friction : FrictionCompensation or None
        Coulomb compensation from the intended beam rate, its level learnt online
        (``control_loop.friction_comp``); None: none.
    reference_filter_s : float
        Time constant of a first-order lag on the reference (0: none): shapes the steps
        without touching the feedback (two degrees of freedom): full-step overshoot 6% -> 0.5%
        for 0.1 s more settling.
    dither_N, dither_period_samples : float, int
        A dither on the force (0: none; tried: through the motor it costs chatter before it
        frees the bearing).

    How the defaults were chosen (scripted searches over these weights, ideal sensor with the
    camera's noise and timing, dry friction, then the camera in the loop; figures from
    ``ballbeam design --loop`` and ``python benchmarks/bench_controllers.py --camera``):
    meet the dry-friction goals with the camera (limit cycle <= 5 mm, overshoot <= 10%,
    settling <= 4 s, chatter <= 0.5 N) and the no-friction goals (<= 3 s, <= 5%) with the
    largest disk margin at the plant input. Along ``R_lqr`` the trade-off is (single runs,
    camera, dry friction): R = 30: 3.0 mm, disk margin 0.45, delay margin 0.88 samples;
    R = 70 (used): 3.8-4.7 mm, 0.50, 1.02; R = 500: 5.7-6.2 mm, 0.56, 1.24; R = 3000:
    7.6-8.3 mm, 0.66 (0.22 with one extra sample), 1.6. No setting keeps the ball through the
    fault case (10% lost frames, 2% outliers, one unmodelled sample): see docs/PAPER.md.
    """

    Q_diag: tuple = (400.0, 100.0, 40.0, 0.5, 0.02)
    command_weight: float = 0.01
    R_lqr: float = 70.0
    integral_weight: float = 200.0
    motor: MotorParams = BW500_MOTOR
    position_sigma_m: float = NOISE.camera_position_sigma_m
    angle_sigma_rad: float = NOISE.camera_angle_sigma_rad
    force_noise_N: float = 0.03
    disturbance_sigma_N: float = 0.1
    ball_velocity_sigma_mps: float = 0.003
    disturbance_gain: float = 1.0
    friction: FrictionCompensation | None = FrictionCompensation()
    reference_filter_s: float = 0.3
    dither_N: float = 0.0
    dither_period_samples: int = 4
    identification: LatencyIdentification | None = LatencyIdentification()
    late: "CameraLqgDesign | None" = field(default_factory=lambda: LATE_LATENCY_DESIGN)
    late_from_extra_samples: float = 0.5

    def __post_init__(self) -> None:
        if not self.late_from_extra_samples > 0:
            raise ValueError(f"CameraLqgDesign.late_from_extra_samples must be > 0, got "
                             f"{self.late_from_extra_samples!r}")
        if self.late is not None and self.late.motor != self.motor:
            raise ValueError("CameraLqgDesign.late must model the same motor")

    def for_extra_latency(self, extra_samples: float) -> "CameraLqgDesign":
        """The weights for a camera ``extra_samples`` later than its own timing says: these,
        or ``late`` from ``late_from_extra_samples`` on."""
        if self.late is not None and extra_samples >= self.late_from_extra_samples - 1e-9:
            return self.late
        return self


#: The weights the default switches to when it has identified half a sample or more of camera
#: latency beyond the camera's own (``CameraLqgDesign.late``). Its own identification and
#: further design are unused. Chosen by a scripted random search around the default at 1.54
#: samples (the camera's 0.54 plus the fault case's one; ideal sensor at the camera's sigmas,
#: dry friction, 10% lost frames, 2% outliers, the latency known; seeds 100-103, not the
#: benchmark's 0-7): median + half the worst limit cycle, lost runs penalised, and a disk
#: margin at the plant input below 0.3 at that latency penalised. Against the default's
#: weights at that latency (the camera, seeds 0-3: median 17 mm, one run lost): the position weighted
#: more and the beam's angle and rate less, the disturbance walk slower (0.07 N against 0.1:
#: with the frames 77 ms late a fast disturbance state chases the friction's reversals after
#: they have passed), more process noise on the force (0.06 N) and the ball (7.4 mm/s), and a
#: sharper compensation (8 mrad/s). Its disk margin at 1.54 samples: 0.27 (the default's
#: weights there: 0.33).
LATE_LATENCY_DESIGN = CameraLqgDesign(
    Q_diag=(800.0, 170.0, 10.8, 0.036, 0.0128), R_lqr=58.0, integral_weight=245.0,
    disturbance_sigma_N=0.07, force_noise_N=0.061, ball_velocity_sigma_mps=0.0074,
    friction=FrictionCompensation(rate_radps=0.008), identification=None, late=None)


@dataclass(frozen=True)
class CameraModel:
    """The default's models, continuous and discrete (zero-order hold at Ts).

    Attributes
    ----------
    design : DesignModel
        The 5-state model ``[x', x'dot, alpha, alphadot, F]`` driven by the force command,
        output the ball position (for the LQR and the tracking gains).
    estimator : DesignModel
        The 6-state model with the input disturbance ``d`` appended (the belt sees ``F + d``),
        outputs ``[x', alpha]`` (for the filter).
    """

    design: DesignModel
    estimator: DesignModel


def camera_model(motor: MotorParams = BW500_MOTOR, plant: PlantParams = PAPER,
                 Ts_s: float | None = None) -> CameraModel:
    """Linearised Lagrange model + motor lag (+ input disturbance for the estimator)."""
    Ts = plant.Ts_s if Ts_s is None else float(Ts_s)
    A, B = linearize(plant)
    A5, B5 = with_motor(A, B, motor)
    A6 = np.zeros((6, 6))
    A6[:5, :5] = A5
    A6[:4, 5:] = B                                   # d acts where F does
    B6 = np.vstack([B5, [[0.0]]])
    Ad5, Bd5 = discretize(A5, B5, Ts)
    Ad6, Bd6 = discretize(A6, B6, Ts)
    C5 = np.eye(1, 5)
    C6 = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]])
    return CameraModel(design=DesignModel(Ad5, Bd5, C5, Ts, A5, B5),
                       estimator=DesignModel(Ad6, Bd6, C6, Ts, A6, B6))


def incremental_model(model: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """The LQR's model: state ``[x (5), v(k-1), xi]``, input the increment ``dv`` of the
    command ``v(k) = v(k-1) + dv(k)`` that drives the design model; ``xi`` integrates the
    position (``xi(k+1) = xi(k) + Ts x'(k)``)."""
    m = model.design
    n = m.A.shape[0]
    Aa = np.zeros((n + 2, n + 2))
    Aa[:n, :n] = m.A
    Aa[:n, n:n + 1] = m.B
    Aa[n, n] = 1.0
    Aa[n + 1, :n] = m.Ts_s * m.C[0]
    Aa[n + 1, n + 1] = 1.0
    Ba = np.zeros((n + 2, 1))
    Ba[:n] = m.B
    Ba[n, 0] = 1.0
    return Aa, Ba


def camera_lqg_gains(model: CameraModel, d: CameraLqgDesign) -> tuple[np.ndarray, float, float]:
    """``(Kx (1, 5), Kv, Ki)``: the LQR on :func:`incremental_model`,
    ``dv = -Kx x - Kv v(k-1) - Ki xi``."""
    Aa, Ba = incremental_model(model)
    Q = np.diag(list(d.Q_diag) + [d.command_weight, d.integral_weight])
    Ka = lqr_gain(Aa, Ba, Q, d.R_lqr)
    n = model.design.A.shape[0]
    return Ka[:, :n], float(Ka[0, n]), float(Ka[0, n + 1])


def estimator_noise(model: CameraModel, d: CameraLqgDesign) -> np.ndarray:
    """The filter's process noise ``Q`` (6, 6): force command, disturbance walk, ball velocity."""
    Bd = model.estimator.B
    Q = d.force_noise_N ** 2 * (Bd @ Bd.T)
    Q[5, 5] += d.disturbance_sigma_N ** 2
    Q[1, 1] += d.ball_velocity_sigma_mps ** 2
    return 0.5 * (Q + Q.T)


@dataclass(frozen=True)
class GainSet:
    """The feedback of one design: ``(Kx (1, 5), Kv, Ki)`` of :func:`camera_lqg_gains` and its
    friction compensation's parameters (None: none)."""

    Kx: np.ndarray
    Kv: float
    Ki: float
    friction: FrictionCompensation | None


def gain_set(model: "CameraModel", d: CameraLqgDesign) -> GainSet:
    Kx, Kv, Ki = camera_lqg_gains(model, d)
    return GainSet(Kx=Kx, Kv=Kv, Ki=Ki, friction=d.friction)


class IncrementalController(ObserverController):
    """State feedback on the increment of the command, with the input disturbance cancelled
    and the bearing's Coulomb friction compensated.

    Per sample (``v`` the LQR's command, ``d_hat`` the estimated input disturbance, ``r`` the
    reference after the reference filter)::

        dv   = -Kx (x_hat - Nx r) - Kv (v(k-1) - Nu r) - Ki xi
        v(k) = v(k-1) + dv,     u(k) = v(k) - d_hat + c(x_hat, v(k)) (+ dither)

    ``c`` is the friction compensation (``control_loop.friction_comp``). ``xi`` integrates the
    position estimate's departure from a reference model (the design model under the same
    law), so the steps do not wind it up. After saturation ``v(k)`` is set back to what the
    applied force implies (anti-windup of the command's own integrator). The estimator is
    told ``u - c``: the compensation cancels friction, the model is told the rest.
    """

    incremental = True

    def __init__(self, name: str, Kx: np.ndarray, Kv: float, Ki: float, estimator: BallKalman,
                 model: DesignModel, friction: FrictionCompensation | None = None,
                 reference_filter_s: float = 0.0, schedule: tuple | None = None,
                 **kwargs) -> None:
        super().__init__(name, Kx, estimator, model.A, model.B, model.C,
                         tracking="prefilter+integral", Ki=Ki, Ts=model.Ts_s, **kwargs)
        self.Kv = float(Kv)
        # the beam's angular acceleration: row 3 of the continuous model, F as state 4
        accel = np.asarray(model.A_c, float)[3, :5]
        self.friction = None if friction is None else CoulombCompensator(friction, accel, self.Ts)
        # one GainSet per filter of a latency bank: the feedback follows the filter in use
        self.schedule = None if schedule is None else tuple(schedule)
        if self.schedule is not None:
            n_f = len(getattr(estimator, "filters", ()))
            if n_f != len(self.schedule):
                raise ValueError(f"a schedule of {len(self.schedule)} gain sets for an estimator "
                                 f"of {n_f} filters")
            if any((g.friction is None) != (friction is None) for g in self.schedule):
                raise ValueError("every design of a schedule compensates the friction, or none")
        self._in_use = getattr(estimator, "active", None)
        if not reference_filter_s >= 0:
            raise ValueError(f"reference_filter_s must be >= 0, got {reference_filter_s!r}")
        self.reference_filter_s = float(reference_filter_s)
        self._r_pole = float(np.exp(-self.Ts / reference_filter_s)) if reference_filter_s > 0 else 0.0
        self._r = None
        self.v = 0.0
        self.v_ref = 0.0
        # the compiled law's operands (control_loop.controller_kernels)
        self._A_c = np.ascontiguousarray(self._A)
        self._B_row = np.ascontiguousarray(self._B[:, 0])
        self._C_row = np.ascontiguousarray(self.C[0])
        self._no_fr = np.zeros(8)

    def reset_integrator(self) -> None:
        super().reset_integrator()
        self.v = 0.0
        self.v_ref = 0.0
        self._r = None
        if self.friction is not None:
            self.friction.reset()

    def _follow_schedule(self) -> None:
        """Take the gains of the bank's filter in use, if it changed."""
        active = getattr(self.estimator, "active", None)
        if self.schedule is None or active == self._in_use:
            return
        g = self.schedule[active]
        self.K = np.atleast_2d(np.asarray(g.Kx, float))
        self.Kv = float(g.Kv)
        self.Ki = float(g.Ki)
        if self.friction is not None:
            self.friction.retune(g.friction, self.Ts)
        self._in_use = active

    def use_latency(self, latency_samples: float) -> None:
        """The loop as it runs once the bank has identified ``latency_samples`` (its nearest
        candidate): filter and gains (for the margins after identification)."""
        if not hasattr(self.estimator, "use"):
            raise ValueError(f"{self.name}: its estimator identifies no latency")
        self.estimator.use(latency_samples)
        self._follow_schedule()

    def step(self, z, sigma_m, r_m: float) -> ControllerOutput:
        """One sample: ``z = [position (m), camera angle (rad)]`` (NaN = missing), force out."""
        est = self.estimator
        if self._r_pole:
            # the filter starts at the beam centre, where the run starts at rest
            self._r = 0.0 if self._r is None else self._r
            self._r = self._r_pole * self._r + (1.0 - self._r_pole) * r_m
            r_m = self._r
        corr = est.correct(z, sigma_m)
        self._follow_schedule()
        kern = plant_kernels()
        if kern is not None and self.K.shape[0] == 1:
            return self._law_compiled(kern, est, corr, r_m)
        x_all = est.x_plant
        n = self.K.shape[1]
        x_used = x_all[:n]
        dv = (-(self.K @ (x_used - self.Nx * r_m)).item() - self.Kv * (self.v - self.Nu * r_m)
              - self.Ki * self.xi)
        v = self.v + dv
        m = len(self.extra_gain)
        extra = -float(self.extra_gain @ x_all[n:n + m]) if m else 0.0
        comp = 0.0
        if self.friction is not None:
            if m:
                self.friction.learn(float(x_all[3]), float(x_all[n]))
            comp = self.friction.force(x_all, v)
        extra += comp
        if self.dither_N:
            extra += self.dither_N * float(np.sin(2.0 * np.pi * self._k / self.dither_period_samples))
        self._k += 1
        u = v + extra
        u_sat = saturate(u, self.u_limit_N)
        # reference model of the nominal loop (no integrator, no disturbance)
        dv_ref = (-(self.K @ (self.x_ref - self.Nx * r_m)).item()
                  - self.Kv * (self.v_ref - self.Nu * r_m))
        self.v_ref += dv_ref
        e = (self.C @ (x_used - self.x_ref)).item()
        self.x_ref = self._A @ self.x_ref + self._B[:, 0] * self.v_ref
        pushing = (u != u_sat) and np.sign(-self.Ki * e) == np.sign(u - u_sat)
        if not pushing:
            self.xi += self.Ts * e
        self.v = u_sat - extra                 # the command the applied force implies
        est.predict(u_sat - comp)
        return ControllerOutput(u_N=u_sat, u_unsat_N=u, x_hat=x_used, correction=corr)

    def _law_compiled(self, kern, est, corr, r_m: float) -> ControllerOutput:
        """The rest of :meth:`step` by one compiled call (``controller_kernels.incremental_law``:
        the same operations, numpy's BLAS products)."""
        fc = self.friction
        dither_on = bool(self.dither_N)
        dither = (self.dither_N * float(np.sin(2.0 * np.pi * self._k / self.dither_period_samples))
                  if dither_on else 0.0)
        self._k += 1
        limit = self.u_limit_N
        K = self.K[0]
        if not K.flags.c_contiguous:
            K = K.copy()
        u_sat, u, comp, extra, self.xi, self.v_ref, level, x_used = kern.ctl.incremental_law(
            est.kf.x, K, self.Nx, self.Nu, self.Kv, self.Ki, self.xi, self.v, self.v_ref,
            self.x_ref, self._A_c, self._B_row, self._C_row, self.extra_gain, float(r_m),
            fc is not None,
            fc.level_N if fc is not None else 0.0, fc.packed if fc is not None else self._no_fr,
            fc.accel_row if fc is not None else self._no_fr, dither_on, dither,
            math.inf if limit is None else float(limit), self.Ts)
        if fc is not None:
            fc.level_N = level
        self.v = u_sat - extra                 # the command the applied force implies
        est.predict(u_sat - comp)
        return ControllerOutput(u_sat, u, x_used, corr)


def build_camera_lqg(d: CameraLqgDesign | None = None, latency_samples: float = 0.0,
                     u_limit_N: float | None = PAPER.u_max_N,
                     gate_probability: float | None = 0.999, name: str = "camera-lqg"
                     ) -> IncrementalController:
    """The default controller, its filter told ``latency_samples`` of camera latency.

    With ``d.identification`` (the default) the filter is a :class:`LatencyBank` around that
    latency, and the feedback follows the filter in use: ``d`` at the nominal latency,
    ``d.for_extra_latency(extra)`` at the others (``LATE_LATENCY_DESIGN`` from half a sample
    on); each candidate's filter has its design's noise.
    """
    d = CameraLqgDesign() if d is None else d
    model = camera_model(d.motor)
    em = model.estimator
    L0 = float(latency_samples)

    def make_filter(L: float, dd: CameraLqgDesign = d) -> BallKalman:
        return BallKalman(em.A, em.B, em.C, estimator_noise(model, dd),
                          (d.position_sigma_m, d.angle_sigma_rad), latency_samples=L,
                          gate_probability=gate_probability, partial_step=em.partial_step(L))

    def control_filter(L: float) -> BallKalman | None:
        dd = d.for_extra_latency(L - L0)
        return None if dd is d else make_filter(L, dd)

    g = gain_set(model, d)
    schedule = None
    if d.identification is None:
        est = make_filter(L0)
    else:
        # the candidates scored with one noise model (this design's): the scores compare
        # latencies; the controller reads its design's filter at the identified one
        est = LatencyBank(make_filter, L0, d.identification, model.design.Ts_s,
                          control_filter=control_filter)
        schedule = [gain_set(model, d.for_extra_latency(L - L0)) for L in est.latencies_samples]
    return IncrementalController(name, g.Kx, g.Kv, g.Ki, est, model.design, u_limit_N=u_limit_N,
                                 outputs=("position", "camera_angle"),
                                 extra_gain=[d.disturbance_gain], friction=d.friction,
                                 reference_filter_s=d.reference_filter_s, dither_N=d.dither_N,
                                 dither_period_samples=d.dither_period_samples,
                                 schedule=schedule)
