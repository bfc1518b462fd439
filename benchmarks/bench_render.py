"""Milliseconds per VGA frame: the compiled renderer, its numpy reference, and a plain 4x4
supersampled drawing, timed in the same run; their agreement, the noise's statistics, and what
a compiled frame spends its time on.

Run: ``python benchmarks/bench_render.py [--frames N]``. One OpenCV thread. All renderers draw the same trajectory (a closed-loop-like motion: ball and beam moving,
so motion blur is active; "at rest": the same states without velocities) and end with noise
and 8-bit quantisation:

* ``compiled``: ``Renderer`` with its defaults (numba kernels, fresh noise every frame, the
  raster pass on numba's threads: the machine's cores, here 2): what the loop uses.
  ``compiled, 1 thread``: ``threads=1``, the whole frame in the calling thread (the goal of
  0.4 ms was set for one core). ``compiled, noise bank``: the option ``noise_source="bank"``.
* ``numpy reference``: ``Renderer(kernels="numpy")``, the implementation the kernels are tested
  against (same frames, see the agreement line).
* ``plain 4x4 supersampled``: per frame, a copy of the cached background at 4x4 resolution, the
  beam with ``cv2.fillPoly`` and the ball with ``cv2.circle`` on it, ``cv2.resize(INTER_AREA)``
  down to VGA, fresh Gaussian noise (one normal per pixel) and rounding. No shading, no blur,
  no lens distortion of the shapes: a lower bound for the straightforward way. The ratio is to
  this row; a "no noise" row shows what the drawing alone costs. It runs on one thread:
  compare it with the ``1 thread`` row for like with like.

Times are medians and 99th percentiles of wall time per frame (``cpu``: the calling thread's
CPU time, which leaves out time the scheduler gave to other processes; with the raster pass on
two threads it is about the wall time: the calling thread draws half the rows and waits for the
other half); the rows are timed in
interleaved slices so that each samples the whole run's load; the machine is shared, so
compare ratios within one run. The kernels' start-up (compiled or loaded from numba's cache)
is reported first.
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


def _time(fn, states, warmup: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Wall and thread-CPU milliseconds per call."""
    for s in states[:warmup]:
        fn(s)
    wall, cpu = np.empty(len(states)), np.empty(len(states))
    for k, s in enumerate(states):
        c0 = time.thread_time_ns()
        t0 = time.perf_counter()
        fn(s)
        wall[k] = time.perf_counter() - t0
        cpu[k] = (time.thread_time_ns() - c0) * 1e-9
    return wall * 1e3, cpu * 1e3


def _time_rows(rows: list[tuple[str, object, list]], chunks: int) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Time every row over all its states, in ``chunks`` interleaved slices (row 1 slice 1, row
    2 slice 1, ..., row 1 slice 2, ...) so that every row samples the whole run's load on a
    shared machine; 3 warm-up frames per slice (caches after switching renderers)."""
    out = {name: ([], []) for name, _, _ in rows}
    for c in range(chunks):
        for name, fn, states in rows:
            sl = states[c::chunks]
            w, u = _time(fn, sl, warmup=3)
            out[name][0].append(w)
            out[name][1].append(u)
    return [(name, np.concatenate(out[name][0]), np.concatenate(out[name][1])) for name, _, _ in rows]


def _agreement(rig, states, seed: int) -> tuple[int, int, int, int]:
    """Compiled vs reference on the same frames: (pixels differing, max |DN|, frames, truths equal)."""
    from vision.synthetic.render import Renderer

    a = Renderer(rig, rng=np.random.default_rng(seed))
    b = Renderer(rig, rng=np.random.default_rng(seed), kernels="numpy")
    ndiff, dmax, same_truth = 0, 0, 0
    for s in states:
        ia, ta = a.render(s)
        ib, tb = b.render(s)
        d = np.abs(ia.astype(np.int16) - ib)
        ndiff += int(np.count_nonzero(d))
        dmax = max(dmax, int(d.max()))
        same_truth += repr(ta) == repr(tb)
    return ndiff, dmax, len(states), same_truth


def _noise_stats(rig, source: str, seed: int, n: int = 6) -> dict:
    """The temporal noise of a flat grey scene (no falloff, no fixed pattern, no ball)."""
    from dataclasses import replace

    from vision.synthetic.render import ImageFaults, Photometry, Renderer, SceneParams, SceneState

    p = replace(Photometry(), prnu=0.0, lens_falloff=0.0)
    scene = SceneParams(flat_background=0.3, draw_beam=False, draw_stand=False)
    r = Renderer(rig, p, rng=np.random.default_rng(seed), scene=scene, noise_source=source)
    f = np.stack([r.render(SceneState(0.0, 0.49, 0.0), ImageFaults(no_ball=True))[0] for _ in range(n)])
    res = f.astype(np.float64) - f.mean()
    lag1 = np.mean([np.corrcoef(x[:, 1:].ravel(), x[:, :-1].ravel())[0, 1] for x in res])
    succ = np.mean([np.corrcoef(x.ravel(), y.ravel())[0, 1] for x, y in zip(res[:-1], res[1:])])
    # the largest correlation of two frames' fields over all shifts along the raster (circular,
    # by FFT): a bank's frames are shifted copies of each other
    best = []
    for x, y in zip(res[:-1], res[1:]):
        a, b = x.ravel(), y.ravel()
        cc = np.fft.irfft(np.fft.rfft(a) * np.conj(np.fft.rfft(b)), len(a)) / (len(a) * a.std() * b.std())
        best.append(np.max(np.abs(cc)))
    return {"std": res.std(), "lag1": lag1, "successive": succ, "max_shift": float(np.max(best))}


def _profile(ren, states) -> list[tuple[str, float]]:
    """Where a compiled frame's time goes (medians, ms): the whole render, the kernel alone, the
    kernel without the beam and without the ball's rectangle (what remains: the noise and
    quantisation pass), and the Python geometry and truth around it."""
    from vision.synthetic.render import ImageFaults

    fl = ImageFaults()
    st = ren._static(1.0)
    noise = ren._draw_noise()
    pre = []
    for s in states:
        _, tau_b, tau_m = ren._sub_instants(s, ren.photometry.exposure_s)
        centres_all, proj, _, radius_px = ren._ball_geometry(s, tau_b)
        rect, centres, _ = ren._dynamic_rect(fl, centres_all, proj, radius_px)
        pre.append((s.beam_angle_rad + s.beam_rate_radps * tau_m, rect, centres))
    variants = [
        lambda i: ren.render(states[i]),
        lambda i: ren._frame_compiled(st, pre[i][0], pre[i][1], pre[i][2], 1.0, noise, None, fl),
        lambda i: ren._frame_compiled(st, None, pre[i][1], pre[i][2], 1.0, noise, None, fl),
        lambda i: ren._frame_compiled(st, None, None, pre[i][2], 1.0, noise, None, fl),
    ]
    # interleaved, frame by frame, so that every variant sees the same load on a shared machine
    ms = np.empty((len(variants), len(states)))
    for i in range(len(states)):
        for v, fn in enumerate(variants):
            t0 = time.perf_counter()
            fn(i)
            ms[v, i] = (time.perf_counter() - t0) * 1e3
    whole, kern, no_beam, base = np.median(ms, axis=1)
    return [("whole render()", whole), ("  Python around the kernel (geometry, truth)", whole - kern),
            ("  kernel: noise + quantisation pass (no beam, no ball)", base),
            ("  kernel: + the ball's rectangle", no_beam - base),
            ("  kernel: + the beam (geometry and strip)", kern - no_beam)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--chunks", type=int, default=10, help="interleaved slices per row (see _time_rows)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    t0 = time.perf_counter()
    from vision.synthetic.render import KERNELS, Renderer, default_rig

    rig = default_rig()
    ours = Renderer(rig, rng=np.random.default_rng(args.seed))
    t_first = time.perf_counter() - t0
    how = f"compiled in {KERNELS.compile_time_s:.1f} s" if KERNELS.compile_time_s > 0 else "loaded from numba's cache"
    print(f"kernels: {how}; import + kernel load {KERNELS.load_time_s:.2f} s; "
          f"first renderer built {t_first:.2f} s after start")
    states = _trajectory(args.frames)
    still = [type(s)(s.t_s, s.position_m, s.beam_angle_rad) for s in states]
    one = Renderer(rig, rng=np.random.default_rng(args.seed), threads=1)
    bank = Renderer(rig, rng=np.random.default_rng(args.seed), noise_source="bank")
    ref = Renderer(rig, rng=np.random.default_rng(args.seed), kernels="numpy")
    bg = ours.render(states[0])[0]
    plain = PlainSupersampled(rig, bg, np.random.default_rng(args.seed))
    plain_nn = PlainSupersampled(rig, bg, np.random.default_rng(args.seed), noise=False)
    ref_states = states[:max(200, args.frames // 3)]       # the reference is ~40x slower
    rows = _time_rows([
        ("compiled, moving (blur on)", ours.render, states),
        ("compiled, at rest", ours.render, still),
        ("compiled, 1 thread, moving", one.render, states),
        ("compiled, noise bank, moving", bank.render, states),
        ("numpy reference, moving", ref.render, ref_states),
        ("numpy reference, at rest", ref.render, still[:len(ref_states)]),
        ("plain 4x4 supersampled, no noise", plain_nn.render, states),
        ("plain 4x4 supersampled", plain.render, states),
    ], args.chunks)
    rows = [(name, (w, u)) for name, w, u in rows]
    ref_ms = np.median(rows[-1][1][0])
    comp_ms = np.median(rows[0][1][0])
    print(f"\nVGA {rig.camera.width_px}x{rig.camera.height_px}, {args.frames} frames a row ({len(ref_states)} for "
          f"the reference), rows interleaved in {args.chunks} slices, 1 OpenCV thread")
    print(f"{'renderer':36s} {'median ms':>10s} {'p99 ms':>8s} {'cpu ms':>8s} {'ratio to plain':>15s} {'to compiled':>12s}")
    for name, (wall, cpu) in rows:
        med = np.median(wall)
        print(f"{name:36s} {med:10.3f} {np.percentile(wall, 99):8.3f} {np.median(cpu):8.3f} "
              f"{med / ref_ms:15.3f} {med / comp_ms:12.2f}")
    one_ms = np.median(rows[2][1][0])
    print(f"goal: <= 0.4 ms per frame (compiled, moving): {'met' if comp_ms <= 0.4 else 'NOT met'} "
          f"({comp_ms:.3f} ms on {ours._bands} threads; {one_ms:.3f} ms on 1: "
          f"{'met' if one_ms <= 0.4 else 'NOT met'})")

    nd, dm, nf, nt = _agreement(rig, states, args.seed + 1)
    print(f"\ncompiled vs numpy reference, {nf} frames: {nd} of {nf * bg.size} pixels differ "
          f"(max {dm} DN); ground truth identical in {nt}/{nf}")

    print("\nnoise of a flat grey scene (6 frames): fresh (default) vs bank (option)")
    print(f"{'source':8s} {'std DN':>8s} {'lag-1 corr':>11s} {'succ. frames':>13s} {'max over shifts':>16s}")
    for src in ("fresh", "bank"):
        s = _noise_stats(rig, src, args.seed)
        print(f"{src:8s} {s['std']:8.3f} {s['lag1']:11.4f} {s['successive']:13.4f} {s['max_shift']:16.4f}")
    print("(max over shifts: the largest |correlation| of two successive frames' noise over all "
          "shifts along the raster;\n 307 200 samples: ~0.01 by chance; a bank's frames are shifted "
          "copies: ~1)")

    print(f"\nwhere a compiled frame's time goes (medians, ms; each part timed on every frame, interleaved; "
          f"the raster pass on {ours._bands} threads)")
    for name, ms in _profile(ours, states):
        print(f"{name:56s} {ms:7.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
