"""The noisy frame's second look (vision.denoise and BallSensor._second_look): the noise estimate,
the blur along a line, and that frames found on the first look are measured as before."""
from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from vision.denoise import noise_sigma, smoothed, smoothed_along, smoothing_sigma_px
from vision.sensor import BallSensor, SensorParams
from vision.synthetic.photometry import Photometry
from vision.synthetic.render import Renderer, SceneState, default_rig
from vision.types import Frame, Status

SAMPLES = Path(__file__).resolve().parents[2] / "sample_frames"


def _edge_image(angle_rad: float, noise: float, seed: int = 0, size: int = 241) -> tuple[np.ndarray, np.ndarray]:
    """A straight step edge (60 -> 160 grey levels) through the centre at ``angle_rad``, 2 px
    wide (a Gaussian ramp), with Gaussian noise; and the unit normal of the edge."""
    n = np.array([-math.sin(angle_rad), math.cos(angle_rad)])
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float64)
    c = (size - 1) / 2.0
    d = (xx - c) * n[0] + (yy - c) * n[1]
    ramp = 0.5 * (1.0 + np.vectorize(math.erf)(d / (2.0 * math.sqrt(2.0))))
    f = 60.0 + 100.0 * ramp + np.random.default_rng(seed).normal(0.0, noise, ramp.shape)
    return np.clip(np.rint(f), 0, 255).astype(np.uint8), n


def _profile(img: np.ndarray, n: np.ndarray, along: float, half: int = 8) -> np.ndarray:
    """The image sampled across the edge (along the normal, -half..half px) at ``along`` px from
    the centre along the edge (bilinear)."""
    c = (img.shape[0] - 1) / 2.0
    t = np.array([n[1], -n[0]])
    s = np.arange(-half, half + 1, dtype=np.float64)
    x = c + along * t[0] + s * n[0]
    y = c + along * t[1] + s * n[1]
    return cv2.remap(img.astype(np.float32), x[None].astype(np.float32), y[None].astype(np.float32),
                     cv2.INTER_LINEAR)[0]


def _crossing(p: np.ndarray, half: int = 8) -> float:
    """Where a profile crosses 110 (the step's middle), px from its centre (linear between samples)."""
    i = int(np.argmax(p >= 110.0))
    return (i - 1) + (110.0 - p[i - 1]) / (p[i] - p[i - 1]) - half


def test_noise_estimate_is_the_added_noise_and_small_on_clean_frames():
    """Gaussian noise of sigma 4 and 8 on a flat grey frame reads within 1.1 levels of itself:
    the estimate is a median of integer differences, a step of 1.05 levels (1.4826 / sqrt 2).
    A rendered sample frame (the renderer's own noise is 1 level there) and a flat frame read at
    most 1.05, below the sensor's 3-level threshold."""
    flat = np.full((480, 640), 120.0)
    for s in (4.0, 8.0):
        img = np.clip(np.rint(flat + np.random.default_rng(1).normal(0, s, flat.shape)), 0, 255).astype(np.uint8)
        assert abs(noise_sigma(img) - s) <= 1.1
    assert noise_sigma(flat.astype(np.uint8)) == 0.0
    frame = cv2.imread(str(SAMPLES / "frame_000000.png"), cv2.IMREAD_UNCHANGED)
    assert noise_sigma(frame) <= 1.06
    assert noise_sigma(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR) if frame.ndim == 2 else frame) <= 1.06


def test_blur_for_the_ball_stays_a_fraction_of_its_radius():
    assert smoothing_sigma_px(8.0, 20.0) == 2.0
    assert smoothing_sigma_px(8.0, 7.0) == pytest.approx(1.75)      # a quarter of the radius
    assert smoothing_sigma_px(3.0, 20.0) == 1.0                     # at least 1 px
    assert smoothing_sigma_px(40.0, 100.0) == 3.0                   # at most 3 px


@pytest.mark.parametrize("angle_rad", [0.0, 0.3, -0.6, 1.2, math.pi / 2])
def test_blur_along_a_line_keeps_its_edge_and_averages_the_noise(angle_rad):
    """A straight edge blurred along its own direction: where it crosses the step's middle moves by
    at most 0.05 px (the same noise-free edge; linear interpolation between the samples), and the
    noise on a profile across it falls to at most 0.3 of its sigma (a 1-D Gaussian of 4 px keeps
    sqrt(1 / (2 sqrt(pi) 4)) = 0.27 of white noise; the split between two rows only averages
    more). Also for lines steeper than 45 degrees (the kernel is transposed)."""
    clean, n = _edge_image(angle_rad, 0.0)
    sm = smoothed_along(clean, (n[1], -n[0]), 4.0)
    for along in (-40.0, 0.0, 35.0):
        assert abs(_crossing(_profile(sm, n, along)) - _crossing(_profile(clean, n, along))) <= 0.05
    noisy, _ = _edge_image(angle_rad, 8.0, seed=2)
    flat_noisy = noisy.astype(np.float64) - clean
    flat_sm = smoothed_along(noisy, (n[1], -n[0]), 4.0).astype(np.float64) - smoothed_along(clean, (n[1], -n[0]), 4.0)
    inner = (slice(40, -40), slice(40, -40))
    assert np.std(flat_sm[inner]) <= 0.3 * np.std(flat_noisy[inner])


def test_smoothed_keeps_shape_and_type():
    img = np.random.default_rng(0).integers(0, 256, (50, 60, 3), dtype=np.uint8)
    out = smoothed(img, 1.5)
    assert out.shape == img.shape and out.dtype == np.uint8
    assert smoothed_along(img, (1.0, 0.0), 3.0).shape == img.shape
    assert smoothed_along(img, (0.0, 0.0), 3.0) is img              # no direction: unchanged


def test_frames_found_on_the_first_look_are_measured_as_before():
    """The second look never touches a frame the first look measured: the sample frames (a moving
    ball, tracked) give the same detections and measurements, field by field, with the second
    look off (all 30 found); so do 8 frames of our renderer with noise 8 added, where the second
    look would run (the noise over its threshold) but the first finds the ball."""
    rig = default_rig()
    on, off = BallSensor(rig), BallSensor(rig, SensorParams(denoise_min_noise=0.0))
    files = sorted(SAMPLES.glob("frame_*.png"))[:30]
    ok = 0
    for k, f in enumerate(files):
        img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        a, b = on.measure(Frame(img, 0.05 * k, k)), off.measure(Frame(img, 0.05 * k, k))
        assert repr(a) == repr(b)       # (repr: NaN fields compare equal)
        ok += a[1].status is Status.OK
    assert ok == len(files)
    # frames noisy enough for the second look (noise 8), whose ball the first look finds
    ren = Renderer(rig, Photometry(noise=False), rng=np.random.default_rng(5))
    rng = np.random.default_rng(6)
    for k, p in enumerate(np.linspace(0.1, 0.9, 8)):
        img, _ = ren.render(SceneState(0.0, float(p), 0.05))
        noisy = np.clip(np.rint(img + rng.normal(0, 8.0, img.shape)), 0, 255).astype(np.uint8)
        on.reset()
        off.reset()
        a, b = on.measure(Frame(noisy, 0.0, k)), off.measure(Frame(noisy, 0.0, k))
        assert noise_sigma(noisy) >= 3.0 and repr(a) == repr(b) and a[1].status is Status.OK


def test_a_noisy_frame_without_its_beam_angle_gets_it_from_the_frame_smoothed_along_the_beam():
    """Our renderer's rig, noise 20 added to a rendered frame (beam at -0.15 rad), cold. Without
    the second look the beam's edge drowns and the angle comes from the ball's height (-0.1528
    rad measured); with it, from the frame smoothed along the beam: -0.1496 measured, bound 2 mrad
    (the edge fit's scatter at this noise, a few tenths of a mrad, with room); the position within
    1 mm of the truth (0.09 mm measured; the renderer's stress case at noise 6 has 0.5 mm RMS)."""
    rig = default_rig()
    ren = Renderer(rig, Photometry(noise=False), rng=np.random.default_rng(3))
    img, _ = ren.render(SceneState(0.0, 0.33, -0.15))
    noisy = np.clip(np.rint(img + np.random.default_rng(4).normal(0, 20.0, img.shape)), 0, 255).astype(np.uint8)
    _, m0 = BallSensor(rig, SensorParams(denoise_min_noise=0.0)).measure(Frame(noisy, 0.0, 0))
    assert m0.beam_angle_source == "ball"          # the first look alone: no angle from the image
    on = BallSensor(rig)
    _, m1 = on.measure(Frame(noisy, 0.0, 0))
    assert abs(on.noise_levels - 20.0) <= 1.1
    assert m1.status is Status.OK and m1.beam_angle_source == "image"
    assert abs(m1.beam_angle_rad + 0.15) <= 0.002
    assert abs(m1.position_m - 0.33) <= 1e-3
