"""Speed of the ball sensor on VGA frames, beside OpenCV's SimpleBlobDetector in the same run.

Frames: ``--frames`` rendered frames (``vision.synthetic.render``, default rig, 640 x 480, shot
noise) of a ball rolling along a beam that tilts. Timed per frame with ``time.perf_counter``:

* ``find_ball`` full frame: :func:`vision.detector.find_ball` on the whole image;
* sensor, lost: ``BallSensor.measure`` after ``reset()`` (beam angle scan + band search);
* sensor, tracking: ``BallSensor.measure`` frame after frame (beam angle measured in the image);
* sensor, tracking, angle from an encoder (the ball alone);
* SimpleBlobDetector on the whole image (bright blobs, area and circularity filters set from
  the expected radius), the usual script's detector.

Everything runs on one thread (``cv2.setNumThreads(1)``, and the BLAS limited to one thread
before numpy loads), so that neither side gains from the other core. The machine is shared
(2 cores); medians are what to compare, p99 shows the hiccups. The ratio column is the
median of SimpleBlobDetector in this same run over the row's median.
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

from vision.detector import find_ball
from vision.sensor import BallSensor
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


def _time(fn, frames) -> tuple[np.ndarray, list]:
    out, ts = [], []
    for f in frames:
        t0 = time.perf_counter()
        out.append(fn(f))
        ts.append(time.perf_counter() - t0)
    return 1e3 * np.asarray(ts), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=4)
    a = ap.parse_args(argv)
    cv2.setNumThreads(1)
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
    sensor = BallSensor(rig)
    r = sensor.radius_px
    st = rig.detection
    rows = []

    ms, dets = _time(lambda f: find_ball(f.image, st, radius_px=r), frames)
    rows.append(("find_ball, full frame", ms, sum(d.status is Status.OK for d in dets)))

    def lost(f):
        sensor.reset()
        return sensor.measure(f)[1]

    ms, ms_out = _time(lost, frames)
    rows.append(("sensor, lost (angle scan + band)", ms, sum(m.status is Status.OK for m in ms_out)))
    sensor.reset()
    ms, ms_out = _time(lambda f: sensor.measure(f)[1], frames)
    rows.append(("sensor, tracking", ms, sum(m.status is Status.OK for m in ms_out)))
    enc_rig = replace(rig, detection=replace(rig.detection, beam_angle_source="encoder"))
    s2 = BallSensor(enc_rig)
    ms, ms_out = _time(lambda f: s2.measure(f, truth[f.index].beam_angle_rad)[1], frames)
    rows.append(("sensor, tracking, encoder angle", ms, sum(m.status is Status.OK for m in ms_out)))
    sbd = _sbd(r)
    ms_sbd, kps = _time(lambda f: sbd.detect(f.image), frames)
    rows.append(("SimpleBlobDetector, full frame", ms_sbd, sum(len(k) > 0 for k in kps)))

    med_sbd = float(np.median(ms_sbd))
    print(f"{n} VGA frames ({rig.camera.width_px}x{rig.camera.height_px}), python {platform.python_version()}, "
          f"OpenCV {cv2.__version__} ({cv2.getNumThreads()} thread), numpy {np.__version__}, {platform.machine()}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    hdr = f"{'method':<34} {'median ms':>9} {'p99 ms':>8} {'SBD/this':>9} {'found':>7}"
    print(hdr)
    print("-" * len(hdr))
    for name, ms, found in rows:
        med = float(np.median(ms))
        print(f"{name:<34} {med:9.3f} {np.percentile(ms, 99):8.3f} {med_sbd / med:9.2f} {found:>4}/{n}")
    print("goals: full frame <= 0.5 ms, tracking <= 0.1 ms, >= 10x faster than SimpleBlobDetector")
    return 0


if __name__ == "__main__":
    sys.exit(main())
