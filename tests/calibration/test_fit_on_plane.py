"""The pivot and the ball centre's height from tilted images on a known plane
(``calibration.rig_pose.fit_pivot_height_on_plane``), on exact and noisy synthetic centres."""
from __future__ import annotations

import numpy as np
import pytest

from calibration.rig_pose import fit_pivot_height_on_plane
from calibration.rig import BeamGeometry

ASSUMED = BeamGeometry(length_m=0.8, pivot_from_left_m=0.40, ball_centre_height_m=0.018, ball_radius_m=0.02)


def _centres(s, a, p, h, beam=ASSUMED):
    """Where a rig built with ``beam``'s pivot and height puts balls on the true beam (p, h)."""
    x = s - p
    return np.column_stack([(p - beam.pivot_from_left_m) + x * np.cos(a) + h * np.sin(a),
                            (beam.ball_centre_height_m - h) - x * np.sin(a) + h * np.cos(a)])


def test_exact_centres_give_the_true_pivot_and_height():
    s = np.array([0.1, 0.7, 0.2, np.nan, np.nan])         # two sweep images: positions unknown
    s_true = np.array([0.1, 0.7, 0.2, 0.55, 0.3])
    a = np.array([0.12, -0.1, -0.14, 0.09, 0.13])
    p, h, sp, sh, r = fit_pivot_height_on_plane(_centres(s_true, a, 0.385, 0.031), a, s, ASSUMED)
    assert p == pytest.approx(0.385, abs=1e-9)
    assert h == pytest.approx(0.031, abs=1e-9)
    assert np.abs(r).max() < 1e-9


def test_the_sigmas_cover_the_errors_of_noisy_images():
    """Centres 0.1 mm and angles 1 mrad off (the a priori errors given): over 200 draws the
    height's and the pivot's errors are within 3 of their reported sigmas 99% of the time and
    their RMS matches the sigmas within 30% (a sigma that claims more than the data tell makes
    the report's 'measured' value look better than it is)."""
    rng = np.random.default_rng(0)
    s = np.array([0.1, 0.7, 0.25, 0.6, 0.15, 0.5])
    a_true = np.array([0.12, -0.1, -0.14, 0.09, 0.13, -0.12])
    zh, zp = [], []
    for _ in range(200):
        a = a_true + rng.normal(0, 1e-3, a_true.size)
        c = _centres(s, a_true, 0.385, 0.031) + rng.normal(0, 1e-4, (s.size, 2))
        p, h, sp, sh, _ = fit_pivot_height_on_plane(c, a, s, ASSUMED, centre_sigma_m=1e-4, angle_sigma_rad=1e-3)
        zh.append((h - 0.031) / sh)
        zp.append((p - 0.385) / sp)
    for z in (np.asarray(zh), np.asarray(zp)):
        assert np.mean(np.abs(z) < 3) >= 0.99
        assert 0.7 <= np.sqrt(np.mean(z ** 2)) <= 1.3


def test_typed_values_are_held():
    s = np.array([0.1, 0.7, 0.2])
    a = np.array([0.12, -0.1, -0.14])
    p, h, sp, sh, _ = fit_pivot_height_on_plane(_centres(s, a, 0.40, 0.031), a, s, ASSUMED, fit_pivot=False)
    assert p == ASSUMED.pivot_from_left_m and np.isnan(sp)
    assert h == pytest.approx(0.031, abs=1e-9)
