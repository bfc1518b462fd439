"""The swept-disc fit (vision/swept.py): a ball moving during the exposure, on frames drawn here."""
import math

import cv2
import numpy as np
import pytest

from calibration.rig import DetectionSettings
from vision.appearance import FitImage
from vision.detector import refine_swept_at
from vision.subpixel import refine_disc
from vision.swept import _sign_sectors, refine_swept_disc, swept_coverage


def _swept_frame(cx: float, cy: float, r: float, sweep: float, angle: float, seed: int,
                 shade: float = 40.0, noise: float = 2.0) -> np.ndarray:
    """A lit ball (200 grey levels, +/- ``shade`` across it, brighter to the upper right) on a
    wall with a gentle gradient, swept ``sweep`` px along ``angle`` during the exposure: the
    exposure averaged over 31 positions, each drawn 4x supersampled; optics blur 0.8 px, noise."""
    ss, H, W = 4, 80, 100
    yy, xx = np.mgrid[0:H * ss, 0:W * ss]
    xx = (xx + 0.5) / ss - 0.5
    yy = (yy + 0.5) / ss - 0.5
    acc = np.zeros((H * ss, W * ss))
    ts = np.linspace(-sweep / 2, sweep / 2, 31) if sweep > 0 else [0.0]
    for t in ts:
        dx, dy = xx - (cx + t * math.cos(angle)), yy - (cy + t * math.sin(angle))
        acc += np.where(dx * dx + dy * dy <= r * r, 200 + shade * (dx - dy) / r, 60 + 0.3 * xx)
    img = (acc / len(ts)).reshape(H, ss, W, ss).mean(axis=(1, 3))
    img = cv2.GaussianBlur(img, (0, 0), 0.8) + np.random.default_rng(seed).normal(0.0, noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def test_the_swept_coverage_keeps_the_discs_area_and_its_half_level_points():
    """Swept or not, a disc covers its area over the exposure (the coverage integrates to pi r^2),
    and along the motion the coverage is one half at +/- r from the mid-exposure centre for any
    sweep up to a diameter: why the centre is the middle of the ends' half-level points."""
    r = 10.0
    a, b = np.meshgrid(np.arange(-40, 40, 0.1), np.arange(-15, 15, 0.1))
    for sweep in (0.0, 5.0, 12.0, 19.0):
        area = float(swept_coverage(a, b, r, sweep).sum()) * 0.01
        assert area == pytest.approx(math.pi * r * r, rel=0.01)   # (a 0.1 px grid's own error: 0.3 %)
        if sweep > 0:
            half = swept_coverage(np.array([-r, r]), np.zeros(2), r, sweep)
            assert half == pytest.approx([0.5, 0.5], abs=1e-12)


@pytest.mark.parametrize("sweep_px", [4.0, 8.0, 12.0, 15.0])
def test_a_ball_swept_along_a_known_direction_is_centred_at_mid_exposure(sweep_px):
    """A shaded ball of radius 10 px swept 0.4-1.5 radii along a direction 0.3 rad off the rows:
    the fit starting 2.5 px off finds the mid-exposure centre within 0.4 px (measured in a
    scratch run of six draws: at most 0.29 px, the shading's bias at 8 px; 0.05-0.15 px at 12-15
    px) and the sweep within 15 % + 1 px (measured within 0.7 px). Where the sweep is longer
    than 1.2 radii the disc fit refuses the same frames (fewer than half its rays fit a step;
    measured 11 of 12 refused) or is off by more than the swept fit."""
    ang = 0.3
    for seed in range(3):
        cx, cy = 50.0 + 0.37 * seed, 40.0 - 0.21 * seed
        img = _swept_frame(cx, cy, 10.0, sweep_px, ang, seed)
        f = refine_swept_disc(img, cx + 2.0, cy - 1.5, 10.0, (math.cos(ang), math.sin(ang)))
        assert f.ok
        err = math.hypot(f.disc.x_px - cx, f.disc.y_px - cy)
        assert err < 0.4
        assert abs(f.sweep_px - sweep_px) < 0.15 * sweep_px + 1.0
        assert f.brighter_share == 1.0 and f.sign_sectors == 1
        if sweep_px >= 12.0:
            g = refine_disc(img, cx + 2.0, cy - 1.5, 10.0, radius_prior_px=10.0, radius_prior_sigma=0.15,
                            iterations=2, first_extra_px=2.0)
            assert (not g.ok or g.rays_used < 0.5 * g.rays_total
                    or math.hypot(g.x_px - cx, g.y_px - cy) > err)


def test_a_start_half_a_sweep_along_converges_to_the_same_centre():
    """The start along the motion may be off by half the sweep (the line search's spots are
    scored for discs): the fit moves it to the middle of the ends' half-level points first.
    A small ball (7 px) swept 10 px: starts 3 px either way end within 0.1 px of each other
    (0.02 px measured; 0.46 px without that step, and on POV-Ray's yellow_far -2.7 .. -0.1 px
    along for starts at -3 .. +3 px), within 0.3 px of the truth."""
    img = _swept_frame(50.0, 40.0, 7.0, 10.0, 0.0, 0, shade=10.0)
    xs = [refine_swept_disc(img, 50.0 + dx, 40.0, 7.0, (1.0, 0.0)).disc.x_px for dx in (-3.0, 0.0, 3.0)]
    assert max(xs) - min(xs) < 0.1
    assert abs(float(np.mean(xs)) - 50.0) < 0.3


def test_the_sign_sectors_around_an_outline():
    """A ball's outline has one sector of each sign at most (its shading may cross the wall's
    level on one side: 2); a chessboard's corner four; a single ray of the other sign is noise."""
    ring = np.ones(40, bool)
    assert _sign_sectors(ring) == 1
    ring[5] = False                                 # one ray: noise
    assert _sign_sectors(ring) == 1
    ring[20:32] = False                             # the lower side darker than the beam
    assert _sign_sectors(ring) == 2
    corner = np.repeat([True, False, True, False], 10)
    assert _sign_sectors(corner) == 4


def test_a_swept_ball_is_taken_where_the_line_search_looks():
    """:func:`vision.detector.refine_swept_at` (the line search's fallback) takes a ball of 9 px
    swept 9 px, started 1.5 px along, within 0.4 px; a sweep shorter than
    ``detector._MIN_SWEEP_RADII`` is left to the disc fit (None)."""
    s = DetectionSettings(polarity="bright")
    ball = _swept_frame(50.0, 40.0, 9.0, 9.0, 0.0, 0)
    det = refine_swept_at(FitImage(ball, s), 51.5, 40.0, 9.0, (1.0, 0.0), max_shift_px=9.0, max_rms=0.5)
    assert det is not None and math.hypot(det.x_px - 50.0, det.y_px - 40.0) < 0.4
    assert "swept" in det.note
    sharp = _swept_frame(50.0, 40.0, 9.0, 0.0, 0.0, 0)
    assert refine_swept_at(FitImage(sharp, s), 51.5, 40.0, 9.0, (1.0, 0.0), max_shift_px=9.0, max_rms=0.5) is None
