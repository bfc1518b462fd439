"""Numbers that summarise a run: overshoot, settling, offset, limit cycle, effort, sensor error.

Pure functions of arrays (and a ``SimLog`` convenience at the end). Definitions:

* The reference is split into segments of constant value; a segment that starts with a step
  of size ``s`` is judged on its own.
* **overshoot** (%): largest excursion beyond the new reference, in the direction of the
  step, over ``|s|``.
* **2% settling time** (s): from the step until the position last leaves the band
  ``|y - r| <= 0.02 |s|`` within the segment; NaN if it never enters the band for good.
* **steady-state error** (m): mean of ``y - r`` over the last ``tail_fraction`` of the segment.
* **limit cycle peak-to-peak** (m): ``max(y) - min(y)`` over the last ``tail_fraction`` of the
  segment (after settling time should have passed). For a run at constant reference with
  pushes, over windows that exclude ``exclude_s`` seconds after each push.
* **control RMS** (N) and **sensor RMS error** (m, measurement minus the truth it describes).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "StepMetrics",
    "step_segments",
    "step_metrics",
    "rms",
    "RunMetrics",
    "run_metrics",
]


@dataclass(frozen=True)
class StepMetrics:
    """One reference step.

    Attributes
    ----------
    t_step_s : float
    step_m : float
    overshoot_pct : float
    settling_time_s : float
    steady_state_error_m : float
    limit_cycle_pp_m : float
    """

    t_step_s: float
    step_m: float
    overshoot_pct: float
    settling_time_s: float
    steady_state_error_m: float
    limit_cycle_pp_m: float


def step_segments(r: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` index ranges where the reference is constant."""
    r = np.asarray(r, float)
    edges = np.nonzero(np.diff(r) != 0)[0] + 1
    bounds = np.concatenate([[0], edges, [len(r)]])
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def step_metrics(t: np.ndarray, y: np.ndarray, r: np.ndarray, y_before: float,
                 tail_fraction: float = 0.5, band: float = 0.02) -> StepMetrics:
    """Metrics of one segment with constant reference ``r`` after a step from ``y_before``.

    Parameters
    ----------
    t, y, r : (N,) arrays
        Times (s), output (m) and reference (m) over the segment.
    y_before : float
        Reference before the step (m); the step is ``r[0] - y_before``.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    r0 = float(r[0])
    s = r0 - float(y_before)
    n = len(y)
    tail = y[int(n * (1 - tail_fraction)):]
    sse = float(np.mean(tail - r0))
    lc = float(np.max(tail) - np.min(tail))
    if s == 0:
        return StepMetrics(float(t[0]), 0.0, float("nan"), float("nan"), sse, lc)
    over = np.max((y - r0) * np.sign(s))
    overshoot = max(0.0, float(over)) / abs(s) * 100.0
    outside = np.nonzero(np.abs(y - r0) > band * abs(s))[0]
    if len(outside) == 0:
        ts = 0.0
    elif outside[-1] == n - 1:
        ts = float("nan")
    else:
        ts = float(t[outside[-1] + 1] - t[0])
    return StepMetrics(float(t[0]), s, overshoot, ts, sse, lc)


def rms(v: np.ndarray) -> float:
    """Root mean square of the finite entries (NaN when none)."""
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v * v))) if len(v) else float("nan")


@dataclass(frozen=True)
class RunMetrics:
    """The summary the demo prints; worst case over the steps of the run.

    Attributes
    ----------
    overshoot_pct, settling_time_s : float
        Worst over the reference steps (NaN for a run without steps, or never settled).
    steady_state_error_m : float
        Largest |mean offset| over the segments' tails (signed value of that segment).
    limit_cycle_pp_m : float
        Largest peak-to-peak over the segments' tails (or the push-free windows).
    control_rms : float
        RMS force, N.
    sensor_rms_error_m : float
        RMS of measurement minus truth over the delivered frames, m.
    realtime_factor : float
        Simulated time over wall-clock time (NaN when unknown).
    steps : tuple of StepMetrics
    """

    overshoot_pct: float
    settling_time_s: float
    steady_state_error_m: float
    limit_cycle_pp_m: float
    control_rms: float
    sensor_rms_error_m: float
    realtime_factor: float
    steps: tuple = ()

    def as_dict(self) -> dict:
        """The JSON keys of ``ballbeam demo --json`` (plus the steady-state error)."""
        d = asdict(self)
        d.pop("steps")
        return d


def _nanmax(values) -> float:
    v = np.asarray(values, float)
    if len(v) == 0:
        return float("nan")
    if np.any(np.isnan(v)):
        return float("nan")
    return float(np.max(v))


def run_metrics(t: np.ndarray, y: np.ndarray, r: np.ndarray, u: np.ndarray,
                z: np.ndarray | None = None, z_truth: np.ndarray | None = None,
                push_times_s=(), exclude_s: float = 8.0, tail_fraction: float = 0.5,
                realtime_factor: float = float("nan")) -> RunMetrics:
    """Summarise one run (arrays sampled at Ts).

    Segments that start with a step give overshoot/settling; with pushes, the limit cycle is
    measured only where no push happened in the previous ``exclude_s`` seconds.
    Settling time NaN means some step never settled (within its segment).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    r = np.asarray(r, float)
    steps = []
    for i, (a, b) in enumerate(step_segments(r)):
        before = float(r[a - 1]) if a > 0 else float(y[0])
        steps.append(step_metrics(t[a:b], y[a:b], r[a:b], before, tail_fraction))
    real_steps = [s for s in steps if abs(s.step_m) > 1e-9]
    overshoot = _nanmax([s.overshoot_pct for s in real_steps])
    settling = _nanmax([s.settling_time_s for s in real_steps])
    if push_times_s:
        quiet = np.ones(len(t), bool)
        for tp in push_times_s:
            quiet &= ~((t >= tp) & (t < tp + exclude_s))
        quiet &= t >= exclude_s        # the start-up transient too
        lc = float(np.ptp(y[quiet])) if np.any(quiet) else float("nan")
        sse = float(np.mean(y[quiet] - r[quiet])) if np.any(quiet) else float("nan")
    else:
        lc = max((s.limit_cycle_pp_m for s in steps), default=float("nan"))
        sse_vals = [s.steady_state_error_m for s in steps]
        sse = max(sse_vals, key=abs) if sse_vals else float("nan")
    sensor_err = float("nan")
    if z is not None and z_truth is not None:
        sensor_err = rms(np.asarray(z, float) - np.asarray(z_truth, float))
    return RunMetrics(overshoot_pct=overshoot, settling_time_s=settling,
                      steady_state_error_m=float(sse), limit_cycle_pp_m=float(lc),
                      control_rms=rms(u), sensor_rms_error_m=sensor_err,
                      realtime_factor=float(realtime_factor), steps=tuple(steps))


def log_metrics(log, push_times_s=None) -> RunMetrics:
    """``run_metrics`` of a ``control_loop.simulate.SimLog``."""
    return run_metrics(log.t_s, log.position_m, log.r_m, log.u_N, log.z_m, log.z_truth_m,
                       push_times_s=push_times_s or (), realtime_factor=log.realtime_factor)
