"""Lens calibration on targets rendered through a known camera with distortion.

The targets are drawn here (small helper, anti-aliased by a one-pixel ramp across every edge)
so that these tests do not depend on the renderer; ``test_calib_rendered.py`` repeats the check
with ``vision.synthetic.targets`` when it is available.
"""
from __future__ import annotations

import functools

import cv2
import numpy as np
import pytest

from calibration.camera_model import CameraModel
from calibration.intrinsics import calibrate_images, calibrate_views, coverage
from calibration.patterns import PatternDetection, PatternSpec, detect_pattern, object_points

# non-square image, fx != fy, principal point off-centre, barrel distortion with tangential terms
TRUTH = CameraModel(752, 480, 640.0, 636.0, 381.3, 236.7, (-0.28, 0.11, 0.0008, -0.0005, -0.02), "truth")


def _look_at(centre_m, tilt_x_rad, tilt_y_rad, roll_rad):
    """Pattern pose: pattern centre at ``centre_m`` in the camera, tilted about x and y."""
    R = (cv2.Rodrigues(np.array([tilt_x_rad, 0.0, 0.0]))[0] @ cv2.Rodrigues(np.array([0.0, tilt_y_rad, 0.0]))[0]
         @ cv2.Rodrigues(np.array([0.0, 0.0, roll_rad]))[0])
    return R, np.asarray(centre_m, np.float64)


@functools.lru_cache(maxsize=2)
def _pixel_rays(camera: CameraModel) -> np.ndarray:
    """(H*W, 3) normalised rays of every pixel centre (the same for every view of one camera)."""
    yy, xx = np.mgrid[0:camera.height_px, 0:camera.width_px].astype(np.float64)
    und = camera.undistort_px(np.column_stack([xx.ravel(), yy.ravel()]))
    und = (und - [camera.cx_px, camera.cy_px]) / [camera.fx_px, camera.fy_px]
    return np.column_stack([und, np.ones(len(und))])


def render_pattern(camera: CameraModel, spec: PatternSpec, R: np.ndarray, centre_m: np.ndarray,
                   white: float = 220.0, black: float = 30.0) -> np.ndarray:
    """Draw a chessboard or a symmetric circle grid at a pose, through the distorted camera.

    Every pixel centre is undistorted, its ray intersected with the pattern plane, and the
    pattern evaluated there with a linear ramp one pixel wide across each edge (the box filter
    of a straight edge), so edges are anti-aliased without a bias.
    """
    obj = object_points(spec)
    mid = 0.5 * (obj.min(axis=0) + obj.max(axis=0))
    t = centre_m - R @ mid
    h, w = camera.height_px, camera.width_px
    rays = _pixel_rays(camera)
    n = R[:, 2]
    s = (t @ n) / (rays @ n)
    P = rays * s[:, None] - t
    X = (P @ R[:, 0]).reshape(h, w)
    Y = (P @ R[:, 1]).reshape(h, w)
    # metres per pixel, locally (the ramp width)
    mpp = np.sqrt(np.abs(np.gradient(X, axis=1) * np.gradient(Y, axis=0)
                         - np.gradient(X, axis=0) * np.gradient(Y, axis=1)))
    sp = spec.spacing_m
    if spec.kind == "chessboard":
        # squares of side sp with inner corners at multiples of sp; one square of border
        def wave(u):   # +1/-1 square wave with a one-pixel linear ramp at the edges
            d = (u / sp - np.floor(u / sp + 0.5)) * sp / mpp     # signed px to the nearest edge
            return np.clip(d * 2.0, -1.0, 1.0) * np.where(np.floor(u / sp + 0.5) % 2 == 0, 1, -1)
        val = wave(X) * wave(Y)
        inside = ((X > -sp) & (X < (spec.cols) * sp) & (Y > -sp) & (Y < (spec.rows) * sp))
        level = np.where(inside, 0.5 + 0.5 * val, 1.0)
    else:  # symmetric circles, radius sp/4, dark on white
        r = sp / 4
        cx = np.clip(np.round(X / sp), 0, spec.cols - 1) * sp
        cy = np.clip(np.round(Y / sp), 0, spec.rows - 1) * sp
        d = (np.hypot(X - cx, Y - cy) - r) / mpp
        level = np.clip(d + 0.5, 0.0, 1.0)
    img = black + (white - black) * level
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def _poses(rng: np.random.Generator, n: int, spread: float = 1.0):
    """Views spread over the image (the board near each part of it), tilted up to ~35 deg."""
    out = []
    grid = [(-0.125, -0.08), (0.0, -0.08), (0.125, -0.08), (-0.125, 0.0), (0.0, 0.0), (0.125, 0.0),
            (-0.125, 0.08), (0.0, 0.08), (0.125, 0.08)]
    for k in range(n):
        gx, gy = grid[k % len(grid)]
        z = rng.uniform(0.4, 0.5)
        tilt_x, tilt_y = rng.uniform(-0.6, 0.6, size=2)
        out.append(_look_at((spread * gx * z / 0.45, spread * gy * z / 0.45, z), tilt_x, tilt_y, rng.uniform(-0.3, 0.3)))
    return out


CHESS = PatternSpec("chessboard", 9, 6, 0.025)


@pytest.fixture(scope="module")
def chess_result():
    rng = np.random.default_rng(20261213)
    images = [(f"view{k:02d}", render_pattern(TRUTH, CHESS, R, t)) for k, (R, t) in enumerate(_poses(rng, 14))]
    images.append(("blank", np.full((TRUTH.height_px, TRUTH.width_px), 128, np.uint8)))
    return calibrate_images(images, CHESS, name="fit"), images


def _distortion_difference_px(fit: CameraModel, truth: CameraModel) -> tuple[float, float]:
    """How far apart the two lenses put the same rays, over the truth's image (pixels).

    Returns the largest difference of the distortion alone (both applied in normalised
    coordinates, scaled by the truth's fx) and of the whole model (K and distortion).
    """
    yy, xx = np.mgrid[0:truth.height_px:8, 0:truth.width_px:8]
    und = truth.undistort_px(np.column_stack([xx.ravel(), yy.ravel()]).astype(np.float64))
    rays = np.column_stack([(und[:, 0] - truth.cx_px) / truth.fx_px, (und[:, 1] - truth.cy_px) / truth.fy_px,
                            np.ones(len(und))]).reshape(-1, 1, 3)
    z = np.zeros(3)

    def distort(cam):
        return cv2.projectPoints(rays, z, z, np.eye(3), cam.dist_coeffs)[0].reshape(-1, 2)

    lens = float(np.max(np.hypot(*(distort(fit) - distort(truth)).T)) * truth.fx_px)
    whole = float(np.max(np.hypot(*(fit.project(rays.reshape(-1, 3)) - truth.project(rays.reshape(-1, 3))).T)))
    return lens, whole


def test_chessboard_recovers_intrinsics(chess_result):
    res, _ = chess_result
    c = res.camera
    for name, got, true in [("fx", c.fx_px, TRUTH.fx_px), ("fy", c.fy_px, TRUTH.fy_px),
                            ("cx", c.cx_px, TRUTH.cx_px), ("cy", c.cy_px, TRUTH.cy_px)]:
        # the requirement: within 0.5 %
        assert abs(got - true) / true < 0.005, (name, got, true)
    # stricter than required: with corner errors of ~0.06 px the focal lengths come within
    # 0.05 %; the principal point is the least determined parameter (1-sigma ~0.3 px from
    # 14 views), so 0.25 % (~1 px) for it
    assert abs(c.fx_px / TRUTH.fx_px - 1) < 5e-4 and abs(c.fy_px / TRUTH.fy_px - 1) < 5e-4
    assert abs(c.cx_px / TRUTH.cx_px - 1) < 2.5e-3 and abs(c.cy_px / TRUTH.cy_px - 1) < 2.5e-3
    # distortion: the coefficients trade off against each other (k3 against k1, k2; p1, p2
    # against cx, cy; the lens against K), so compare their effect over the whole image,
    # corners included (where the distortion itself is ~60 px and the views leave gaps): the
    # whole model (K and lens) puts every ray within 0.75 px of the truth, the lens alone
    # within 1 px; k1 within 0.01; p1, p2 within 2e-4 (0.1 px at the centre per 1e-4).
    lens_px, whole_px = _distortion_difference_px(c, TRUTH)
    assert lens_px < 1.0 and whole_px < 0.75, (lens_px, whole_px)
    assert abs(c.distortion[0] - TRUTH.distortion[0]) < 0.01
    assert np.allclose(c.distortion[2:4], TRUTH.distortion[2:4], atol=2e-4)
    # anti-aliased synthetic corners: sub-pixel detection of ~0.05 px, so RMS well under 0.15
    assert res.rms_px < 0.15


def test_report_views_holdout_and_rejects(chess_result):
    res, images = chess_result
    assert len(res.used) == 14
    (blank,) = res.rejected
    assert blank.name == "blank" and "not found" in blank.reason
    h = res.holdout
    assert h is not None and len(h.test_names) == 3 and not set(h.test_names) & set(h.train_names)
    # held-out views: same noise level as training, poses fitted with fixed intrinsics
    assert h.test_rms_px < 0.2
    assert all(np.isfinite(v.rms_px) and v.tilt_deg < 50 for v in res.used)
    assert res.std_intrinsics["fx_px"] < 1.0     # a 0.15 % 1-sigma on fx from 14 good views


def test_bad_view_is_rejected_with_reason(chess_result):
    _, images = chess_result
    dets = [(nm, detect_pattern(im, CHESS)) for nm, im in images[:10]]
    nm, d = dets[3]
    pts = d.image_points.copy()
    pts[:10] += 3.0          # a mis-detected corner row: 3 px off
    dets[3] = (nm, PatternDetection(True, pts, d.object_points))
    res = calibrate_views(dets, (TRUTH.width_px, TRUTH.height_px), holdout_every=0)
    rejected = {v.name: v.reason for v in res.rejected}
    assert nm in rejected and "reprojection RMS" in rejected[nm]
    assert res.rms_px < 0.15   # the rest calibrates as cleanly as before


def test_coverage_warning_when_views_are_central():
    pts = [np.array([[350.0, 220.0], [400.0, 260.0], [380.0, 240.0]])]
    cov = coverage(pts, (752, 480))
    assert cov.fraction == pytest.approx(2 / 16)   # the two central cells of a 4x4 grid
    assert set(cov.empty_corners) == {"top-left", "top-right", "bottom-left", "bottom-right"}


def test_symmetric_circles_detected_and_calibrated():
    spec = PatternSpec("circles", 7, 5, 0.03)
    rng = np.random.default_rng(7)
    images = [(f"c{k}", render_pattern(TRUTH, spec, R, t)) for k, (R, t) in enumerate(_poses(rng, 9, 0.7))]
    res = calibrate_images(images, spec, holdout_every=0)
    assert not res.rejected
    # circle centres from blob moments carry a perspective bias (the image of a circle's
    # centre is not its ellipse's centre): a looser 1 % than the chessboard's 0.5 %
    assert abs(res.camera.fx_px / TRUTH.fx_px - 1) < 0.01
    assert res.rms_px < 0.3


def test_object_points_layout():
    a = object_points(PatternSpec("acircles", 4, 11, 0.02))
    # OpenCV's sample layout: row i, column j at ((2j + i % 2) s, i s)
    assert a.shape == (44, 3)
    assert np.allclose(a[:5, :2], [[0, 0], [0.04, 0], [0.08, 0], [0.12, 0], [0.02, 0.02]])
    c = object_points(PatternSpec("chessboard", 9, 6, 0.025))
    assert np.allclose(c[9], [0, 0.025, 0]) and np.allclose(c[-1], [0.2, 0.125, 0])


def test_a_large_view_is_searched_reduced_and_refined_at_full_size(monkeypatch):
    """A view with a side over ``COARSE_SEARCH_MAX_SIDE_PX`` (POV-Ray's red_large board view at
    twice its size, 2560 x 1920, as a phone's photo) is searched at half size and its corners
    refined at full size: the same corners as the full size's search (measured: within 0.001 px
    on 49 views; the bound 0.01 px is cornerSubPix's stopping tolerance, 1e-4, with room), and
    the method says which search found them."""
    from pathlib import Path

    from calibration import patterns
    f = Path(__file__).resolve().parents[1] / "data" / "pov" / "red_large" / "board" / "board_01.jpg"
    img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
    big = cv2.resize(img, (2 * img.shape[1], 2 * img.shape[0]), interpolation=cv2.INTER_CUBIC)
    spec = PatternSpec("chessboard", 11, 8, 0.02)
    coarse = detect_pattern(big, spec)
    monkeypatch.setattr(patterns, "COARSE_SEARCH_MAX_SIDE_PX", 10 ** 6)
    full = detect_pattern(big, spec)
    assert coarse.found and full.found
    assert coarse.method == "sb/2+subpix" and full.method == "sb+subpix"
    assert np.max(np.abs(coarse.image_points - full.image_points)) <= 0.01
