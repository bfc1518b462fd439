"""The vision's compiled kernels against the numpy reference and against OpenCV, whose
arithmetic they reproduce; the kernel choice; numba only where a sensor is built.

What differs between the two paths, and why (measured on these frames): the order of a few
float64 sums (a loop against BLAS), the edge model's orthonormal bases (their own QR, and
``Q^T p`` from two sums per trial edge) and fused multiply-adds in the projections. That moves
centres by ~1e-10 px and positions by ~1e-12 m. Everything OpenCV computes (image samples, the
coarse copy, levels, components, moments, undistortion) is reproduced exactly.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from vision.beam_angle import beam_edges, measure_beam_angle
from vision.blobs import blobs_above, find_blobs
from vision.detector import find_ball
from vision.kernels import kernels_for, use_kernels
from vision.sensor import BallSensor, SensorParams
from vision.subpixel import profile_radius, refine_disc
from vision.synthetic.render import Renderer, SceneState, default_rig
from vision.threshold import binarize, coarse_levels
from vision.types import Frame, Status

ROOT = Path(__file__).resolve().parents[2]
#: the brief's bound for "the same result": far above rounding (~1e-10 px), far below anything
#: a wrong branch or a different sample would give (> 1e-3 px)
CENTRE_TOL_PX = 1e-6
POSITION_TOL_M = 1e-9


@pytest.fixture(scope="module")
def kern():
    return kernels_for("compiled")


@pytest.fixture(scope="module")
def sequence():
    """Rendered frames of a ball rolling on a tilting beam, with their truth (the speed benchmark's)."""
    rig = default_rig()
    ren = Renderer(rig, rng=np.random.default_rng(4))
    frames, truth = [], []
    for i in range(40):
        t = 0.05 * i
        st = SceneState(t, 0.49 + 0.35 * math.sin(0.6 * t), 0.12 * math.sin(0.9 * t),
                        velocity_mps=0.21 * math.cos(0.6 * t), beam_rate_radps=0.108 * math.cos(0.9 * t))
        img, gt = ren.render(st)
        frames.append(Frame(img, t, i))
        truth.append(gt)
    return rig, frames, truth


@pytest.mark.parametrize("border", [cv2.BORDER_REPLICATE, cv2.BORDER_CONSTANT])
def test_samples_are_cv2_remaps(kern, border):
    """The bilinear sampler gives cv2.remap's values exactly (OpenCV 5's float32 kernel: fused
    multiply-adds, ties to even), inside, across and outside the borders; non-square images."""
    rng = np.random.default_rng(1)
    for _ in range(60):
        H, W = (int(v) for v in rng.integers(3, 50, 2))
        img = rng.integers(0, 256, (H, W)).astype(np.uint8)
        mx = rng.uniform(-3, W + 2, (30, 37)).astype(np.float32)
        my = rng.uniform(-3, H + 2, (30, 37)).astype(np.float32)
        mx[::3] = np.round(mx[::3] * 4) / 4          # exact quarter pixels: ties in the rounding
        ref = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=border, borderValue=0)
        code = kern.BORDER_REPLICATE if border == cv2.BORDER_REPLICATE else kern.BORDER_CONSTANT
        assert np.array_equal(kern.sample_rows(img, mx, my, code), ref.astype(np.float64))


def test_undistortion_is_opencvs(kern):
    """Undistortion: cv2.undistortPoints' iteration (the camera's criteria), the same numbers
    (1e-12 px: the iteration's stop test could, at worst, take one step more or less)."""
    from vision.kernels import camera_arrays

    rig = default_rig()
    cam = camera_arrays(rig).camera
    pts = np.random.default_rng(2).uniform([-50, -40], [690, 520], (300, 2))
    ref = rig.camera.undistort_px(pts)
    got = np.array([kern.undistort(float(x), float(y), cam) for x, y in pts])
    assert np.abs(got - ref).max() < 1e-12


def test_refine_disc_matches_the_reference(sequence):
    """The sub-pixel fit, in every configuration the detector and the tracker use, from starts
    off the centre: the same fit (centres CENTRE_TOL_PX, radius and covariance relative 1e-9,
    ray counts and edge width equal)."""
    rig, frames, truth = sequence
    sensor = BallSensor(rig, SensorParams(kernels="numpy"))
    rng = np.random.default_rng(0)
    configs = [dict(), dict(iterations=2, edge_sigma_px=0.8, first_extra_px=2.0),
               dict(radius_prior_sigma=0.02, first_extra_px=5.0), dict(edge_sigma_px=1.15)]
    for f, gt in zip(frames[::4], truth[::4]):
        x0, y0 = gt.x_px + rng.normal(0, 1.5), gt.y_px + rng.normal(0, 1.5)
        r0 = sensor.radius_at(gt.x_px, gt.y_px)
        S = sensor.shape_at(gt.x_px, gt.y_px)
        for kw in configs:
            for shape in (None, S):
                a = refine_disc(f.image, x0, y0, r0, radius_prior_px=r0, shape_px2=shape, **kw)
                with use_kernels("compiled"):
                    b = refine_disc(f.image, x0, y0, r0, radius_prior_px=r0, shape_px2=shape, **kw)
                assert a.ok and b.ok
                assert math.hypot(a.x_px - b.x_px, a.y_px - b.y_px) < CENTRE_TOL_PX
                assert (a.rays_used, a.rays_total, a.edge_sigma_px) == (b.rays_used, b.rays_total, b.edge_sigma_px)
                for u, v in ((a.radius_px, b.radius_px), (a.radius_free_px, b.radius_free_px),
                             (a.contrast, b.contrast), (a.rms_px, b.rms_px)):
                    assert abs(u - v) <= 1e-9 * abs(u)
                assert np.allclose(a.cov_px2, b.cov_px2, rtol=1e-9, atol=0)
                pa = profile_radius(f.image, a.x_px, a.y_px, 0.5 * r0, 1.5 * r0)
                with use_kernels("compiled"):
                    pb = profile_radius(f.image, a.x_px, a.y_px, 0.5 * r0, 1.5 * r0)
                assert pa == pb            # (float32 arithmetic on whole grey levels: exact)


def test_refine_disc_fails_where_the_reference_fails():
    """No ball (a flat image) and a start outside the image: both paths fail."""
    flat = np.full((60, 80), 100, np.uint8)
    for x, y in ((40.0, 30.0), (-200.0, 30.0)):
        a = refine_disc(flat, x, y, 8.0)
        with use_kernels("compiled"):
            b = refine_disc(flat, x, y, 8.0)
        assert not a.ok and not b.ok


def test_beam_angle_matches_the_reference(sequence):
    """The beam-edge fit, with and without a prior and the ball's exclusion: the same angle
    (1e-12 rad: rounding only) and rows."""
    rig, frames, truth = sequence
    for f, gt in zip(frames[::5], truth[::5]):
        for prior, ex in ((gt.beam_angle_rad + 0.01, (gt.x_px, gt.y_px)), (None, None)):
            a = measure_beam_angle(f.image, rig, prior, exclude_xy=ex, exclude_radius_px=27.0)
            with use_kernels("compiled"):
                b = measure_beam_angle(f.image, rig, prior, exclude_xy=ex, exclude_radius_px=27.0)
            assert a.ok and b.ok
            assert abs(a.angle_rad - b.angle_rad) < 1e-12 and a.rows_used == b.rows_used
            assert abs(a.sigma_rad - b.sigma_rad) <= 1e-9 * a.sigma_rad
            assert abs(a.edge_offset_px - b.edge_offset_px) < 1e-9


@pytest.mark.parametrize("margin", [0.2, 0.6, 1.0, 1.4])
def test_a_narrow_search_band_gives_no_angle(sequence, margin):
    """Fewer than 3 derivative samples across the line (a band under 1.5 px): no angle, in both
    paths, instead of an IndexError (under ~0.3 px, found by a fuzz test) or a parabola through
    wrapped-around samples (1 px)."""
    rig, frames, truth = sequence
    r2 = replace(rig, detection=replace(rig.detection, search_margin_px=margin))
    for kind in ("numpy", "compiled"):
        with use_kernels(kind):
            for prior in (None, truth[0].beam_angle_rad):
                assert not measure_beam_angle(frames[0].image, r2, prior).ok
            assert beam_edges(frames[0].image, r2, truth[0].beam_angle_rad) == []


@pytest.mark.parametrize("source", ["image", "encoder"])
def test_sensor_matches_the_reference(sequence, source):
    """The tracker over a sequence (lost start, tracking, the beam angle from the image or the
    encoder): the same statuses, centres within CENTRE_TOL_PX, positions within POSITION_TOL_M,
    sigmas relative 1e-9."""
    rig, frames, truth = sequence
    if source == "encoder":
        rig = replace(rig, detection=replace(rig.detection, beam_angle_source="encoder"))
    out = {}
    for kind in ("numpy", "compiled"):
        s = BallSensor(rig, SensorParams(kernels=kind))
        out[kind] = [s.measure(f, gt.beam_angle_rad) for f, gt in zip(frames, truth)]
    for (da, ma), (db, mb) in zip(out["numpy"], out["compiled"]):
        assert da.status is db.status and ma.status is mb.status is Status.OK
        assert math.hypot(da.x_px - db.x_px, da.y_px - db.y_px) < CENTRE_TOL_PX
        assert abs(ma.position_m - mb.position_m) < POSITION_TOL_M
        assert abs(ma.sigma_m - mb.sigma_m) <= 1e-9 * ma.sigma_m
        assert abs(ma.beam_angle_rad - mb.beam_angle_rad) < 1e-12


def test_full_frame_search_matches_the_reference(sequence):
    """find_ball on whole frames (coarse copy, levels, labelling, scoring, fits): the same ball."""
    rig, frames, _ = sequence
    r = BallSensor(rig, SensorParams(kernels="numpy")).radius_px
    for f in frames[::3]:
        a = find_ball(f.image, rig.detection, radius_px=r)
        with use_kernels("compiled"):
            b = find_ball(f.image, rig.detection, radius_px=r)
        assert a.status is b.status is Status.OK
        assert math.hypot(a.x_px - b.x_px, a.y_px - b.y_px) < CENTRE_TOL_PX
        assert abs(a.score - b.score) < 1e-9


def test_blobs_are_opencvs():
    """Components above a threshold (labels in OpenCV's order, areas, boxes, centroids, the
    hole-filled moments, the degenerate contours' branch): find_blobs' list exactly, on random
    non-square masks from speckle to blobs with holes; several thousand components."""
    rng = np.random.default_rng(0)
    n_blobs = 0
    for trial in range(600):
        h, w = (int(v) for v in rng.integers(2, 60, 2))
        img = rng.integers(0, 256, (h, w)).astype(np.uint8)
        if trial % 2:
            img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.3, 2.0)))
        thr = int(rng.integers(60, 200))
        lo, hi = float(rng.choice([1, 2, 3, 5, 12])), float(rng.choice([50, 500, 1e9]))
        ref = find_blobs(binarize(img, thr), lo, hi)
        with use_kernels("compiled"):
            got = blobs_above(img, thr, lo, hi)
        assert got == ref
        n_blobs += len(ref)
    assert n_blobs > 2000        # (the masks do make components)


def test_coarse_copy_and_levels_are_opencvs():
    """The coarse copy at scales 1..5 (cv2.resize INTER_AREA's rounding: half up for 2 x 2, ties
    to even in float32 otherwise) and region_levels: identical, on regions of random images."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        H, W = (int(v) for v in rng.integers(12, 150, 2))
        up = cv2.GaussianBlur(rng.integers(0, 256, (H, W)).astype(np.uint8), (0, 0), 1.0)
        x0, y0 = int(rng.integers(0, W // 3)), int(rng.integers(0, H // 3))
        x1, y1 = int(rng.integers(x0 + 6, W + 1)), int(rng.integers(y0 + 6, H + 1))
        s = int(rng.integers(1, 6))
        area = float(rng.choice([0.0, 20.0, 100.0]))
        a = coarse_levels(up, (x0, y0, x1, y1), s, area, 12.0)
        with use_kernels("compiled"):
            b = coarse_levels(up, (x0, y0, x1, y1), s, area, 12.0)
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]


def test_kernels_refuse_other_types(kern):
    """After loading, a kernel called with other argument types raises instead of compiling in
    the middle of a run."""
    with pytest.raises(TypeError):
        kern.refine_disc(np.zeros((10, 10), np.float32), *([0.0] * 19))


def test_unknown_kernel_choice_is_refused():
    with pytest.raises(ValueError, match="kernels"):
        BallSensor(default_rig(160, 120), SensorParams(kernels="fortran"))


def _run(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)


def test_numba_only_with_a_compiled_sensor():
    """Importing the vision, calling its functions on their own (as the calibration does) or
    building a numpy sensor imports no numba; building a compiled sensor does."""
    code = ("import sys, numpy as np; import vision.sensor as s, vision.detector as d, vision.beam_angle as b; "
            "from vision.synthetic.scene import default_rig; rig = default_rig(160, 120); "
            "img = np.full((120, 160), 60, np.uint8); d.find_ball(img, rig.detection, radius_px=3.0); "
            "b.measure_beam_angle(img, rig, None); s.BallSensor(rig, s.SensorParams(kernels='numpy')); "
            "a = 'numba' in sys.modules; s.BallSensor(rig); print(a, 'numba' in sys.modules)")
    res = _run(code)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "True"]


@pytest.mark.parametrize("argv", [["--help"], ["design"], ["calibrate", "--help"], ["calibrate", "beam", "--help"]])
def test_cli_paths_without_numba(argv):
    """``ballbeam --help``, ``design`` and ``calibrate`` never import numba."""
    code = ("import sys, runpy; sys.argv = ['ballbeam'] + %r\n"
            "try:\n    runpy.run_module('ballbeam', run_name='__main__')\nexcept SystemExit:\n    pass\n"
            "print('NUMBA', 'numba' in sys.modules)" % argv)
    res = _run(code)
    assert "NUMBA False" in res.stdout, res.stdout[-500:] + res.stderr[-2000:]
