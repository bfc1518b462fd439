"""Pinhole camera with OpenCV's lens distortion, and its ROS camera_info representation.

Not for fitting (see ``calibration.intrinsics``). Pixel convention: see ``vision.types``.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from calibration.validate import RigFileError, require_matrix, require_number


def distort_normalised(x, y, k):
    """OpenCV's lens distortion of one normalised image point: the distorted ``(xd, yd)`` of the
    ideal ``(x, y)``; ``k`` = OpenCV's 12 coefficients k1, k2, p1, p2, k3, k4, k5, k6, s1, s2,
    s3, s4 (a sequence, or a float64 array in a kernel). The one copy of the forward model, in
    OpenCV's order of operations (so that the results agree with ``cv2.projectPoints`` to the
    bit): plain Python for scalar callers (the renderer's few ball centres), compiled by
    ``calibration.lens_kernels`` for the kernels."""
    r2 = x * x + y * y
    r4 = r2 * r2
    r6 = r4 * r2
    a1 = 2 * x * y
    a2 = r2 + 2 * x * x
    a3 = r2 + 2 * y * y
    cdist = 1 + k[0] * r2 + k[1] * r4 + k[4] * r6
    icdist2 = 1.0 / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6)
    xd = x * cdist * icdist2 + k[2] * a1 + k[3] * a2 + k[8] * r2 + k[9] * r4
    yd = y * cdist * icdist2 + k[2] * a3 + k[3] * a1 + k[10] * r2 + k[11] * r4
    return xd, yd

#: largest image side a camera file may give, pixels
MAX_IMAGE_SIDE_PX = 65536
# EPS is a reprojection error in pixels; COUNT caps the iterations (see cv2.undistortPoints)
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9)


@dataclass(frozen=True)
class CameraModel:
    """Lens intrinsics of one camera.

    Attributes
    ----------
    width_px, height_px : int
        Image size.
    fx_px, fy_px, cx_px, cy_px : float
        Focal lengths and principal point, pixels (origin at the centre of pixel (0, 0)).
    distortion : tuple of float
        OpenCV coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6]]) ("plumb_bob" for 5).
    name : str
        Camera name (ROS ``camera_name``).
    """

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    name: str = "camera"

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64 camera matrix K."""
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )

    @property
    def dist_coeffs(self) -> np.ndarray:
        """(N,) float64 distortion coefficients in OpenCV order."""
        return np.asarray(self.distortion, dtype=np.float64)

    def project(self, points_cam_m: np.ndarray) -> np.ndarray:
        """Project points given in the camera frame (x right, y down, z forward).

        Parameters
        ----------
        points_cam_m : (N, 3) float array, metres

        Returns
        -------
        (N, 2) float64 array, pixels
        """
        pts = np.asarray(points_cam_m, dtype=np.float64).reshape(-1, 1, 3)
        img, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), self.matrix, self.dist_coeffs)
        return img.reshape(-1, 2)

    def undistort_px(self, xy_px: np.ndarray) -> np.ndarray:
        """Remove lens distortion from pixel coordinates.

        Parameters
        ----------
        xy_px : (N, 2) float array, distorted pixels

        Returns
        -------
        (N, 2) float64 array
            Ideal (pinhole) pixel coordinates under the same camera matrix K.
        """
        pts = np.asarray(xy_px, dtype=np.float64).reshape(-1, 1, 2)
        if not np.any(self.dist_coeffs):
            return pts.reshape(-1, 2).copy()
        # OpenCV's default is a fixed 5 iterations, off by tenths of a pixel in the corners of
        # a strongly distorted image; iterate to convergence instead (OpenCV 5 has no
        # undistortPointsIter: undistortPoints takes the criteria).
        out = cv2.undistortPoints(pts, self.matrix, self.dist_coeffs, R=None, P=self.matrix,
                                  criteria=_UNDISTORT_CRITERIA)
        return out.reshape(-1, 2)

    def distort_px(self, xy_ideal_px: np.ndarray) -> np.ndarray:
        """Apply lens distortion to ideal (pinhole) pixel coordinates.

        Parameters
        ----------
        xy_ideal_px : (N, 2) float array

        Returns
        -------
        (N, 2) float64 array, distorted pixels
        """
        xy = np.asarray(xy_ideal_px, dtype=np.float64).reshape(-1, 2)
        norm = np.column_stack(
            [(xy[:, 0] - self.cx_px) / self.fx_px, (xy[:, 1] - self.cy_px) / self.fy_px, np.ones(len(xy))]
        )
        return self.project(norm)

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return any(self.distortion)

    def distortion_jacobian(self, xy_ideal_px: np.ndarray, step_px: float = 2.0) -> np.ndarray:
        """Local Jacobian of :meth:`distort_px` at ideal pixels, by central differences.

        Parameters
        ----------
        xy_ideal_px : (N, 2) float array
        step_px : float
            Half the difference step, pixels (the map is smooth over a few pixels).

        Returns
        -------
        (N, 2, 2) float64 array
            ``J[n] = d(distorted) / d(ideal)`` at point n (identity without distortion).
        """
        und = np.asarray(xy_ideal_px, dtype=np.float64).reshape(-1, 2)
        if not self.has_distortion:
            return np.broadcast_to(np.eye(2), (len(und), 2, 2)).copy()
        e = float(step_px)
        q = self.distort_px(np.vstack([und + [e, 0], und - [e, 0], und + [0, e], und - [0, e]])).reshape(4, -1, 2)
        return np.stack([(q[0] - q[1]) / (2 * e), (q[2] - q[3]) / (2 * e)], axis=-1)

    # --- ROS camera_info layout -------------------------------------------------------------
    def to_ros_dict(self) -> dict:
        """The camera as a ROS camera_info style mapping (for YAML)."""
        k = self.matrix
        n = len(self.distortion)
        return {
            "image_width": int(self.width_px),
            "image_height": int(self.height_px),
            "camera_name": self.name,
            "camera_matrix": {"rows": 3, "cols": 3, "data": [float(v) for v in k.ravel()]},
            "distortion_model": "plumb_bob" if n <= 5 else "rational_polynomial",
            "distortion_coefficients": {"rows": 1, "cols": n, "data": [float(v) for v in self.distortion]},
            "rectification_matrix": {"rows": 3, "cols": 3, "data": [float(v) for v in np.eye(3).ravel()]},
            "projection_matrix": {
                "rows": 3, "cols": 4,
                "data": [float(v) for v in np.hstack([k, np.zeros((3, 1))]).ravel()],
            },
        }

    @staticmethod
    def from_ros_dict(d: dict, where: str = "camera") -> "CameraModel":
        """Build from a ROS camera_info style mapping; raises ``RigFileError`` naming the key."""
        # 2 .. 65536 px: any camera there is; beyond is a typo, and the arrays would not fit
        w = int(require_number(d, "image_width", where, positive=True, integer=True, lo=2, hi=MAX_IMAGE_SIDE_PX, unit="px"))
        h = int(require_number(d, "image_height", where, positive=True, integer=True, lo=2, hi=MAX_IMAGE_SIDE_PX, unit="px"))
        k = require_matrix(d, "camera_matrix", where, rows=3, cols=3)
        dist = require_matrix(d, "distortion_coefficients", where, rows=1, cols=None)
        # not used (a mono camera's are the identity and K | 0), but numbers in the file are checked
        for key, cols in (("rectification_matrix", 3), ("projection_matrix", 4)):
            if key in d:
                require_matrix(d, key, where, rows=3, cols=cols)
        name = d.get("camera_name", "camera")
        if not isinstance(name, str):
            raise RigFileError(f"{where}.camera_name: expected a string, got {type(name).__name__}")
        if k[0, 0] <= 0 or k[1, 1] <= 0:
            raise RigFileError(f"{where}.camera_matrix: focal lengths must be positive, got {k[0,0]}, {k[1,1]}")
        # focal lengths up to 1000 image widths (a 0.06 deg field of view), the principal point
        # within an image size of the image: a lens, not a typo
        if max(k[0, 0] / w, k[1, 1] / h) > 1000:
            raise RigFileError(f"{where}.camera_matrix: focal lengths {k[0, 0]:g}, {k[1, 1]:g} px for a {w}x{h} "
                               "image are out of range (expected up to 1000 image sizes)")
        if not (-w <= k[0, 2] <= 2 * w and -h <= k[1, 2] <= 2 * h):
            raise RigFileError(f"{where}.camera_matrix: principal point {k[0, 2]:g}, {k[1, 2]:g} px is out of "
                               f"range for a {w}x{h} image (expected within an image size of it)")
        if not np.allclose(k[2], [0.0, 0.0, 1.0]) or k[1, 0] != 0:
            raise RigFileError(f"{where}.camera_matrix: expected a camera matrix [fx s cx; 0 fy cy; 0 0 1], "
                               f"got last rows {k[1].tolist()}, {k[2].tolist()}")
        if dist.size not in (4, 5, 8, 12, 14):
            raise RigFileError(f"{where}.distortion_coefficients: expected 4, 5, 8, 12 or 14 values, got {dist.size}")
        # ROS names the model; another one (e.g. "equidistant", a fisheye's 4 coefficients)
        # read as OpenCV's pinhole model would be silently wrong
        sizes = {"plumb_bob": (4, 5), "rational_polynomial": (8, 12, 14)}
        model = d.get("distortion_model", "plumb_bob" if dist.size <= 5 else "rational_polynomial")
        if model not in sizes:
            raise RigFileError(f"{where}.distortion_model: {model!r} is not supported "
                               f"(expected {' or '.join(sizes)}: OpenCV's pinhole model)")
        if dist.size not in sizes[model]:
            raise RigFileError(f"{where}.distortion_model: {model!r} does not take {dist.size} "
                               f"distortion_coefficients (expected {' or '.join(map(str, sizes[model]))})")
        return CameraModel(
            width_px=w, height_px=h, fx_px=float(k[0, 0]), fy_px=float(k[1, 1]),
            cx_px=float(k[0, 2]), cy_px=float(k[1, 2]),
            distortion=tuple(float(v) for v in dist.ravel()), name=name,
        )
