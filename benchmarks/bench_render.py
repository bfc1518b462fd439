"""Milliseconds per VGA frame: the synthetic camera vs a plain 4x4-supersampled drawing.

Run: ``/tmp/venv/bin/python benchmarks/bench_render.py [--frames N]``. One OpenCV thread (the
target is one core). Both renderers draw the same trajectory (a closed-loop-like motion: ball
and beam moving, so motion blur is active) and end with noise and 8-bit quantisation:

* ``ballbeam Renderer``: the package's renderer with its defaults (what the loop uses).
* ``plain 4x4 supersampled``: per frame, a copy of the cached background at 4x4 resolution, the
  beam with ``cv2.fillPoly`` and the ball with ``cv2.circle`` on it, ``cv2.resize(INTER_AREA)``
  down to VGA, fresh Gaussian noise (one normal per pixel) and rounding. No shading, no blur,
  no lens distortion of the shapes: a lower bound for the straightforward way. The ratio is to
  this row; a "no noise" row shows what the drawing alone costs.
"""
from __future__ import annotations

import argparse
import time

import cv2
import numpy as np


def _trajectory(n: int):
    from vision.synthetic.render import SceneState

    t = np.arange(n) * 0.05
    x = 0.49 + 0.1 * np.sign(np.sin(2 * np.pi * t / 20)) * (1 - np.exp(-(t % 10)))
    v = np.gradient(x, 0.05) + 0.15 * np.cos(3 * t)
    a = 0.05 * np.sin(1.3 * t)
    w = 0.05 * 1.3 * np.cos(1.3 * t) + 0.3 * np.sin(5 * t)
    return [SceneState(float(ti), float(xi), float(ai), float(vi), float(wi))
            for ti, xi, ai, vi, wi in zip(t, x, a, v, w)]


class PlainSupersampled:
    """The straightforward renderer the package's one is compared with."""

    def __init__(self, rig, background: np.ndarray, rng: np.random.Generator, ss: int = 4,
                 noise: bool = True):
        from vision.synthetic.scene import beam_to_rig, project_rig

        self.rig, self.rng, self.ss, self.noise = rig, rng, ss, noise
        H, W = background.shape
        self.big = cv2.resize(background, (W * ss, H * ss), interpolation=cv2.INTER_NEAREST)
        self._beam_to_rig, self._project = beam_to_rig, project_rig
        self.size = (W, H)

    def render(self, state):
        from calibration.beam_map import position_to_plane

        ss, rig = self.ss, self.rig
        canvas = self.big.copy()
        b = rig.beam
        u0, u1 = -b.pivot_from_left_m, b.length_m - b.pivot_from_left_m
        quad = self._beam_to_rig([u0, u1, u1, u0], [0.0, 0.0, -0.03, -0.03], 0.02, state.beam_angle_rad)
        img = self._project(rig, quad)
        pts = np.round((img + 0.5) * ss * 16 - 8).astype(np.int32)
        cv2.fillPoly(canvas, [pts], 40, lineType=cv2.LINE_8, shift=4)
        XY = position_to_plane(rig, [state.position_m], state.beam_angle_rad)
        c = self._project(rig, np.column_stack([XY, [0.0]]))[0]
        cc = tuple(int(v) for v in np.round((c + 0.5) * ss * 16 - 8))
        cv2.circle(canvas, cc, int(round(rig.detection.ball_radius_px * ss * 16)), 230, -1, cv2.LINE_8, 4)
        small = cv2.resize(canvas, self.size, interpolation=cv2.INTER_AREA)
        if not self.noise:
            return small
        small = small.astype(np.float32)
        small += self.rng.standard_normal(small.shape, dtype=np.float32) * 2.0
        return np.clip(small + 0.5, 0, 255).astype(np.uint8)


def _time(fn, states, warmup: int = 20) -> np.ndarray:
    for s in states[:warmup]:
        fn(s)
    out = np.empty(len(states))
    for k, s in enumerate(states):
        t0 = time.perf_counter()
        fn(s)
        out[k] = time.perf_counter() - t0
    return out * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    from vision.synthetic.render import Renderer, default_rig

    rig = default_rig()
    states = _trajectory(args.frames)
    ours = Renderer(rig, rng=np.random.default_rng(args.seed))
    still = [type(s)(s.t_s, s.position_m, s.beam_angle_rad) for s in states]
    bg = ours.render(states[0])[0]
    plain = PlainSupersampled(rig, bg, np.random.default_rng(args.seed))
    plain_nn = PlainSupersampled(rig, bg, np.random.default_rng(args.seed), noise=False)
    rows = [
        ("ballbeam Renderer, moving (blur on)", _time(lambda s: ours.render(s), states)),
        ("ballbeam Renderer, at rest", _time(lambda s: ours.render(s), still)),
        ("plain 4x4 supersampled, no noise", _time(plain_nn.render, states)),
        ("plain 4x4 supersampled", _time(plain.render, states)),
    ]
    ref = np.median(rows[-1][1])
    print(f"VGA {rig.camera.width_px}x{rig.camera.height_px}, {args.frames} frames, 1 OpenCV thread")
    print(f"{'renderer':40s} {'median ms':>10s} {'p99 ms':>8s} {'ratio to plain':>15s}")
    for name, ms in rows:
        med = np.median(ms)
        print(f"{name:40s} {med:10.3f} {np.percentile(ms, 99):8.3f} {med / ref:15.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
