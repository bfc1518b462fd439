"""A ball's silhouette centre (undistorted pixels) -> its centre in the rig plane.

Perspective: a sphere's silhouette is an ellipse whose centre lies ``(rho / D)^2 (1 + |u|^2)``
further from the principal point than the projection of the sphere's centre (``rho`` the
ball's radius, ``D`` its distance along the ray, ``u`` the normalised image coordinate). The
shift is a few hundredths of a pixel on a rig; it is removed before the plane homography.
Shared by the angle path (:func:`vision.sensor.measurement_from_detection`) and the
angle-free path (:mod:`vision.angle_free`). Scalar arithmetic: numpy's overhead dominates on a
handful of points, and this runs every frame.
"""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from calibration.rig import Rig


@lru_cache(maxsize=16)
def rotation(rvec: tuple) -> np.ndarray:
    """Rotation matrix of an OpenCV rotation vector (cached: the rig's pose does not change)."""
    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))
    R.setflags(write=False)
    return R


@lru_cache(maxsize=16)
def _depth_axis(rvec: tuple, tvec: tuple) -> tuple[float, float, float, float]:
    """The rig's Z axis in camera coordinates (third column of R) and the camera centre's
    rig Z, metres (cached)."""
    R = rotation(rvec)
    C = -R.T @ np.asarray(tvec, dtype=np.float64)
    return float(R[0, 2]), float(R[1, 2]), float(R[2, 2]), float(C[2])


def angular_radius2(rig: Rig, u0: float, u1: float, radius_px: float) -> float:
    """``(rho / D)^2`` for the ball seen along normalised direction ``(u0, u1)``: ``D`` from the
    rig's pose (the ray meets the plane of the ball's centre), else from the apparent radius."""
    pl = rig.plane
    if pl.rvec_cam_rig is not None and pl.t_cam_rig_m is not None:
        r0, r1, r2, c2 = _depth_axis(tuple(pl.rvec_cam_rig), tuple(pl.t_cam_rig_m))
        dz = (r0 * u0 + r1 * u1 + r2) / math.sqrt(u0 * u0 + u1 * u1 + 1.0)  # rig Z of the unit ray
        if abs(dz) > 1e-9:
            D = -c2 / dz
            if D > 0:
                return (rig.beam.ball_radius_m / D) ** 2
    if math.isfinite(radius_px):
        return (radius_px / rig.camera.fx_px) ** 2
    return 0.0


def silhouette_shift_px(rig: Rig, ux: float, uy: float, radius_px: float) -> tuple[float, float]:
    """Undistorted silhouette centre ``(ux, uy)`` -> the shift (px) onto the projection of the
    sphere's centre."""
    cam = rig.camera
    u0, u1 = (ux - cam.cx_px) / cam.fx_px, (uy - cam.cy_px) / cam.fy_px
    k = 1.0 - angular_radius2(rig, u0, u1, radius_px) * (1.0 + u0 * u0 + u1 * u1)
    return cam.cx_px + k * u0 * cam.fx_px - ux, cam.cy_px + k * u1 * cam.fy_px - uy


def ideal_to_plane(H: np.ndarray | list, px: float, py: float) -> tuple[float, float]:
    """Undistorted (ideal) pixel -> rig plane (X, Y), metres, through the homography ``H``."""
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = H.tolist() if hasattr(H, "tolist") else H
    w = h20 * px + h21 * py + h22
    return (h00 * px + h01 * py + h02) / w, (h10 * px + h11 * py + h12) / w
