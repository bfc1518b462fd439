"""The plane of the ball's centre, from a calibration pattern held flat on the beam's front face.

``solvePnP`` gives the pattern's pose; the ball-centre plane is parallel to it, ``offset_m``
behind (farther from the camera). With the plane known, an image point maps to it exactly:
undistort, intersect the viewing ray with the plane. Not for fixing where the beam is within
the plane (see ``teach_in``).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from calibration.camera_model import CameraModel
from calibration.intrinsics import view_reprojection
from calibration.patterns import PatternDetection
from calibration.validate import CalibrationError


@dataclass(frozen=True)
class ScenePlane:
    """A plane in the camera frame with an in-plane orthonormal basis.

    Attributes
    ----------
    origin_cam_m : (3,) tuple, metres
    normal_cam : (3,) tuple, unit, pointing towards the camera
    e1_cam, e2_cam : (3,) tuples, unit, in the plane, with e1 x e2 = normal
    """

    origin_cam_m: tuple[float, float, float]
    normal_cam: tuple[float, float, float]
    e1_cam: tuple[float, float, float]
    e2_cam: tuple[float, float, float]

    def shifted(self, distance_m: float) -> "ScenePlane":
        """The parallel plane ``distance_m`` farther from the camera (against the normal)."""
        o = np.asarray(self.origin_cam_m) - distance_m * np.asarray(self.normal_cam)
        return ScenePlane(tuple(map(float, o)), self.normal_cam, self.e1_cam, self.e2_cam)

    def to_plane_coords(self, P_cam_m: np.ndarray) -> np.ndarray:
        """(N, 3) camera-frame points -> (N, 2) in-plane coordinates along (e1, e2), metres."""
        d = np.asarray(P_cam_m, np.float64).reshape(-1, 3) - np.asarray(self.origin_cam_m)
        return np.column_stack([d @ np.asarray(self.e1_cam), d @ np.asarray(self.e2_cam)])

    def from_plane_coords(self, q_m: np.ndarray) -> np.ndarray:
        """(N, 2) in-plane coordinates -> (N, 3) camera-frame points, metres."""
        q = np.asarray(q_m, np.float64).reshape(-1, 2)
        return (np.asarray(self.origin_cam_m) + q[:, :1] * np.asarray(self.e1_cam)
                + q[:, 1:2] * np.asarray(self.e2_cam))


@dataclass(frozen=True)
class PatternPose:
    """Pose of a pattern in the camera (p_cam = R p_pattern + t) and its reprojection RMS."""

    rvec_cam_pattern: tuple[float, float, float]
    t_cam_pattern_m: tuple[float, float, float]
    rms_px: float
    n_points: int


def pattern_pose(camera: CameraModel, detection: PatternDetection) -> PatternPose:
    """Fit the pose of a detected pattern with the camera's intrinsics fixed."""
    if not detection.found:
        raise CalibrationError(f"plane pattern: {detection.reason}")
    rms, rvec, tvec = view_reprojection(camera, detection.object_points, detection.image_points)
    return PatternPose(tuple(map(float, rvec)), tuple(map(float, tvec)), rms, len(detection.image_points))


def pattern_plane(pose: PatternPose) -> ScenePlane:
    """The plane of the pattern's surface, normal towards the camera, e1 along the pattern's x."""
    R, _ = cv2.Rodrigues(np.asarray(pose.rvec_cam_pattern, np.float64).reshape(3, 1))
    t = np.asarray(pose.t_cam_pattern_m, np.float64)
    n = R[:, 2].copy()
    if n @ t > 0:            # pattern z points away from the camera: flip to face it
        n = -n
    e1 = R[:, 0]
    e2 = np.cross(n, e1)
    return ScenePlane(tuple(map(float, t)), tuple(map(float, n)), tuple(map(float, e1)),
                      tuple(map(float, e2)))


def ball_plane_from_pattern(pose: PatternPose, offset_m: float) -> ScenePlane:
    """The plane of the ball's centre: the pattern plane moved ``offset_m`` away from the camera.

    Parameters
    ----------
    pose : PatternPose
        Pattern held flat against the beam's front face.
    offset_m : float
        Distance from the pattern's surface to the plane of the ball's centre, metres (>= 0).
    """
    if offset_m < 0:
        raise CalibrationError(f"plane offset {offset_m} m: must not be negative (the ball is behind the face)")
    return pattern_plane(pose).shifted(offset_m)


def intersect(camera: CameraModel, plane: ScenePlane, xy_px: np.ndarray) -> np.ndarray:
    """Where the viewing rays of (distorted) pixels meet a plane.

    Parameters
    ----------
    xy_px : (N, 2) float array, pixels

    Returns
    -------
    (N, 3) float64 array, camera frame, metres
    """
    und = camera.undistort_px(np.asarray(xy_px, np.float64).reshape(-1, 2))
    rays = np.column_stack([(und[:, 0] - camera.cx_px) / camera.fx_px,
                            (und[:, 1] - camera.cy_px) / camera.fy_px, np.ones(len(und))])
    n = np.asarray(plane.normal_cam)
    denom = rays @ n
    if np.any(np.abs(denom) < 1e-9):
        raise CalibrationError("a viewing ray is parallel to the beam plane")
    s = (np.asarray(plane.origin_cam_m) @ n) / denom
    if np.any(s <= 0):
        raise CalibrationError("the beam plane is behind the camera for some points")
    return rays * s[:, None]
