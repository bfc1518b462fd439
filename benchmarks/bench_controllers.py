"""The loop goals over many seeds: overshoot, settling, limit cycle, chatter, lost runs.

Run: python benchmarks/bench_controllers.py [--seeds 8] [--camera] [--jobs N] [--check-serial]
[--controllers camera-lqg] [--cases faults,+1]

One seed of ``ballbeam demo`` is one sample of a noisy, friction-driven process: the limit cycle
of the same controller varies from seed to seed (sticking and breakaway amplify small
differences in the sensor noise). This script runs every controller on the same seeds and
prints medians and extremes, so a comparison is not decided by one draw. The runs are
independent and seeded (``numpy.random.SeedSequence(seed)``, as ``ballbeam demo --seed``), so
they are spread over the machine's cores (``concurrent.futures`` processes) and give the same
numbers as one after the other: ``--check-serial`` runs the first rows both ways and compares
every figure exactly.

Every run: square wave +/-0.1 m, 40 s, paper parameters, the camera's timing (27 ms latency,
modelled by every estimator), the motor (``control_loop.motor.BW500_MOTOR``) between command
and belt. Rows:

* ``ideal, no friction``: truth + 0.5 mm noise (the paper's sensor), no dry friction.
* ``ideal, dry friction``: truth + the camera's noise (0.11 mm, 0.13 mrad), ``PAPER_DRY``.
* ``camera, no friction`` / ``camera, dry friction`` (``--camera``): renderer + vision in the
  loop, the issue's goal cases.
* ``camera, faults`` (``--camera``; ``ideal, faults`` without it): dry friction, 10% lost
  frames, 2% position outliers, one extra sample of latency the estimators are not told;
  ``camera, lost+outliers`` and ``camera, +1 sample``: the two apart.

Columns (definitions in ``control_loop.metrics``): overshoot of the full steps and of the
start-up step apart; 2% settling of the worst full step ("k never": k seeds in which a full
step did not settle); limit cycle = peak-to-peak over the settled tails; chatter = RMS of the
sample-to-sample change of the belt force over the settled tails (the motor's output);
"lost" = end stop, a tail swinging over 50 mm, or not settled by the end; "latency id" (a
controller that identifies the camera's latency online, ``control_loop.latency_id``): the
extra latency it ended with (samples beyond the camera's own 0.54, "x k": in k seeds), when it
first left the nominal filter and when it switched to the final one.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

CONTROLLERS = ("camera-lqg", "pole-placement", "lqg-ltr")

#: (label, keyword arguments of :func:`run_case`)
IDEAL_CASES = (
    ("ideal, no friction", dict(friction=False, sensor="ideal", sigma_m=0.5e-3)),
    ("ideal, dry friction", dict(friction=True, sensor="ideal", sigma_m=0.11e-3)),
)
IDEAL_FAULTS = ("ideal, faults", dict(friction=True, sensor="ideal", sigma_m=0.11e-3, drop=0.1,
                                     outliers=0.02, extra=1.0))
CAMERA_CASES = (
    ("camera, no friction", dict(friction=False, sensor="camera")),
    ("camera, dry friction", dict(friction=True, sensor="camera")),
    ("camera, faults", dict(friction=True, sensor="camera", drop=0.1, outliers=0.02, extra=1.0)),
    # the faults apart: which one loses the ball
    ("camera, lost+outliers", dict(friction=True, sensor="camera", drop=0.1, outliers=0.02)),
    ("camera, +1 sample", dict(friction=True, sensor="camera", extra=1.0)),
)

#: the figures one run gives, in this order (the last three: the latency identification of
#: a controller that has one, NaN otherwise)
FIELDS = ("overshoot_pct", "startup_overshoot_pct", "settling_time_s", "limit_cycle_pp_m",
          "chatter_N", "control_rms", "lost", "identified_extra_samples", "first_switch_s",
          "settled_s")


def _hybrid(kind: str):
    """The swaps of the issue's root-cause analysis: one design's gain with the other's
    estimator (the paper's timing: no latency, ideal force)."""
    from control_loop.controllers import ObserverController, build_controller, design_model

    pp = build_controller("pole-placement")
    lq = build_controller("lqg-ltr")
    m = design_model()
    if kind == "pp-gain+lqg-filter":
        return ObserverController(kind, pp.K, lq.estimator, m.A, m.B, m.C, 10.0, Ts=m.Ts_s)
    if kind == "lqg-gain+pp-observer":
        return ObserverController(kind, lq.K, pp.estimator, m.A, m.B, m.C, 10.0,
                                  tracking=lq.tracking, Ki=lq.Ki, Ts=m.Ts_s)
    raise ValueError(kind)


HYBRIDS = ("pp-gain+lqg-filter", "lqg-gain+pp-observer")


def run_case(kind: str, seed: int, friction: bool, sensor: str, sigma_m: float = 0.11e-3,
             drop: float = 0.0, outliers: float = 0.0, extra: float = 0.0,
             duration_s: float = 40.0, timing: str = "camera") -> tuple:
    """One seeded run; returns the figures of ``FIELDS`` (floats, ``lost`` as 0/1).

    ``timing="paper"``: no camera latency and an ideal force source (the paper's loop)."""
    import cv2

    from ballbeam.camera_loop import CameraSensor
    from control_loop.controllers import build_controller
    from control_loop.metrics import log_metrics
    from control_loop.motor import BW500_MOTOR
    from control_loop.params import PAPER, PAPER_DRY
    from control_loop.references import make_scenario
    from control_loop.sensors import IdealSensor
    from control_loop.simulate import MeasurementFaults, simulate
    from control_loop.timing import CAMERA_TIMING

    cv2.setNumThreads(1)
    params = PAPER_DRY if friction else PAPER
    ss = np.random.SeedSequence(seed).spawn(2)
    rng_s = np.random.default_rng(ss[0])
    lat = CAMERA_TIMING.latency_s if timing == "camera" else 0.0
    if sensor == "camera":
        sens = CameraSensor(rng=rng_s, plant=params, latency_s=lat)
    else:
        sens = IdealSensor(sigma_m, rng_s, latency_s=lat)
    if kind in HYBRIDS:
        ctrl = _hybrid(kind)
    else:
        ctrl = build_controller(kind, u_limit_N=params.u_max_N,
                                latency_samples=sens.latency_s / params.Ts_s)
    faults = MeasurementFaults(drop_probability=drop, outlier_probability=outliers,
                               extra_latency_samples=extra)
    log = simulate(ctrl, make_scenario("square", duration_s), sens, np.random.default_rng(ss[1]),
                   params=params, faults=faults, motor=BW500_MOTOR if timing == "camera" else None)
    m = log_metrics(log)
    est = getattr(ctrl.estimator, "estimate", None)
    e = est() if est is not None else None
    ident = ((e.extra_samples, e.first_switch_s, e.settled_s) if e is not None
             else (float("nan"),) * 3)
    return tuple(float(getattr(m, f)) for f in FIELDS[:7]) + tuple(float(v) for v in ident)


def _one_thread_each() -> None:
    """A worker's renderers draw on its own thread (``Renderer(threads=None)`` takes numba's
    thread count): the workers already fill the cores, and threads of their own would only
    wait for each other."""
    import numba

    numba.set_num_threads(1)


def _job(args):
    kind, seed, kw = args
    return run_case(kind, seed, **kw)


def run_rows(cases, controllers, seeds, jobs: int) -> dict:
    """``{(case label, controller): [figures per seed]}``, the runs spread over ``jobs``
    processes (1: in this process, one after the other)."""
    tasks = [(label, kind, seed, kw) for label, kw in cases for kind in controllers for seed in seeds]
    args = [(kind, seed, kw) for _, kind, seed, kw in tasks]
    if jobs <= 1:
        results = [_job(a) for a in args]
    else:
        # spawned, not forked: a fork of a process whose libraries run threads (BLAS,
        # OpenCV) can deadlock in the child
        with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_one_thread_each) as ex:
            results = list(ex.map(_job, args, chunksize=1))
    out: dict = {}
    for (label, kind, _, _), res in zip(tasks, results):
        out.setdefault((label, kind), []).append(res)
    return out


def _fmt(values, scale=1.0, fmt="{:.1f}", never: bool = False) -> str:
    v = np.asarray(values, float) * scale
    nan = int(np.sum(np.isnan(v)))
    if nan == len(v):
        return "never" if never else "n/a"
    s = f"{fmt.format(np.nanmedian(v))} [{fmt.format(np.nanmin(v))}-{fmt.format(np.nanmax(v))}]"
    return s + (f" {nan} {'never' if never else 'n/a'}" if nan else "")


def format_rows(results: dict, n_seeds: int) -> str:
    hdr = (f"{'case':<22} {'controller':<15} {'overshoot %':>19} {'start-up os %':>19} "
           f"{'settling s':>25} {'limit cycle mm':>20} {'chatter N':>18} {'control RMS N':>18} "
           f"{'lost':>6}  {'latency id':<10}")
    lines = [hdr, "-" * len(hdr)]
    for (label, kind), runs in results.items():
        r = np.asarray(runs, float)
        lines.append(
            f"{label:<22} {kind:<15} {_fmt(r[:, 0]):>19} {_fmt(r[:, 1]):>19} "
            f"{_fmt(r[:, 2], fmt='{:.2f}', never=True):>25} {_fmt(r[:, 3], 1e3):>20} "
            f"{_fmt(r[:, 4], fmt='{:.2f}'):>18} {_fmt(r[:, 5], fmt='{:.2f}'):>18} "
            f"{int(np.sum(r[:, 6])):>3d}/{n_seeds}  {identification_cell(r[:, 7:10])}")
    return "\n".join(lines)


def identification_cell(r: np.ndarray) -> str:
    """The identified extra latency (samples, how many seeds each) and when: the first switch
    away from the nominal filter and the switch to the final one (median [min-max] s)."""
    extra = r[:, 0]
    if np.all(np.isnan(extra)):
        return "-"
    vals, counts = np.unique(np.round(extra[np.isfinite(extra)], 2), return_counts=True)
    found = " ".join(f"{v:+g}x{c}" for v, c in zip(vals, counts))
    moved = np.isfinite(r[:, 1])
    if not np.any(moved):
        return f"{found} (no switch)"
    return (f"{found}; first {_fmt(r[moved, 1], fmt='{:.2f}')} s, final "
            f"{_fmt(r[moved, 2], fmt='{:.2f}')} s ({int(np.sum(moved))} switched)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=8, help="seeds 0..N-1 (default 8)")
    ap.add_argument("--camera", action="store_true",
                    help="the camera-in-the-loop rows (about 4 s per run and core)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="worker processes (default: the machine's cores)")
    ap.add_argument("--check-serial", action="store_true",
                    help="also run the first case serially and check every figure is identical")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS),
                    help=f"comma-separated (default {','.join(CONTROLLERS)})")
    ap.add_argument("--cases", default=None,
                    help="run only the cases whose label contains one of these comma-separated "
                         "words (e.g. 'faults,+1'; default: all)")
    ap.add_argument("--swap", action="store_true",
                    help="instead: the paper's two controllers and their gain/estimator swaps "
                         "under the paper's timing (no latency, ideal force), ideal sensor "
                         "0.1 mm and 0.03 mm, dry friction: the root cause of 'LQG/LTR "
                         "limit-cycles less' not reproducing (docs/PAPER.md)")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.jobs < 1:
        ap.error("--seeds and --jobs must be >= 1")
    controllers = tuple(c for c in args.controllers.split(",") if c)
    cases = list(IDEAL_CASES) + (list(CAMERA_CASES) if args.camera else [IDEAL_FAULTS])
    if args.swap:
        controllers = ("pole-placement", "lqg-ltr") + HYBRIDS
        cases = [("paper timing, 0.1 mm", dict(friction=True, sensor="ideal", sigma_m=0.1e-3,
                                               timing="paper")),
                 ("paper timing, 0.03 mm", dict(friction=True, sensor="ideal", sigma_m=0.03e-3,
                                                timing="paper"))]
    if args.cases:
        words = [w.strip() for w in args.cases.split(",") if w.strip()]
        cases = [c for c in cases if any(w in c[0] for w in words)]
        if not cases:
            ap.error(f"--cases {args.cases!r} matches none of the cases")
    seeds = range(args.seeds)
    t0 = time.perf_counter()
    timing = ("the paper's timing (no latency, ideal force source)" if args.swap else
              "camera latency 27 ms (modelled), motor 10 ms lag")
    print(f"square wave +/-0.1 m, 40 s, seeds 0-{args.seeds - 1}, {timing}: median [min-max]; "
          f"{args.jobs} processes")
    results = run_rows(cases, controllers, seeds, args.jobs)
    print(format_rows(results, args.seeds))
    wall = time.perf_counter() - t0
    print(f"\n{wall:.0f} s wall clock. Goals (camera rows, camera-lqg): dry friction limit "
          f"cycle <= 5 mm, full-step overshoot <= 10%, settling <= 4 s, chatter <= 0.5 N; no "
          f"friction settling <= 3 s, overshoot <= 5%; faults 0/8 lost, limit cycle <= 15 mm")
    if args.check_serial:
        first = cases[:1]
        t1 = time.perf_counter()
        serial = run_rows(first, controllers, seeds, 1)
        ts = time.perf_counter() - t1
        same = all(np.array_equal(np.asarray(serial[k]), np.asarray(results[k]), equal_nan=True)
                   for k in serial)
        print(f"--check-serial: {first[0][0]} rows run again in one process ({ts:.0f} s): "
              f"{'identical, every figure' if same else 'DIFFERENT'}")
        if not same:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
