"""Speed of the ball sensor on VGA frames, compiled kernels and numpy reference, beside OpenCV's
SimpleBlobDetector in the same run.

Frames: ``--frames`` rendered frames (``vision.synthetic.render``, default rig, 640 x 480, shot
noise) of a ball rolling along a beam that tilts. Timed per frame, each row on every frame:

* ``find_ball`` full frame: :func:`vision.detector.find_ball` on the whole image;
* sensor, lost: ``BallSensor.measure`` after ``reset()`` (beam angle scan + band search);
* sensor, tracking: ``BallSensor.measure`` frame after frame (beam angle measured in the image);
* sensor, tracking, angle from an encoder (the ball alone);
* (printed after the table) the two tracking rows with and without the tracked frame's fast path
  (``vision.fast_track``; without it the general path's Python runs around the same kernels),
  two sensors measuring each frame in turn; and the full frame with and without its fast path
  (``vision.fast_search``), each frame searched both ways, which first alternating;
* SimpleBlobDetector on the whole image (bright blobs, area and circularity filters set from
  the expected radius), the usual script's detector.

Each of ours twice: ``[compiled]`` (the numba kernels, ``SensorParams(kernels="compiled")``, the
default; ``find_ball`` inside ``use_kernels("compiled")``) and ``[numpy]`` (the reference). The
kernels are loaded (or compiled, on an install's first run) before any timing. Everything runs on
one thread (``cv2.setNumThreads(1)``, the BLAS limited to one thread before numpy loads), so that
neither side gains from the other core. The machine may be shared: each frame is timed in wall
time and in this thread's CPU time; medians of the CPU time are what the ratios use (``SBD/this``:
SimpleBlobDetector's median over the row's; ``numpy/this``: the reference's over the compiled
one's), p99 (wall) shows the hiccups.
Run: ``python benchmarks/bench_vision_speed.py [--frames 200]``.
"""
from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")     # before numpy is imported

import argparse
import math
import platform
import sys
import time
from dataclasses import replace

import cv2
import numpy as np

import vision.detector as detector_mod
from vision.detector import find_ball
from vision.kernels import TRACK_KERNELS, use_kernels
import vision.sensor as sensor_mod
from vision.sensor import BallSensor, SensorParams
from vision.synthetic.render import Renderer, SceneState, default_rig
from vision.types import Frame, Status


def _sbd(r: float):
    p = cv2.SimpleBlobDetector_Params()
    p.blobColor = 255
    p.minThreshold, p.maxThreshold, p.thresholdStep = 10, 250, 10
    p.filterByArea = True
    p.minArea, p.maxArea = 0.3 * math.pi * r * r, 3.0 * math.pi * r * r
    p.filterByCircularity, p.minCircularity = True, 0.6
    p.filterByConvexity = p.filterByInertia = False
    return cv2.SimpleBlobDetector_create(p)


def _time(fn, frames) -> tuple[np.ndarray, np.ndarray, list]:
    out, wall, cpu = [], [], []
    for f in frames:
        c0, t0 = time.thread_time(), time.perf_counter()
        out.append(fn(f))
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return 1e3 * np.asarray(wall), 1e3 * np.asarray(cpu), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=4)
    a = ap.parse_args(argv)
    cv2.setNumThreads(1)
    load0 = os.getloadavg()[0]
    rig = default_rig()
    ren = Renderer(rig, rng=np.random.default_rng(a.seed))
    n = a.frames
    frames, truth = [], []
    for i in range(n):
        t = 0.05 * i
        p = 0.49 + 0.35 * math.sin(0.6 * t)
        ang = 0.12 * math.sin(0.9 * t)
        img, gt = ren.render(SceneState(t, p, ang, velocity_mps=0.21 * math.cos(0.6 * t),
                                        beam_rate_radps=0.108 * math.cos(0.9 * t)))
        frames.append(Frame(img, t, i))
        truth.append(gt)
    t_load = time.perf_counter()
    TRACK_KERNELS.load()
    t_load = time.perf_counter() - t_load
    enc_rig = replace(rig, detection=replace(rig.detection, beam_angle_source="encoder"))
    st = rig.detection
    rows = []
    results = {}
    general = {}
    for kind in ("compiled", "numpy"):
        sensor = BallSensor(rig, SensorParams(kernels=kind))
        r = sensor.radius_px

        def full(f, r=r):
            with use_kernels(kind):
                return find_ball(f.image, st, radius_px=r)

        wall, cpu, dets = _time(full, frames)
        rows.append((f"find_ball, full frame [{kind}]", wall, cpu, sum(d.status is Status.OK for d in dets), kind))
        results[("full", kind)] = [(d.x_px, d.y_px) for d in dets]

        def lost(f, sensor=sensor):
            sensor.reset()
            return sensor.measure(f)

        wall, cpu, out = _time(lost, frames)
        rows.append((f"sensor, lost [{kind}]", wall, cpu, sum(m.status is Status.OK for _, m in out), kind))
        sensor.reset()
        wall, cpu, out = _time(lambda f: sensor.measure(f), frames)
        rows.append((f"sensor, tracking [{kind}]", wall, cpu, sum(m.status is Status.OK for _, m in out), kind))
        results[("track", kind)] = [m.position_m for _, m in out]
        s2 = BallSensor(enc_rig, SensorParams(kernels=kind))
        wall, cpu, out = _time(lambda f: s2.measure(f, truth[f.index].beam_angle_rad), frames)
        rows.append((f"sensor, tracking, encoder [{kind}]", wall, cpu, sum(m.status is Status.OK for _, m in out),
                     kind))
        if kind == "compiled":
            # with and without the tracked frame's fast path (vision.fast_track), interleaved frame
            # by frame so that both see the machine alike
            fast = sensor_mod.track_fast
            for label, rg, angle in (("", rig, False), (", encoder", enc_rig, True)):
                sa, sb = BallSensor(rg, SensorParams(kernels=kind)), BallSensor(rg, SensorParams(kernels=kind))
                ta, tb = [], []
                for f in frames:
                    enc = truth[f.index].beam_angle_rad if angle else None
                    c0 = time.thread_time()
                    sa.measure(f, enc)
                    c1 = time.thread_time()
                    sensor_mod.track_fast = lambda *a: None
                    try:
                        sb.measure(f, enc)
                    finally:
                        sensor_mod.track_fast = fast
                    ta.append(c1 - c0)
                    tb.append(time.thread_time() - c1)
                general[label] = (1e3 * float(np.median(ta[1:])), 1e3 * float(np.median(tb[1:])))
            # the full-frame search with and without its fast path (vision.fast_search), frame by
            # frame, which one first alternating (the second reads a frame the first brought in)
            search = detector_mod.search_fast
            ta, tb = [], []
            with use_kernels(kind):
                for f in frames:
                    for fast_first in ((True, False) if f.index % 2 == 0 else (False, True)):
                        if not fast_first:
                            detector_mod.search_fast = lambda *a: None
                        try:
                            c0 = time.thread_time()
                            find_ball(f.image, st, radius_px=r)
                            (ta if fast_first else tb).append(time.thread_time() - c0)
                        finally:
                            detector_mod.search_fast = search
            general["full"] = (1e3 * float(np.median(ta)), 1e3 * float(np.median(tb)))

    sbd = _sbd(BallSensor(rig, SensorParams(kernels="numpy")).radius_px)
    wall_sbd, cpu_sbd, kps = _time(lambda f: sbd.detect(f.image), frames)
    rows.append(("SimpleBlobDetector, full frame", wall_sbd, cpu_sbd, sum(len(k) > 0 for k in kps), ""))

    med_sbd = float(np.median(cpu_sbd))
    ref = {name.replace("[numpy]", ""): float(np.median(cpu)) for name, _, cpu, _, kind in rows if kind == "numpy"}
    print(f"{n} VGA frames ({rig.camera.width_px}x{rig.camera.height_px}), python {platform.python_version()}, "
          f"OpenCV {cv2.__version__} ({cv2.getNumThreads()} thread), numpy {np.__version__}, {platform.machine()}, "
          f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    how = (f"compiled in {TRACK_KERNELS.compile_time_s:.1f} s" if TRACK_KERNELS.compile_time_s > 0
           else "loaded from numba's cache")
    print(f"the vision's kernels: {how} ({t_load:.2f} s)")
    hdr = (f"{'method':<38} {'median ms':>9} {'p99 ms':>8} {'cpu ms':>8} {'SBD/this':>9} {'numpy/this':>10} "
           f"{'found':>8}")
    print(hdr)
    print("-" * len(hdr))
    for name, wall, cpu, found, kind in rows:
        med = float(np.median(cpu))
        sp = f"{ref[name.replace('[compiled]', '')] / med:10.1f}" if kind == "compiled" else f"{'':>10}"
        print(f"{name:<38} {np.median(wall):9.3f} {np.percentile(wall, 99):8.3f} {med:8.3f} {med_sbd / med:9.1f} "
              f"{sp} {found:>4}/{n}")
    dxy = max(math.hypot(p[0] - q[0], p[1] - q[1]) for p, q in zip(results[("full", "compiled")], results[("full", "numpy")])
              if math.isfinite(p[0]) or math.isfinite(q[0]))
    dpos = max(abs(p - q) for p, q in zip(results[("track", "compiled")], results[("track", "numpy")])
               if math.isfinite(p) or math.isfinite(q))
    print(f"compiled vs numpy on these frames: full-frame centres within {dxy:.1e} px, tracked positions "
          f"within {dpos:.1e} m")
    (fa, ga), (fe, ge) = general[""], general[", encoder"]
    print(f"tracking with / without the tracked frame's fast path (vision.fast_track; without: the general "
          f"path's Python around the same kernels), interleaved frame by frame: {fa:.3f} / {ga:.3f} ms, "
          f"encoder {fe:.3f} / {ge:.3f} ms")
    fa, ga = general["full"]
    print(f"full frame with / without its fast path (vision.fast_search; without: the general path's Python "
          f"around the same kernels), frame by frame, the order alternating: {fa:.3f} / {ga:.3f} ms")
    med = {name: float(np.median(cpu)) for name, _, cpu, _, _ in rows}
    goals = [("tracking, image angle <= 0.1 ms", med["sensor, tracking [compiled]"] <= 0.1),
             ("tracking, encoder <= 0.07 ms", med["sensor, tracking, encoder [compiled]"] <= 0.07),
             ("full frame <= 0.3 ms", med["find_ball, full frame [compiled]"] <= 0.3),
             (">= 10x SimpleBlobDetector, tracking", med_sbd / med["sensor, tracking [compiled]"] >= 10),
             (">= 10x SimpleBlobDetector, full frame", med_sbd / med["find_ball, full frame [compiled]"] >= 10)]
    print("goals (CPU medians): " + "; ".join(f"{g}: {'met' if ok else 'NOT met'}" for g, ok in goals))
    return 0


if __name__ == "__main__":
    sys.exit(main())
