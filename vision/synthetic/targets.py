"""Calibration targets (chessboard, ChArUco, circle grids) rendered through a known camera.

The pattern is a planar printed board at a pose ``p_cam = R p_pattern + t`` (OpenCV rvec/tvec),
in the pattern frame and point order of :mod:`calibration.patterns` (same ``PatternSpec``, same
``object_points``), so a calibration can be checked against the true intrinsics and poses.

Each pixel is sampled 4 x 4 times: the ray of every sub-sample (lens distortion removed, from
the pixel's undistorted ray plus the local Jacobian of the undistortion) is intersected with
the board plane and the pattern is evaluated there exactly (chessboard squares and circles
analytically, ChArUco from a 48-texel-per-square texture made by OpenCV). The board is white
with a one-square margin, lit unevenly, seen against a dull background; then the sensor chain
of :mod:`vision.synthetic.photometry` (tone curve, shot and read noise, 8-bit), and an optional
Gaussian optical blur. Pixel convention: origin at the centre of pixel (0, 0).

Not for the ball scene (``render``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import ArrayLike

from calibration.camera_model import CameraModel
from calibration.patterns import PatternSpec, object_points
from vision.synthetic.photometry import Photometry, noise_sigma_dn, tone
from vision.synthetic.scene import pixel_rays

_SS = 4
_CHARUCO_TEXELS = 48


@dataclass(frozen=True)
class TargetTruth:
    """Ground truth of one rendered target view.

    Attributes
    ----------
    t_s : float
        Time stamp (frames of a scenario are numbered in time).
    spec : PatternSpec
    rvec, tvec : (3,) float arrays
        Pattern pose in the camera (p_cam = R p_pattern + t), metres.
    object_points : (N, 3) float array, metres, pattern frame (``calibration.patterns`` order)
    image_points : (N, 2) float array, distorted pixels (``cv2.projectPoints``)
    in_view : (N,) bool array
        Point inside the image with a margin of 3 px and on the side of the board facing the camera.
    """

    t_s: float
    spec: PatternSpec
    rvec: np.ndarray
    tvec: np.ndarray
    object_points: np.ndarray
    image_points: np.ndarray
    in_view: np.ndarray


@lru_cache(maxsize=4)
def _pixel_rays_and_jacobian(camera: CameraModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undistorted normalised coordinates of pixel centres (H, W, 2) and their x, y derivatives."""
    rays = pixel_rays(camera)[..., :2]
    gy, gx = np.gradient(rays, axis=(0, 1))
    return rays, gx, gy


def _subsample_rays(camera: CameraModel, y0: int, y1: int) -> np.ndarray:
    """((y1-y0)*SS, W*SS, 2) undistorted normalised coordinates of the sub-samples of rows y0..y1-1."""
    rays, gx, gy = (a[y0:y1] for a in _pixel_rays_and_jacobian(camera))
    off = (np.arange(_SS) + 0.5) / _SS - 0.5
    h, W = rays.shape[:2]
    out = np.empty((h, _SS, W, _SS, 2), np.float64)
    for a, dy in enumerate(off):
        for b, dx in enumerate(off):
            out[:, a, :, b, :] = rays + dx * gx + dy * gy
    return out.reshape(h * _SS, W * _SS, 2)


@lru_cache(maxsize=8)
def _charuco_texture(spec: PatternSpec) -> np.ndarray:
    board = spec.charuco_board()
    size = (spec.cols * _CHARUCO_TEXELS, spec.rows * _CHARUCO_TEXELS)
    img = board.generateImage(size, marginSize=0, borderBits=1)
    return (img.astype(np.float32) / 255.0)


def _pattern_reflectance(spec: PatternSpec, x: np.ndarray, y: np.ndarray,
                         white: float, black: float) -> np.ndarray:
    """Reflectance of the printed board at pattern coordinates (metres); NaN off the board."""
    s = spec.spacing_m
    if spec.kind == "chessboard":
        x0, x1, y0, y1 = -2 * s, (spec.cols + 1) * s, -2 * s, (spec.rows + 1) * s
        i = np.floor(x / s).astype(np.int64)
        j = np.floor(y / s).astype(np.int64)
        in_grid = (x >= -s) & (x < spec.cols * s) & (y >= -s) & (y < spec.rows * s)
        dark = in_grid & ((i + j) % 2 == 0)
        refl = np.where(dark, black, white)
    elif spec.kind == "charuco":
        x0, x1, y0, y1 = -s, (spec.cols + 1) * s, -s, (spec.rows + 1) * s
        tex = _charuco_texture(spec)
        mx = (x / s * _CHARUCO_TEXELS - 0.5).astype(np.float32)
        my = (y / s * _CHARUCO_TEXELS - 0.5).astype(np.float32)
        t = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=1.0)
        refl = black + (white - black) * t
    else:
        if spec.kind == "circles":
            cx = np.arange(spec.cols) * s
            radius = 0.3 * s
            x0, x1 = -s, spec.cols * s
        else:
            cx = np.arange(spec.cols) * 2 * s
            radius = 0.35 * s
            x0, x1 = -1.5 * s, (2 * spec.cols) * s
        y0, y1 = -s, spec.rows * s
        # nearest grid circle: row by rounding y, column by rounding x (per-row offset)
        row = np.clip(np.rint(y / s), 0, spec.rows - 1)
        shift = (row % 2) * s if spec.kind == "acircles" else 0.0
        pitch = 2 * s if spec.kind == "acircles" else s
        col = np.clip(np.rint((x - shift) / pitch), 0, spec.cols - 1)
        d2 = (x - shift - col * pitch) ** 2 + (y - row * s) ** 2
        refl = np.where(d2 < radius * radius, black, white)
    on = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    return np.where(on, refl, np.nan)


def render_target(camera: CameraModel, spec: PatternSpec, rvec: ArrayLike, tvec: ArrayLike, *,
                  photometry: Photometry = Photometry(), rng: np.random.Generator | None = None,
                  blur_px: float | None = None, light_gradient: float = 0.35, background: float = 0.25,
                  white: float = 0.85, black: float = 0.05
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Render a calibration target at a pose through ``camera``.

    Parameters
    ----------
    camera : CameraModel
    spec : calibration.patterns.PatternSpec
    rvec, tvec : (3,) float arrays
        Pattern pose in the camera frame.
    photometry : Photometry
        Sensor settings (noise needs ``rng``; ``noise=False`` gives a noise-free image).
    rng : numpy.random.Generator or None
        Noise and the direction of the lighting gradient; None: no noise, fixed gradient.
    blur_px : float, optional
        Gaussian optical blur sigma, pixels (0: none); default ``photometry.psf_sigma_px``, the
        lens blur of the ball scene (0.5 px).
    light_gradient : float
        Relative change of the light across the image (uneven lamp).
    background, white, black : float
        Reflectances of what is behind the board, of the paper, of the ink.

    Returns
    -------
    image : (H, W) uint8 array
    object_points : (N, 3) float64 array, metres
    image_points : (N, 2) float64 array, distorted pixels (origin at the centre of pixel (0, 0))
    """
    rvec = np.asarray(rvec, np.float64).reshape(3)
    tvec = np.asarray(tvec, np.float64).reshape(3)
    R, _ = cv2.Rodrigues(rvec)
    H, W = camera.height_px, camera.width_px
    n = R[:, 2]
    E = np.empty((H, W), np.float32)
    band = 64
    for y0 in range(0, H, band):
        y1 = min(H, y0 + band)
        m = _subsample_rays(camera, y0, y1)
        # ray (mx, my, 1) meets the plane n . (p - t) = 0, n = R[:, 2]
        denom = m[..., 0] * n[0] + m[..., 1] * n[1] + n[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (n @ tvec) / denom
            px = lam * m[..., 0] - tvec[0]
            py = lam * m[..., 1] - tvec[1]
            pz = lam - tvec[2]
            u = px * R[0, 0] + py * R[1, 0] + pz * R[2, 0]     # R^T (p - t)
            v = px * R[0, 1] + py * R[1, 1] + pz * R[2, 1]
        refl = _pattern_reflectance(spec, u, v, white, black)
        refl = np.where((lam > 0) & np.isfinite(refl), refl, background)
        E[y0:y1] = cv2.resize(refl.astype(np.float32), (W, y1 - y0), interpolation=cv2.INTER_AREA)
    # uneven light: a linear gradient in a random direction, and a soft hotspot
    ang = float(rng.uniform(0, 2 * np.pi)) if rng is not None else 0.6
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float32)
    g = ((xs / W - 0.5) * np.cos(ang) + (ys / H - 0.5) * np.sin(ang))
    hot = np.exp(-(((xs - 0.35 * W) / (0.6 * W)) ** 2 + ((ys - 0.3 * H) / (0.6 * H)) ** 2))
    E = E * (1.0 + light_gradient * g) * (0.85 + 0.3 * hot)
    blur = photometry.psf_sigma_px if blur_px is None else blur_px
    if blur > 0:
        E = cv2.GaussianBlur(E, (0, 0), blur)
    level = tone(photometry, E)
    if photometry.noise and rng is not None:
        level = level + noise_sigma_dn(photometry, E) * rng.standard_normal(E.shape)
    image = np.clip(np.floor(level + 0.5), 0, 255).astype(np.uint8)
    obj = object_points(spec)
    img_pts, _ = cv2.projectPoints(obj.reshape(-1, 1, 3), rvec, tvec, camera.matrix, camera.dist_coeffs)
    return image, obj, img_pts.reshape(-1, 2)


def target_truth(camera: CameraModel, spec: PatternSpec, rvec: ArrayLike, tvec: ArrayLike,
                 image_points: np.ndarray,
                 t_s: float = 0.0) -> TargetTruth:
    """Bundle the truth of one view (with the in-view flags)."""
    obj = object_points(spec)
    R, _ = cv2.Rodrigues(np.asarray(rvec, np.float64).reshape(3))
    cam_pts = obj @ R.T + np.asarray(tvec, np.float64).reshape(3)
    x, y = image_points[:, 0], image_points[:, 1]
    ok = (x > 3) & (x < camera.width_px - 4) & (y > 3) & (y < camera.height_px - 4) & (cam_pts[:, 2] > 0)
    return TargetTruth(t_s, spec, np.asarray(rvec, float).reshape(3), np.asarray(tvec, float).reshape(3),
                       obj, image_points, ok)


def pose_facing(centre_cam_m: ArrayLike, tilt_x_rad: float = 0.0, tilt_y_rad: float = 0.0, roll_rad: float = 0.0,
                spec: PatternSpec | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A pattern pose with the pattern's *centre* at ``centre_cam_m`` (camera frame), tilted.

    Returns (rvec, tvec) for ``p_cam = R p_pattern + t``; the untilted pattern faces the camera
    (pattern x right, y down, z away from the camera).
    """
    R = (cv2.Rodrigues(np.array([tilt_x_rad, 0.0, 0.0]))[0]
         @ cv2.Rodrigues(np.array([0.0, tilt_y_rad, 0.0]))[0]
         @ cv2.Rodrigues(np.array([0.0, 0.0, roll_rad]))[0])
    c = np.zeros(3)
    if spec is not None:
        obj = object_points(spec)
        c = 0.5 * (obj.min(axis=0) + obj.max(axis=0))
    t = np.asarray(centre_cam_m, np.float64) - R @ c
    rvec, _ = cv2.Rodrigues(R)
    return rvec.reshape(3), t
