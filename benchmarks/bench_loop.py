"""Vision-in-the-loop speed: simulated seconds per second, with the split per stage, compiled
kernels beside the reference in the same run.

Run: python benchmarks/bench_loop.py [--duration 20] [--controller camera-lqg] [--render-threads N]

The loop runs in one Python thread; the renderer's raster pass (noise and 8-bit output) runs in
bands of rows on numba's threads (``Renderer(threads=...)``: the machine's cores by default, here
2; OpenCV is limited to one thread). Stages per sample: render (the synthetic VGA frame, the
renderer's compiled kernels in every row), detect (vision.sensor.BallSensor), filter + control
(Kalman correct/predict + feedback), integrate (RK4, 10 substeps of the nonlinear plant with dry
friction and the motor's lag), and the rest of the loop. The loop as ``ballbeam demo`` runs it:
the camera's 27 ms latency (the plant integrated up to each exposure instant), the motor, dry
friction. Rows: ``[compiled]``: the vision's and the loop's kernels and the renderer on its
default threads (the defaults); ``[compiled, 1 thread]``: the same with the renderer in the
loop's thread; ``[reference]``: the vision's numpy path (``SensorParams(kernels="numpy")``) and
the loop's Python/filterpy path (``use_plant_kernels("numpy")``), i.e. the loop before the
kernels. Stages are wall time (a stage that waits for the renderer's threads counts its wait;
the machine may be shared: other jobs' time counts too); ``RT wall`` is simulated time over the
loop's wall time (the goal), ``cores`` the process's CPU time (all threads) over its wall time.
With the ideal sensor the two paths' logs agree to ~1e-13; with the camera they agree until a
last-bit difference flips a rendered pixel (printed). Last, the camera run's frames (400 of
them) are measured again by a fresh sensor, one frame after the other and with a frame
rendered between two: the vision's cost outside the loop, and what the renderer's passage
through the caches adds.
Goals: realtime factor >= 100 with the camera in the loop (0.5 ms per 50 ms sample), >= 1000
with the ideal sensor.
"""
from __future__ import annotations

import argparse
import os

# as the ballbeam command does (ballbeam.cli._one_blas_thread): OpenBLAS's spinning workers
# would take the core the renderer's second thread needs for the loop's first ~0.1 s
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import time
from contextlib import nullcontext


class _Clock:
    """Adds a callable's wall time to ``acc[key]``."""

    def __init__(self, acc: dict, key: str, fn):
        self.acc, self.key, self.fn = acc, key, fn

    def __call__(self, *a, **kw):
        c0 = time.perf_counter()
        try:
            return self.fn(*a, **kw)
        finally:
            self.acc[self.key] = self.acc.get(self.key, 0.0) + time.perf_counter() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--controller", default="camera-lqg",
                    choices=("camera-lqg", "lqg-ltr", "pole-placement"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--render-threads", type=int, default=None, metavar="N",
                    help="the renderer's threads in the [compiled] and [reference] rows (default: its "
                         "default, Renderer(threads=None))")
    args = ap.parse_args(argv)

    import cv2
    import numpy as np

    cv2.setNumThreads(1)
    import control_loop.simulate as simmod
    from ballbeam.camera_loop import CameraSensor
    from control_loop.compiled import PLANT_KERNELS, use_plant_kernels
    from control_loop.controllers import build_controller
    from control_loop.motor import BW500_MOTOR
    from control_loop.params import PAPER_DRY
    from control_loop.references import square_wave
    from control_loop.sensors import IdealSensor
    from control_loop.timing import CAMERA_TIMING
    from vision.kernels import TRACK_KERNELS
    from vision.sensor import BallSensor, SensorParams
    from vision.synthetic.render import SceneState
    from vision.types import Frame

    load0 = os.getloadavg()[0]
    from vision.synthetic.render import KERNELS as RENDER_KERNELS

    if args.render_threads is not None and args.render_threads < 1:
        ap.error("--render-threads must be >= 1")
    bands = args.render_threads or RENDER_KERNELS.load().default_bands()
    PLANT_KERNELS.load()
    TRACK_KERNELS.load()
    sc = square_wave(duration_s=args.duration)
    rows, logs = [], {}
    scenes, in_loop = [], []      # scenes of the camera run's frames and their vision's time, replayed below
    advance = simmod._advance
    for label in ("camera (VGA)", "ideal"):
        for kind in (("compiled", "compiled, 1 thread", "reference") if label != "ideal"
                     else ("compiled", "reference")):
            acc: dict = {}
            if label == "ideal":
                sensor = IdealSensor(0.11e-3, np.random.default_rng(args.seed),
                                     latency_s=CAMERA_TIMING.latency_s)
                sensor.measure = _Clock(acc, "sensor", sensor.measure)
            else:
                sensor = CameraSensor(rng=np.random.default_rng(args.seed),
                                      renderer_kwargs={"threads": 1 if kind == "compiled, 1 thread" else bands})
                if kind == "reference":
                    sensor.sensor = BallSensor(sensor.rig, SensorParams(kernels="numpy"))
                if kind == "compiled":
                    # the scenes of its first 400 frames kept, to render those frames again
                    # after the run (the same seed: the same frames) and time the vision on
                    # them replayed. Not the frames themselves: with every frame kept alive, each
                    # new one is rendered into memory fresh from the OS, whose first touch
                    # costs ~0.15-0.19 ms a frame (page faults), which the loop of
                    # ``ballbeam demo`` (frames dropped after use) does not pay
                    render = sensor.renderer.render

                    def keep_scene(state, *a, _r=render, **kw):
                        if len(scenes) < 400:
                            scenes.append(state)
                        return _r(state, *a, **kw)
                    sensor.renderer.render = keep_scene
                    measure = sensor.sensor.measure

                    def timed(frame, *a, _m=measure, **kw):
                        c0 = time.perf_counter()
                        out = _m(frame, *a, **kw)
                        if len(in_loop) < 400:
                            in_loop.append(time.perf_counter() - c0)
                        return out
                    sensor.sensor.measure = timed
                sensor.renderer.render = _Clock(acc, "render", sensor.renderer.render)
                sensor.sensor.measure = _Clock(acc, "detect", sensor.sensor.measure)
                sensor.measure = _Clock(acc, "sensor", sensor.measure)
            ctl = build_controller(args.controller, latency_samples=sensor.latency_s / PAPER_DRY.Ts_s)
            ctl.step = _Clock(acc, "control", ctl.step)
            simmod._advance = _Clock(acc, "integrate", advance)
            try:
                with use_plant_kernels("numpy") if kind == "reference" else nullcontext():
                    c0, t0 = time.process_time(), time.perf_counter()
                    log = simmod.simulate(ctl, sc, sensor, np.random.default_rng(args.seed + 1),
                                          params=PAPER_DRY, motor=BW500_MOTOR)
                    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
            finally:
                simmod._advance = advance
            n = len(log.t_s)
            logs[(label, kind)] = log
            render, detect = acc.get("render", 0.0), acc.get("detect", 0.0)
            other_sensor = acc["sensor"] - render - detect
            other = wall - acc["sensor"] - acc["control"] - acc["integrate"]
            rows.append((f"{label} [{kind}]", n, render / n, detect / n, other_sensor / n, acc["control"] / n,
                         acc["integrate"] / n, other / n, wall / n, cpu / wall, n * log.Ts_s / wall))
    hdr = (f"{'sensor':<26} {'samples':>7} {'render':>8} {'detect':>8} {'sens.oth':>8} {'filt+ctl':>8} "
           f"{'integr.':>8} {'loop oth':>8} {'total':>8} {'cores':>8} {'RT wall':>8}")
    print(f"ms per sample (Ts = 50 ms, wall time), renderer on {bands} threads, {args.controller}, dry friction, motor, "
          f"{CAMERA_TIMING.latency_s * 1e3:.0f} ms camera latency, {args.duration:g} s simulated")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r[0]:<26} {r[1]:>7d} " + " ".join(f"{v * 1e3:>8.3f}" for v in r[2:9])
              + f" {r[9]:>8.2f} {r[10]:>8.1f}")
    a, b = logs[("ideal", "compiled")], logs[("ideal", "reference")]
    print(f"ideal: compiled vs reference, states within {np.abs(a.state - b.state).max():.1e}, forces within "
          f"{np.abs(a.u_N - b.u_N).max():.1e} N, corrections {'equal' if (a.correction == b.correction).all() else 'DIFFER'}")
    a, b = logs[("camera (VGA)", "compiled")], logs[("camera (VGA)", "reference")]
    dz = np.abs(np.nan_to_num(a.z_m) - np.nan_to_num(b.z_m))
    k = int(np.argmax(dz > 1e-9)) if (dz > 1e-9).any() else len(dz)
    print(f"camera: the two runs measure the same positions (within {dz[:k].max() if k else 0.0:.1e} m) for the "
          f"first {k} samples, then part: a last-bit difference in the estimate (~1e-15 m in the rendered state) "
          f"flips a pixel's 8-bit rounding some frames later, and the loop with dry friction amplifies it; "
          f"per frame the two paths agree to ~1e-12 m (benchmarks/bench_vision_speed.py, tests)")
    # the same frames measured again one after the other (a fresh sensor, tracking), and with a
    # frame rendered between two: what the loop's surroundings cost the vision
    cam = CameraSensor(rng=np.random.default_rng(args.seed))
    kept = [Frame(cam.renderer.render(s)[0], s.t_s, k) for k, s in enumerate(scenes)]
    print(f"the camera run's vision on its first {len(kept)} frames: {1e3 * np.mean(in_loop):.3f} ms per frame "
          "in the loop")
    for between in (False, True):
        s2 = BallSensor(cam.rig)
        t_acc = 0.0
        for k, fr in enumerate(kept):
            if between:
                cam.renderer.render(SceneState(t_s=0.05 * k, position_m=0.3, beam_angle_rad=0.0))
            c0 = time.perf_counter()
            s2.measure(fr)
            t_acc += time.perf_counter() - c0
        what = "with a frame rendered between two" if between else "one after the other"
        print(f"  the same frames replayed by a fresh sensor, {what}: "
              f"{1e3 * t_acc / max(len(kept), 1):.3f} ms per frame")
    print(f"load average: {load0:.2f} -> {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    cam = rows[0][10]
    ideal = rows[3][10]
    print(f"goals (RT wall): camera in the loop >= 100: {'met' if cam >= 100 else 'NOT met'} ({cam:.0f}); "
          f"ideal sensor >= 1000: {'met' if ideal >= 1000 else 'NOT met'} ({ideal:.0f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
