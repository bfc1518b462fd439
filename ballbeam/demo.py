"""The demo behind ``ballbeam demo``: run the paper's scenarios in closed loop, write CSV + figures.

One library call per CLI invocation (``run_demo``), so everything the command does is also
reachable from Python. Defaults live in ``DemoOptions``; a value out of range raises
:class:`ballbeam.errors.UsageError` naming the option (exit 2 from the CLI).

The loop by default: the camera (renderer + vision) measures the ball's position and the beam
angle in every frame, 27 ms late (``control_loop.timing.CAMERA_TIMING``, modelled by the
estimators), the motor (``control_loop.motor.BW500_MOTOR``) lags the force command, the beam
bearing has dry friction (``PAPER_DRY``), and the controller is ``camera-lqg``
(``control_loop.camera_lqg``). ``--compare`` runs the paper's pole placement and LQG/LTR
beside it on the same frames' noise.
"""
from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ballbeam.camera_loop import CameraSensor
from ballbeam.errors import UsageError
from control_loop.controllers import CONTROLLER_KINDS, DEFAULT_CONTROLLER, build_controller
from control_loop.metrics import log_metrics
from control_loop.motor import BW500_MOTOR
from control_loop.params import PAPER, PAPER_DRY, PlantParams
from control_loop.references import SCENARIOS, make_scenario
from control_loop.sensors import NOISE, IdealSensor, QuantisedEncoder
from control_loop.simulate import MeasurementFaults, controller_outputs, simulate
from control_loop.timing import CAMERA_TIMING

__all__ = ["DemoOptions", "DemoResult", "run_one", "run_demo", "format_table", "json_safe",
           "CONTROLLERS", "COMPARE", "MAX_DURATION_S"]

CONTROLLERS = CONTROLLER_KINDS
#: What ``--compare`` runs: the default, then the paper's two.
COMPARE = (DEFAULT_CONTROLLER, "pole-placement", "lqg-ltr")
SENSORS = ("camera", "ideal")
#: longest run the demo accepts, s (an hour: 72 000 samples, ~20 min with the camera)
MAX_DURATION_S = 3600.0


def _check(ok: bool, option: str, value, allowed: str) -> None:
    if not ok:
        raise UsageError(f"{option} {value!r}: must be {allowed}")


@dataclass(frozen=True)
class DemoOptions:
    """Options of ``ballbeam demo`` (the CLI's defaults are these).

    Attributes
    ----------
    controller : str
        One of ``CONTROLLERS``: "camera-lqg" (the default: ``control_loop.camera_lqg``), the
        paper's "pole-placement" and "lqg-ltr", or "lqg-ltr-angle" (LQG/LTR whose filter also
        reads the quantised beam-angle encoder).
    compare : bool
        Run ``COMPARE`` on the same scenario, sensor and seed.
    scenario : "square" or "disturbance"
    sensor : "camera" or "ideal"
        "camera": the renderer + vision pipeline in the loop; "ideal": truth + Gaussian noise
        (``ideal_sigma_m`` on the position, the camera's angle noise), with the camera's timing.
    friction : bool
        Dry friction in the beam bearing and rolling resistance (``params.PAPER_DRY``).
    duration_s : float or None
        None: the scenario's own (40 s square wave, 45 s disturbance).
    seed : int
    out_dir : str
    ideal_sigma_m : float
        Position noise of the ideal sensor, m.
    drop_probability, outlier_probability : float
    extra_latency_samples : float
        Unmodelled extra delay of the camera's frames, samples (a robustness test: the
        estimators are not told).
    latency_s : float or None
        The camera's own latency, modelled by the estimators; None: ``CAMERA_TIMING``'s
        (27 ms). 0 runs the paper's timing (a frame at the sample instant, used at once).
    motor : bool
        The motor's lag between the force command and the belt force (``BW500_MOTOR``);
        False: an ideal force source, as the paper assumes.
    write_figures : bool
    """

    controller: str = DEFAULT_CONTROLLER
    compare: bool = False
    scenario: str = "square"
    sensor: str = "camera"
    friction: bool = True
    duration_s: float | None = None
    seed: int = 0
    out_dir: str = "ballbeam-out/demo"
    ideal_sigma_m: float = NOISE.position_sigma_m
    drop_probability: float = 0.0
    outlier_probability: float = 0.0
    extra_latency_samples: float = 0.0
    latency_s: float | None = None
    motor: bool = True
    write_figures: bool = True

    def __post_init__(self) -> None:
        _check(self.controller in CONTROLLERS, "--controller", self.controller,
               f"one of {', '.join(CONTROLLERS)}")
        _check(self.sensor in SENSORS, "--sensor", self.sensor, f"one of {', '.join(SENSORS)}")
        _check(self.scenario in SCENARIOS, "--scenario", self.scenario,
               f"one of {', '.join(SCENARIOS)}")
        _check(isinstance(self.seed, (int, np.integer)) and not isinstance(self.seed, bool)
               and self.seed >= 0, "--seed", self.seed, "an integer >= 0")
        for opt, v in (("--drop", self.drop_probability), ("--outliers", self.outlier_probability)):
            _check(_finite(v) and 0.0 <= v <= 1.0, opt, v, "a probability in [0, 1]")
        if self.duration_s is not None:
            _check(_finite(self.duration_s) and 0.0 < self.duration_s <= MAX_DURATION_S,
                   "--duration", self.duration_s, f"finite, > 0 and at most {MAX_DURATION_S:g} s")
        _check(_finite(self.ideal_sigma_m) and self.ideal_sigma_m >= 0, "ideal_sigma_m",
               self.ideal_sigma_m, "finite and >= 0 m")
        run_s = self.run_duration_s
        _check(_finite(self.extra_latency_samples) and self.extra_latency_samples >= 0
               and self.extra_latency_samples * PAPER.Ts_s < run_s, "--extra-latency",
               self.extra_latency_samples,
               f"finite, >= 0 and shorter than the run ({run_s:g} s = {run_s / PAPER.Ts_s:g} samples)")
        if self.latency_s is not None:
            _check(_finite(self.latency_s) and 0 <= self.latency_s < run_s, "--latency",
                   self.latency_s, f"finite, >= 0 s and shorter than the run ({run_s:g} s)")

    @property
    def run_duration_s(self) -> float:
        """The simulated duration, s (the scenario's own when ``duration_s`` is None)."""
        if self.duration_s is not None:
            return float(self.duration_s)
        return float(SCENARIOS[self.scenario]().duration_s)

    @property
    def camera_latency_s(self) -> float:
        return CAMERA_TIMING.latency_s if self.latency_s is None else float(self.latency_s)


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


@dataclass(frozen=True)
class DemoResult:
    """What ``run_demo`` did: the logs, their metrics and the files written."""

    logs: tuple
    metrics: tuple
    files: tuple = ()
    notes: tuple = ()

    @property
    def lost(self) -> tuple:
        """``(controller, lost_at_s, why)`` of every run that lost the ball."""
        return tuple((lg.controller, m.lost_at_s, m.lost_why)
                     for lg, m in zip(self.logs, self.metrics) if m.lost)


def _make_sensor(opts: DemoOptions, rng: np.random.Generator, plant: PlantParams):
    if opts.sensor == "ideal":
        return IdealSensor(opts.ideal_sigma_m, rng, latency_s=opts.camera_latency_s)
    return CameraSensor(rng=rng, plant=plant, latency_s=opts.latency_s)


def run_one(controller: str, opts: DemoOptions):
    """One closed-loop run; returns ``(SimLog, RunMetrics)``."""
    log, met, _ = _run_with_controller(controller, opts)
    return log, met


def latency_estimate(ctrl):
    """What the controller's latency bank identified (``LatencyEstimate``), or None when its
    estimator identifies none."""
    est = getattr(getattr(ctrl, "estimator", None), "estimate", None)
    return est() if callable(est) else None


def _run_with_controller(controller: str, opts: DemoOptions):
    params = PAPER_DRY if opts.friction else PAPER
    scenario = make_scenario(opts.scenario, opts.duration_s)
    # Separate streams so that all controllers of --compare see the same sensor noise draws.
    seeds = np.random.SeedSequence(opts.seed).spawn(2)
    sensor = _make_sensor(opts, np.random.default_rng(seeds[0]), params)
    ctrl = build_controller(controller, u_limit_N=params.u_max_N,
                            latency_samples=sensor.latency_s / params.Ts_s)
    encoder = QuantisedEncoder() if "encoder" in controller_outputs(ctrl) else None
    faults = MeasurementFaults(drop_probability=opts.drop_probability,
                               outlier_probability=opts.outlier_probability,
                               extra_latency_samples=opts.extra_latency_samples)
    log = simulate(ctrl, scenario, sensor, np.random.default_rng(seeds[1]), params=params,
                   faults=faults, motor=BW500_MOTOR if opts.motor else None, encoder=encoder)
    return log, log_metrics(log, [p[0] for p in scenario.pushes]), ctrl


def json_safe(obj):
    """Replace NaN/inf by None (JSON has no NaN; ``null`` means "not defined", e.g. never
    settled), recursively through dicts, lists and tuples."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _write_csv(log, path: Path) -> None:
    cols = log.columns()
    names = list(cols)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(len(log.t_s)):
            row = []
            for n in names:
                v = cols[n][i]
                row.append(v if isinstance(v, str) else f"{float(v):.6g}")
            w.writerow(row)


#: the table's rows: label, RunMetrics field, scale, format
TABLE_ROWS = (
    ("overshoot, full steps (%)", "overshoot_pct", 1.0, "{:.1f}"),
    ("overshoot, start-up step (%)", "startup_overshoot_pct", 1.0, "{:.1f}"),
    ("2% settling, worst full step (s)", "settling_time_s", 1.0, "{:.2f}"),
    ("2% settling, start-up step (s)", "startup_settling_time_s", 1.0, "{:.2f}"),
    ("steady-state error (mm)", "steady_state_error_m", 1e3, "{:+.2f}"),
    ("limit cycle p-p, settled tail (mm)", "limit_cycle_pp_m", 1e3, "{:.2f}"),
    ("chatter, belt force (N RMS)", "chatter_N", 1.0, "{:.3f}"),
    ("control RMS (N)", "control_rms", 1.0, "{:.3f}"),
    ("sensor RMS error, position (mm)", "sensor_rms_error_m", 1e3, "{:.3f}"),
    ("sensor RMS error, angle (mrad)", "angle_sensor_rms_error_rad", 1e3, "{:.3f}"),
    ("realtime factor (x)", "realtime_factor", 1.0, "{:.0f}"),
)


def format_table(metrics_by_name: dict) -> str:
    """A plain-text table, one column per controller; "never" for a step that never settles,
    and a "lost" row."""
    names = list(metrics_by_name)
    w0 = max(len(r[0]) for r in TABLE_ROWS)
    wc = max(14, *(len(n) for n in names))
    lines = [f"{'metric':<{w0}}  " + "  ".join(f"{n:>{wc}}" for n in names)]
    lines.append("-" * len(lines[0]))
    for label, key, scale, fmt in TABLE_ROWS:
        cells = []
        for n in names:
            v = getattr(metrics_by_name[n], key)
            if not np.isfinite(v):
                has_steps = any(abs(st.step_m) > 1e-9 for st in metrics_by_name[n].steps)
                cells.append("never" if "settling" in key and has_steps else "n/a")
            else:
                cells.append(fmt.format(v * scale))
        lines.append(f"{label:<{w0}}  " + "  ".join(f"{c:>{wc}}" for c in cells))
    cells = [f"LOST at {m.lost_at_s:.1f} s" if m.lost else "no" for m in metrics_by_name.values()]
    lines.append(f"{'lost':<{w0}}  " + "  ".join(f"{c:>{wc}}" for c in cells))
    return "\n".join(lines)


def run_demo(opts: DemoOptions = DemoOptions(), command: str | None = None) -> DemoResult:
    """Run the demo: one controller, or ``COMPARE``; write CSV, figures, metrics.json.

    ``command``: the command line recorded in metrics.json (default ``sys.argv``).

    Returns the logs and metrics; the files are listed in ``DemoResult.files``. A lost run
    is reported in the result (``DemoResult.lost``, metrics.json), not raised: the caller
    decides (the CLI exits 1).
    """
    out = Path(opts.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(COMPARE) if opts.compare else [opts.controller]
    logs, mets, files, notes = [], [], [], []
    latency_ids = {}
    for name in names:
        log, met, ctrl = _run_with_controller(name, opts)
        logs.append(log)
        mets.append(met)
        est = latency_estimate(ctrl)
        if est is not None:
            notes.append(f"{name}: {est.describe()}")
            latency_ids[name] = {"nominal_samples": est.nominal_samples,
                                 "identified_samples": est.latency_samples,
                                 "extra_samples": est.extra_samples,
                                 "first_switch_s": est.first_switch_s, "settled_s": est.settled_s,
                                 "switches": [list(sw) for sw in est.switches]}
        if met.lost:
            notes.append(f"{name}: LOST at {met.lost_at_s:.2f} s: {met.lost_why}")
        path = out / f"{opts.scenario}_{name}.csv"
        _write_csv(log, path)
        files.append(str(path))
    meta = {
        "options": {k: getattr(opts, k) for k in opts.__dataclass_fields__},
        "camera_latency_s": opts.camera_latency_s,
        "motor": {"time_constant_s": BW500_MOTOR.time_constant_s,
                  "slew_Nps": BW500_MOTOR.slew_Nps} if opts.motor else None,
        "command": command if command is not None else " ".join(sys.argv),
        "metrics": {n: m.as_dict() for n, m in zip(names, mets)},
        "lost": {n: m.lost for n, m in zip(names, mets)},
        "latency_identification": latency_ids,
        "timings_s": {n: lg.timings_s for n, lg in zip(names, logs)},
    }
    mpath = out / "metrics.json"
    mpath.write_text(json.dumps(json_safe(meta), indent=2, default=str))
    files.append(str(mpath))
    if opts.write_figures:
        from control_loop.plotting import plot_compare, plot_run

        fr = "dry friction" if opts.friction else "no dry friction"
        tm = (f"{opts.camera_latency_s * 1e3:.0f} ms latency"
              + (f" + {opts.extra_latency_samples:g} samples unmodelled" if opts.extra_latency_samples else "")
              + (", motor" if opts.motor else ", ideal force"))
        if opts.compare:
            fig = plot_compare(logs, title=f"{opts.scenario}, {opts.sensor} sensor, {fr}, {tm}")
            p = out / f"{opts.scenario}_compare.png"
            fig.savefig(p, dpi=110)
            files.append(str(p))
        for lg in logs:
            fig = plot_run(lg, title=f"{lg.controller}: {opts.scenario}, {opts.sensor} sensor, {fr}, {tm}")
            p = out / f"{opts.scenario}_{lg.controller}.png"
            fig.savefig(p, dpi=110)
            files.append(str(p))
        import matplotlib.pyplot as plt

        plt.close("all")
    return DemoResult(logs=tuple(logs), metrics=tuple(mets), files=tuple(files),
                      notes=tuple(notes))
