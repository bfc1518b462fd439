"""The sampled-data closed loop: nonlinear plant between samples, digital controller at Ts.

What this module is for: running one scenario - plant (``control_loop.lagrange.rhs``, integrated
by fixed-step RK4 under zero-order hold), actuator limit, friction (in the plant parameters), a
sensor (``control_loop.sensors``: ideal + noise; the camera is composed in ``ballbeam.camera_loop``), faults (dropped
frames, outliers, extra latency) and a controller from ``control_loop.controllers`` - and
logging it. What it is not for: metrics (``control_loop.metrics``) or figures
(``control_loop.plotting``).

Timing inside one sample k (t = k Ts): the sensor sees the plant at t (the frame is exposed at
the sample instant), the controller turns that measurement into u(k) within the sample (the
current-estimator form assumes this computation time is negligible against Ts), and u(k) is
held over [t, t + Ts). ``MeasurementFaults.extra_latency_samples`` delays the measurement by whole samples
on top of that.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from control_loop.compiled import plant_kernels
from control_loop.lagrange import rhs as lagrange_rhs
from control_loop.params import PAPER, PlantParams
from control_loop.references import Scenario
from control_loop.sensors import Sensor, Observation

__all__ = ["MeasurementFaults", "SimLog", "rk4_zoh", "simulate"]


@dataclass(frozen=True)
class MeasurementFaults:
    """Fault injection on the measurement stream.

    Attributes
    ----------
    drop_probability : float
        Probability that a frame is lost (controller sees no measurement).
    outlier_probability : float
        Probability that a delivered frame is replaced by a gross error.
    outlier_sigma_m : float
        Standard deviation of the gross error added to the true reading, m.
    extra_latency_samples : int
        Whole samples by which every measurement (camera frame and encoder reading alike) is
        delayed; not told to the estimator unless the controller was built with
        ``latency_samples``. Dropped frames and outliers hit the camera's position only.
    """

    drop_probability: float = 0.0
    outlier_probability: float = 0.0
    outlier_sigma_m: float = 0.1
    extra_latency_samples: int = 0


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
        Applied (saturated) force over [t_k, t_k + Ts).
    z_m : (N,) array
        Measurement the controller received (NaN = none).
    z_truth_m : (N,) array
        True x' at the instant the received measurement describes.
    x_hat : (N, 4) array
        Estimate used for the control.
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

    @property
    def position_m(self) -> np.ndarray:
        """True ball position x' (m)."""
        return self.state[:, 0]

    @property
    def beam_angle_rad(self) -> np.ndarray:
        return self.state[:, 2]

    @property
    def realtime_factor(self) -> float:
        """Simulated time / wall-clock time of the loop."""
        total = self.timings_s.get("total", float("nan"))
        return float(len(self.t_s) * self.Ts_s / total) if total > 0 else float("nan")

    def columns(self) -> dict[str, np.ndarray]:
        """Named 1-D columns, for CSV."""
        return {
            "t_s": self.t_s, "reference_m": self.r_m,
            "position_m": self.state[:, 0], "velocity_mps": self.state[:, 1],
            "beam_angle_rad": self.state[:, 2], "beam_rate_radps": self.state[:, 3],
            "force_N": self.u_N, "measured_m": self.z_m, "measured_truth_m": self.z_truth_m,
            "est_position_m": self.x_hat[:, 0], "est_velocity_mps": self.x_hat[:, 1],
            "est_beam_angle_rad": self.x_hat[:, 2], "est_beam_rate_radps": self.x_hat[:, 3],
            "correction": self.correction,
        }


def rk4_zoh(state: np.ndarray, u_N: float, params: PlantParams, Ts_s: float, substeps: int,
            rhs: Callable | None = None) -> np.ndarray:
    """Integrate ``rhs`` over one sample with u held constant: fixed-step RK4, ``substeps`` steps.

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


_PACKED: dict = {}


def _packed(params: PlantParams, kern) -> np.ndarray:
    """``plant_kernels.pack(params)``, kept per parameter set (frozen, hashable)."""
    hit = _PACKED.get(params)
    if hit is None:
        if len(_PACKED) > 64:
            _PACKED.clear()
        hit = _PACKED[params] = kern.pack(params)
    return hit


def _floats4(state) -> list[float]:
    return np.asarray(state, dtype=float).ravel()[:4].tolist()


def simulate(controller, scenario: Scenario, sensor: Sensor, rng: np.random.Generator,
             params: PlantParams = PAPER, faults: MeasurementFaults = MeasurementFaults(), substeps: int = 10,
             u_limit_N: float | None = None) -> SimLog:
    """Run the sampled-data loop for ``scenario.duration_s``.

    Parameters
    ----------
    controller : control_loop.controllers.ObserverController
        Anything with ``step(z, sigma_m, r_m) -> ControllerOutput`` and a ``name``.
    scenario : Scenario
    sensor : Sensor
        Ideal or camera; its own time splits (``timings_s``) are merged into the log.
    rng : numpy.random.Generator
        For the faults (the sensor has its own).
    params : PlantParams
        Plant parameters (friction, actuator limit ``u_max_N``).
    faults : MeasurementFaults
    substeps : int
        RK4 steps per sample.
    u_limit_N : float, optional
        Actuator limit of the plant; default ``params.u_max_N``. The controller clips to its
        own limit too (anti-windup); the plant clips regardless.
    """
    Ts = params.Ts_s
    n = int(round(scenario.duration_s / Ts))
    limit = params.u_max_N if u_limit_N is None else u_limit_N
    pushes = {int(round(t / Ts)): dv for t, dv in scenario.pushes}
    d = int(faults.extra_latency_samples)
    buffer: list[tuple[Observation, float]] = []
    est = getattr(controller, "estimator", None)
    n_out = getattr(est, "p", 1)

    t_log = np.arange(n) * Ts
    r_log = np.empty(n)
    x_log = np.empty((n, 4))
    u_log = np.empty(n)
    z_log = np.full(n, np.nan)
    zt_log = np.full(n, np.nan)
    xh_log = np.empty((n, 4))
    c_log = np.empty(n, dtype=object)
    t_sensor = t_control = t_integrate = 0.0

    x = np.asarray(scenario.x0, float).copy()
    # the ball's centre stops a radius short of the beam's ends (the pivot need not be central)
    x_lo = params.R_ball_m - params.pivot_from_left_m
    x_hi = params.beam_length_m - params.pivot_from_left_m - params.R_ball_m
    hit_stop = float("nan")
    t_start = time.perf_counter()
    for k in range(n):
        t = k * Ts
        if k in pushes:
            x[1] += pushes[k]
        x_log[k] = x
        r = float(scenario.reference(t))
        r_log[k] = r

        t0 = time.perf_counter()
        reading = sensor.measure(t, x)
        t1 = time.perf_counter()
        t_sensor += t1 - t0

        buffer.append((reading, float(x[0])))
        if len(buffer) > d:
            reading, truth = buffer.pop(0)
        else:
            reading, truth = Observation(float("nan"), reading.sigma_m, False), float("nan")
        z = reading.z_m if reading.valid else float("nan")
        if np.isfinite(z):
            if faults.drop_probability and rng.random() < faults.drop_probability:
                z = float("nan")
            elif faults.outlier_probability and rng.random() < faults.outlier_probability:
                z = z + rng.normal(0.0, faults.outlier_sigma_m)
        z_log[k] = z
        zt_log[k] = truth if np.isfinite(z) else np.nan

        t2 = time.perf_counter()
        if n_out == 2:
            # Camera frame lost or not: the encoder is read at every sample.
            zz = np.array([z, reading.angle_rad])
            out = controller.step(zz, np.array([reading.sigma_m, reading.angle_sigma_rad]), r)
        else:
            out = controller.step(z if np.isfinite(z) else None, reading.sigma_m, r)
        t3 = time.perf_counter()
        t_control += t3 - t2
        u = out.u_N if limit is None else min(max(out.u_N, -limit), limit)
        u_log[k] = u
        xh_log[k] = out.x_hat[:4]
        c_log[k] = out.correction.reason

        x = rk4_zoh(x, u, params, Ts, substeps, lagrange_rhs)
        if not x_lo <= x[0] <= x_hi:
            # End stop: the ball hits the end of the beam and stays there (inelastic).
            x[0] = x_lo if x[0] < x_lo else x_hi
            x[1] = 0.0
            if not np.isfinite(hit_stop):
                hit_stop = t + Ts
        t_integrate += time.perf_counter() - t3
    total = time.perf_counter() - t_start
    timings = {"sensor": t_sensor, "control": t_control, "integrate": t_integrate,
               "total": total}
    for key, val in getattr(sensor, "timings_s", {}).items():
        timings[key] = val
    return SimLog(t_s=t_log, r_m=r_log, state=x_log, u_N=u_log, z_m=z_log, z_truth_m=zt_log,
                  x_hat=xh_log, correction=c_log, controller=getattr(controller, "name", ""),
                  scenario=scenario.name, Ts_s=Ts, timings_s=timings,
                  hit_end_stop_s=hit_stop)
