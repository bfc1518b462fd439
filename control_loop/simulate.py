"""The sampled-data closed loop: nonlinear plant between samples, digital controller at Ts.

What this module is for: running one scenario - plant (``control_loop.lagrange.rhs``, integrated
by fixed-step RK4 under zero-order hold), the motor between the force command and the belt
(``control_loop.motor``, optional), actuator limit, friction (in the plant parameters), a
camera-like sensor (``control_loop.sensors``: ideal + noise; the camera is composed in
``ballbeam.camera_loop``) with its latency, an optional beam-angle encoder, faults (dropped
frames, outliers, unmodelled extra latency) and a controller from ``control_loop.controllers``
or ``control_loop.camera_lqg`` - and logging it. What it is not for: metrics
(``control_loop.metrics``) or figures (``control_loop.plotting``).

Timing inside one sample k (t_k = k Ts): the controller receives the frame whose mid-exposure
was at ``t_k - D``, ``D = sensor.latency_s + extra_latency_samples Ts`` (any fraction of a
sample: the plant is integrated up to the exposure instant, the frame rendered from that
state, the rest of the sample integrated after it; exposures before t = 0 see the plant at
rest in its initial state). It reads the encoder (if any) at t_k, computes u(k) and the force
command is held over [t_k, t_k + Ts): through the motor's lag if there is one. With no
latency and no motor this is the loop of the paper (frame at the sample instant, ideal force).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from control_loop.compiled import plant_kernels
from control_loop.lagrange import _accelerations
from control_loop.lagrange import rhs as lagrange_rhs
from control_loop.motor import MotorParams, force_rate
from control_loop.params import PAPER, PlantParams
from control_loop.references import Scenario
from control_loop.sensors import Observation, QuantisedEncoder, Sensor

__all__ = ["MeasurementFaults", "SimLog", "rk4_zoh", "rk4_zoh_motor", "simulate", "OUTPUTS"]

#: the measurements a controller can ask for (its ``outputs`` attribute), in this order
OUTPUTS = ("position", "camera_angle", "encoder")


@dataclass(frozen=True)
class MeasurementFaults:
    """Fault injection on the camera's stream.

    Attributes
    ----------
    drop_probability : float
        Probability that a frame is lost: the controller sees neither its position nor its
        beam angle.
    outlier_probability : float
        Probability that a delivered frame's position is replaced by a gross error.
    outlier_sigma_m : float
        Standard deviation of the gross error added to the true reading, m.
    extra_latency_samples : float
        Delay of every camera frame on top of the sensor's own latency, in samples (fractions
        allowed), which the estimator is not told about unless the controller was built with
        it: a robustness test. The encoder is read at the sample instant regardless.
    """

    drop_probability: float = 0.0
    outlier_probability: float = 0.0
    outlier_sigma_m: float = 0.1
    extra_latency_samples: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop_probability", "outlier_probability"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"MeasurementFaults.{name} must be in [0, 1], got {v!r}")
        if not (self.extra_latency_samples >= 0 and math.isfinite(self.extra_latency_samples)):
            raise ValueError(f"MeasurementFaults.extra_latency_samples must be finite and >= 0, "
                             f"got {self.extra_latency_samples!r}")
        if not self.outlier_sigma_m >= 0:
            raise ValueError(f"MeasurementFaults.outlier_sigma_m must be >= 0, got {self.outlier_sigma_m!r}")


@dataclass(frozen=True)
class SimLog:
    """Everything one run produced, sampled at the controller's instants.

    Attributes
    ----------
    t_s : (N,) array
    r_m : (N,) array
        Reference.
    state : (N, 4) array
        True plant state at the sample instants (before u(k) is applied).
    u_N : (N,) array
        Force command (saturated) held over [t_k, t_k + Ts).
    z_m : (N,) array
        Position the controller received (NaN = none).
    z_truth_m : (N,) array
        True x' at the instant the received frame shows (its mid-exposure).
    x_hat : (N, 4) array
        Estimate of the plant state used for the control.
    correction : (N,) array of str
        "ok", "missing", "gated", "reacquired".
    controller : str
    scenario : str
    Ts_s : float
    timings_s : dict
        Wall-clock seconds spent in each stage over the run ("sensor", "render", "detect",
        "control", "integrate", "total").
    hit_end_stop_s : float
        Time the ball first reached an end of the beam (NaN if never): the loop lost it.
    force_N : (N,) array
        Belt force at the sample instants: the motor's output (equal to ``u_N`` of the sample
        before with an ideal force source, whose force changes only at the samples).
    angle_m_rad : (N,) array
        Camera's beam angle the controller received (NaN = none, or not measured).
    angle_truth_rad : (N,) array
        True beam angle at the received frame's mid-exposure.
    encoder_rad : (N,) array
        Encoder reading at the sample instant (NaN without an encoder).
    latency_s : float
        Total delay of the camera's frames in this run (sensor's own + extra).
    """

    t_s: np.ndarray
    r_m: np.ndarray
    state: np.ndarray
    u_N: np.ndarray
    z_m: np.ndarray
    z_truth_m: np.ndarray
    x_hat: np.ndarray
    correction: np.ndarray
    controller: str
    scenario: str
    Ts_s: float
    timings_s: dict = field(default_factory=dict)
    hit_end_stop_s: float = float("nan")
    force_N: np.ndarray | None = None
    angle_m_rad: np.ndarray | None = None
    angle_truth_rad: np.ndarray | None = None
    encoder_rad: np.ndarray | None = None
    latency_s: float = 0.0

    @property
    def position_m(self) -> np.ndarray:
        """True ball position x' (m)."""
        return self.state[:, 0]

    @property
    def beam_angle_rad(self) -> np.ndarray:
        return self.state[:, 2]

    @property
    def belt_force_N(self) -> np.ndarray:
        """The force that acts on the beam at the samples (``force_N``, or ``u_N`` held)."""
        if self.force_N is not None:
            return self.force_N
        return np.concatenate([[0.0], self.u_N[:-1]])

    @property
    def realtime_factor(self) -> float:
        """Simulated time / wall-clock time of the loop."""
        total = self.timings_s.get("total", float("nan"))
        return float(len(self.t_s) * self.Ts_s / total) if total > 0 else float("nan")

    def columns(self) -> dict[str, np.ndarray]:
        """Named 1-D columns, for CSV."""
        n = len(self.t_s)
        nan = np.full(n, np.nan)
        return {
            "t_s": self.t_s, "reference_m": self.r_m,
            "position_m": self.state[:, 0], "velocity_mps": self.state[:, 1],
            "beam_angle_rad": self.state[:, 2], "beam_rate_radps": self.state[:, 3],
            "force_N": self.u_N, "belt_force_N": self.belt_force_N,
            "measured_m": self.z_m, "measured_truth_m": self.z_truth_m,
            "measured_angle_rad": nan if self.angle_m_rad is None else self.angle_m_rad,
            "measured_angle_truth_rad": nan if self.angle_truth_rad is None else self.angle_truth_rad,
            "encoder_rad": nan if self.encoder_rad is None else self.encoder_rad,
            "est_position_m": self.x_hat[:, 0], "est_velocity_mps": self.x_hat[:, 1],
            "est_beam_angle_rad": self.x_hat[:, 2], "est_beam_rate_radps": self.x_hat[:, 3],
            "correction": self.correction,
        }


def rk4_zoh(state: np.ndarray, u_N: float, params: PlantParams, Ts_s: float, substeps: int,
            rhs: Callable | None = None) -> np.ndarray:
    """Integrate ``rhs`` over ``Ts_s`` with u held constant: fixed-step RK4, ``substeps`` steps.

    Fixed steps because the controller samples at fixed instants anyway; 10 steps of 5 ms
    resolve the stiffest mode (dry-friction regularisation, ~100 1/s) with lambda h ~ 0.5.

    With the default ``rhs`` the step runs as one compiled call (``control_loop.plant_kernels``,
    the same arithmetic: the same state to the bit) unless ``use_plant_kernels("numpy")`` is in
    force.
    """
    if rhs is None:
        rhs = lagrange_rhs
    kern = plant_kernels() if rhs is lagrange_rhs else None
    if kern is not None:   # the same steps in one compiled call (control_loop.plant_kernels)
        x0, x1, x2, x3 = _floats4(state)
        return np.array(kern.rk4_zoh(x0, x1, x2, x3, float(u_N), _packed(params, kern), float(Ts_s), int(substeps)))
    h = Ts_s / substeps
    x = np.asarray(state, float)
    for _ in range(substeps):
        k1 = rhs(x, u_N, params)
        k2 = rhs(x + 0.5 * h * k1, u_N, params)
        k3 = rhs(x + 0.5 * h * k2, u_N, params)
        k4 = rhs(x + h * k3, u_N, params)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


_F64 = np.dtype(float)
_PACKED: dict = {}
#: the last ``(params, packed)``: a run asks for the same object twice a sample, and hashing a
#: frozen dataclass of 25 fields costs more than the rest of the call
_LAST_PACKED: list = [None, None]


def _packed(params: PlantParams, kern) -> np.ndarray:
    """``plant_kernels.pack(params)``, kept per parameter set (frozen, hashable)."""
    if params is _LAST_PACKED[0]:
        return _LAST_PACKED[1]
    hit = _PACKED.get(params)
    if hit is None:
        if len(_PACKED) > 64:
            _PACKED.clear()
        hit = _PACKED[params] = kern.pack(params)
    _LAST_PACKED[:] = [params, hit]
    return hit


def _floats4(state) -> list[float]:
    return np.asarray(state, dtype=float).ravel()[:4].tolist()


def _rhs_motor(s: list, u: float, p: PlantParams, motor: MotorParams) -> list:
    """Derivative of ``[x', x'dot, alpha, alphadot, F]`` (plain floats: this runs 10^5 times)."""
    xdd, add, _ = _accelerations(s[0], s[1], s[2], s[3], s[4], p)
    return [s[1], xdd, s[3], add, force_rate(s[4], u, motor)]


def rk4_zoh_motor(state, u_N: float, params: PlantParams, motor: MotorParams, T_s: float,
                  substeps: int) -> np.ndarray:
    """RK4 over ``T_s`` of plant + motor, state ``[x', x'dot, alpha, alphadot, F]`` (5,).

    ``u_N`` is the force command (already limited), held constant. Runs as one compiled call
    (``control_loop.plant_kernels.rk4_zoh_motor``, the same arithmetic) unless
    ``use_plant_kernels("numpy")`` is in force.
    """
    kern = plant_kernels()
    if kern is not None:   # the same steps in one compiled call (control_loop.plant_kernels)
        if type(state) is np.ndarray and state.shape == (5,) and state.dtype is _F64:
            x0, x1, x2, x3, x4 = state.tolist()          # (the loop's own state: no copies)
        else:
            x0, x1, x2, x3, x4 = np.asarray(state, dtype=float).ravel()[:5].tolist()
        return np.array(kern.rk4_zoh_motor(x0, x1, x2, x3, x4, float(u_N), _packed(params, kern),
                                           float(motor.time_constant_s), float(motor.slew_Nps),
                                           float(T_s), int(substeps)))
    h = T_s / substeps
    x = [float(v) for v in state]
    for _ in range(substeps):
        k1 = _rhs_motor(x, u_N, params, motor)
        k2 = _rhs_motor([a + 0.5 * h * b for a, b in zip(x, k1)], u_N, params, motor)
        k3 = _rhs_motor([a + 0.5 * h * b for a, b in zip(x, k2)], u_N, params, motor)
        k4 = _rhs_motor([a + h * b for a, b in zip(x, k3)], u_N, params, motor)
        x = [a + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
             for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    return np.array(x)


def _advance(x: np.ndarray, u: float, params: PlantParams, motor: MotorParams | None,
             T_s: float, substeps: int) -> np.ndarray:
    if T_s <= 0:
        return x
    if motor is None:
        return rk4_zoh(x, u, params, T_s, substeps, lagrange_rhs)
    return rk4_zoh_motor(x, u, params, motor, T_s, substeps)


def controller_outputs(controller) -> tuple[str, ...]:
    """Which measurements the controller's estimator takes (:data:`OUTPUTS` names, in order).

    Controllers say so in ``outputs``; without it, one output is the position and two are the
    position and the encoder (the old encoder variant).
    """
    outs = getattr(controller, "outputs", None)
    if outs is None:
        p = getattr(getattr(controller, "estimator", None), "p", 1)
        outs = ("position",) if p == 1 else ("position", "encoder")
    outs = tuple(outs)
    bad = [o for o in outs if o not in OUTPUTS]
    if bad or not outs:
        raise ValueError(f"controller outputs {outs!r}: each must be one of {OUTPUTS}")
    return outs


def simulate(controller, scenario: Scenario, sensor: Sensor, rng: np.random.Generator,
             params: PlantParams = PAPER, faults: MeasurementFaults | None = None, substeps: int = 10,
             u_limit_N: float | None = None, motor: MotorParams | None = None,
             encoder: QuantisedEncoder | None = None) -> SimLog:
    """Run the sampled-data loop for ``scenario.duration_s``.

    Parameters
    ----------
    controller : control_loop.controllers.ObserverController or similar
        Anything with ``step(z, sigma, r_m) -> ControllerOutput``, a ``name`` and (optional)
        ``outputs`` (see :func:`controller_outputs`).
    scenario : Scenario
    sensor : Sensor
        Ideal or camera; its own ``latency_s`` (default 0) delays its frames; its time splits
        (``timings_s``) are merged into the log.
    rng : numpy.random.Generator
        For the faults (the sensor has its own).
    params : PlantParams
        Plant parameters (friction, actuator limit ``u_max_N``).
    faults : MeasurementFaults, optional
        Lost frames, outliers, unmodelled latency; None: none.
    substeps : int
        RK4 steps per sample.
    u_limit_N : float, optional
        Actuator limit of the plant; default ``params.u_max_N``. The controller clips to its
        own limit too (anti-windup); the plant clips regardless.
    motor : MotorParams, optional
        The motor's lag and slew between command and belt force; None: an ideal force source.
    encoder : QuantisedEncoder, optional
        Needed by controllers whose outputs include "encoder".
    """
    faults = MeasurementFaults() if faults is None else faults
    Ts = params.Ts_s
    n = int(round(scenario.duration_s / Ts))
    limit = params.u_max_N if u_limit_N is None else u_limit_N
    pushes = {int(round(t / Ts)): dv for t, dv in scenario.pushes}
    outs = controller_outputs(controller)
    if "encoder" in outs and encoder is None:
        raise ValueError(f"controller {getattr(controller, 'name', '')!r} reads the encoder: "
                         "pass encoder=QuantisedEncoder(...)")
    delay_s = float(getattr(sensor, "latency_s", 0.0)) + float(faults.extra_latency_samples) * Ts
    eps = 1e-9 * Ts

    t_log = np.arange(n) * Ts
    r_log = np.empty(n)
    x_log = np.empty((n, 4))
    u_log = np.empty(n)
    f_log = np.empty(n)
    z_log = np.full(n, np.nan)
    zt_log = np.full(n, np.nan)
    a_log = np.full(n, np.nan)
    at_log = np.full(n, np.nan)
    e_log = np.full(n, np.nan)
    xh_log = np.empty((n, 4))
    c_log = np.empty(n, dtype=object)
    t_sensor = t_control = t_integrate = 0.0

    x = np.asarray(scenario.x0, float).copy()
    if motor is not None:
        x = np.concatenate([x[:4], [0.0]])
    # the ball's centre stops a radius short of the beam's ends (the pivot need not be central)
    x_lo = params.R_ball_m - params.pivot_from_left_m
    x_hi = params.beam_length_m - params.pivot_from_left_m - params.R_ball_m
    hit_stop = float("nan")
    frames: dict[int, tuple[Observation, float, float]] = {}
    next_frame = 0

    def take(k_frame: int, t_exp: float, state: np.ndarray) -> float:
        t0 = time.perf_counter()
        obs = sensor.measure(t_exp, state[:4])
        frames[k_frame] = (obs, float(state[0]), float(state[2]))
        return time.perf_counter() - t0

    t_start = time.perf_counter()
    while next_frame < n and next_frame * Ts - delay_s <= eps:
        t_sensor += take(next_frame, next_frame * Ts - delay_s, x)     # the plant at rest
        next_frame += 1
    for k in range(n):
        t = k * Ts
        if k in pushes:
            x[1] += pushes[k]
        x_log[k] = x[:4]
        f_log[k] = x[4] if motor is not None else (u_log[k - 1] if k else 0.0)
        r = float(scenario.reference(t))
        r_log[k] = r
        # a frame exposed at this sample instant (whole samples of latency, or none)
        while next_frame < n and next_frame * Ts - delay_s <= t + eps:
            t_sensor += take(next_frame, next_frame * Ts - delay_s, x)
            next_frame += 1
        obs, truth, truth_a = frames.pop(k)

        # (math.isfinite on the scalars: numpy's ufunc costs a microsecond a call here)
        z = obs.z_m if obs.valid else float("nan")
        za = obs.angle_rad
        if math.isfinite(z) or math.isfinite(za):
            if faults.drop_probability and rng.random() < faults.drop_probability:
                z = za = float("nan")
            elif math.isfinite(z) and faults.outlier_probability and rng.random() < faults.outlier_probability:
                z = z + rng.normal(0.0, faults.outlier_sigma_m)
        z_ok = math.isfinite(z)
        z_log[k] = z
        zt_log[k] = truth if z_ok else np.nan
        a_log[k] = za
        at_log[k] = truth_a if math.isfinite(za) else np.nan
        enc = encoder.read(x[2]) if encoder is not None else None
        if enc is not None:
            e_log[k] = enc.angle_rad

        t2 = time.perf_counter()
        if outs == ("position",):
            out = controller.step(z if z_ok else None, obs.sigma_m, r)
        elif outs == ("position", "camera_angle"):           # (the default's: no dict)
            out = controller.step(np.array((z, za)), np.array((obs.sigma_m, obs.angle_sigma_rad)), r)
        else:
            vals = {"position": (z, obs.sigma_m), "camera_angle": (za, obs.angle_sigma_rad),
                    "encoder": (enc.angle_rad, enc.sigma_rad) if enc is not None else (np.nan, np.nan)}
            zz = np.array([vals[o][0] for o in outs])
            ss = np.array([vals[o][1] for o in outs])
            out = controller.step(zz, ss, r)
        t3 = time.perf_counter()
        t_control += t3 - t2
        u = out.u_N if limit is None else min(max(out.u_N, -limit), limit)
        u_log[k] = u
        xh_log[k] = out.x_hat[:4]
        c_log[k] = out.correction.reason

        # the next frame may be exposed inside this sample: integrate up to it, then on
        t_exp = next_frame * Ts - delay_s
        if next_frame < n and t + eps < t_exp < t + Ts - eps:
            a = t_exp - t
            n1 = max(1, int(round(substeps * a / Ts)))
            x = _advance(x, u, params, motor, a, n1)
            t_integrate += time.perf_counter() - t3
            t_sensor += take(next_frame, t_exp, x)
            next_frame += 1
            t4 = time.perf_counter()
            x = _advance(x, u, params, motor, Ts - a, max(1, substeps - n1))
            t_integrate += time.perf_counter() - t4
        else:
            x = _advance(x, u, params, motor, Ts, substeps)
            t_integrate += time.perf_counter() - t3
        if not x_lo <= x[0] <= x_hi:
            # End stop: the ball hits the end of the beam and stays there (inelastic).
            x[0] = x_lo if x[0] < x_lo else x_hi
            x[1] = 0.0
            if not np.isfinite(hit_stop):
                hit_stop = t + Ts
    total = time.perf_counter() - t_start
    timings = {"sensor": t_sensor, "control": t_control, "integrate": t_integrate,
               "total": total}
    for key, val in getattr(sensor, "timings_s", {}).items():
        timings[key] = val
    return SimLog(t_s=t_log, r_m=r_log, state=x_log, u_N=u_log, z_m=z_log, z_truth_m=zt_log,
                  x_hat=xh_log, correction=c_log, controller=getattr(controller, "name", ""),
                  scenario=scenario.name, Ts_s=Ts, timings_s=timings,
                  hit_end_stop_s=hit_stop, force_N=f_log, angle_m_rad=a_log,
                  angle_truth_rad=at_log, encoder_rad=e_log, latency_s=delay_s)
