"""The rig file: where the beam is in the image and how pixels become metres and volts.

Format ``ballbeam-rig`` version 1, YAML, units in the keys. Frames and conventions:

* **rig frame** (metres): origin on the beam's pivot axis, in the plane of the ball's centre;
  X along the *level* beam to the right (as the camera sees it), Y up, Z towards the camera.
* **beam angle** ``alpha`` (radians), the paper's convention: positive when the right end is
  down. The beam axis direction in the rig frame is ``(cos alpha, -sin alpha)``; the ball centre
  sits ``ball_centre_height_m`` above the axis along the normal ``(sin alpha, cos alpha)``.
* **position** (metres): ball centre's distance from the left end of the beam, measured along
  the axis; ``pivot_from_left_m`` is where the pivot is (half the length on the BW500).
* ``plane.plane_from_image``: 3x3 homography from *undistorted* pixels (same K) to rig-frame
  (X, Y) in the plane of the ball's centre.
* optional ``plane.rvec_cam_rig`` / ``plane.t_cam_rig_m``: the full pose (OpenCV rvec/tvec,
  p_cam = R p_rig + t), when known (synthetic rigs, pattern-pose calibration).

These are the rig's types; the file is read and written by :mod:`calibration.rig_file`
(which validates everything and names the key that is wrong), the maps between pixels, the
plane, positions and volts are :mod:`calibration.beam_map` and :mod:`calibration.silhouette`.
"""
from __future__ import annotations

import math

from dataclasses import dataclass, field, replace
from functools import cached_property

import cv2
import numpy as np

from calibration.camera_model import CameraModel
from calibration.provenance import make_provenance


@dataclass(frozen=True)
class BeamGeometry:
    """The beam and ball, metres."""

    length_m: float = 0.98
    pivot_from_left_m: float = 0.49
    ball_centre_height_m: float = 0.018
    ball_radius_m: float = 0.02


@dataclass(frozen=True)
class PlaneMap:
    """Image (undistorted pixels) to the plane of the ball's centre (rig frame, metres)."""

    plane_from_image: tuple[tuple[float, ...], ...]
    source: str = "synthetic"
    rvec_cam_rig: tuple[float, float, float] | None = None
    t_cam_rig_m: tuple[float, float, float] | None = None

    @cached_property
    def H(self) -> np.ndarray:
        """(3, 3) float64 homography, undistorted pixels -> rig (X, Y) metres (read-only)."""
        H = np.asarray(self.plane_from_image, dtype=np.float64)
        H.setflags(write=False)
        return H

    @cached_property
    def image_from_plane(self) -> np.ndarray:
        """(3, 3) float64 inverse of :attr:`H`: rig (X, Y) metres -> undistorted pixels
        (computed once; read-only)."""
        Hi = np.linalg.inv(self.H)
        Hi.setflags(write=False)
        return Hi

    @property
    def has_pose(self) -> bool:
        """True when the full pose of the rig frame in the camera is known."""
        return self.rvec_cam_rig is not None and self.t_cam_rig_m is not None

    @staticmethod
    def from_pose(camera: CameraModel, rvec_cam_rig: np.ndarray, t_cam_rig_m: np.ndarray,
                  source: str = "pose") -> "PlaneMap":
        """The plane map implied by a pose of the rig frame in the camera (plane Z = 0)."""
        R, _ = cv2.Rodrigues(np.asarray(rvec_cam_rig, dtype=np.float64).reshape(3, 1))
        t = np.asarray(t_cam_rig_m, dtype=np.float64).reshape(3)
        image_from_plane = camera.matrix @ np.column_stack([R[:, 0], R[:, 1], t])
        H = np.linalg.inv(image_from_plane)
        H = H / H[2, 2]
        return PlaneMap(
            plane_from_image=tuple(tuple(float(v) for v in row) for row in H),
            source=source,
            rvec_cam_rig=tuple(float(v) for v in np.ravel(rvec_cam_rig)),
            t_cam_rig_m=tuple(float(v) for v in t),
        )


@dataclass(frozen=True)
class VoltageMap:
    """Position to sensor voltage: linear, clamped to the range between the two ends."""

    volts_at_left_V: float = 0.0
    volts_at_right_V: float = 10.0


@dataclass(frozen=True)
class DetectionSettings:
    """How the vision finds the ball in this rig's images (its appearance, learned or told).

    Attributes
    ----------
    polarity : {"bright", "dark"}
        In grey: the ball brighter than its surroundings, or darker (a dark or a steel ball).
    ball_radius_px : float
        Expected apparent radius; 0 = derive it from the geometry (or unknown, without a rig).
    min_circularity : float
    search_margin_px : float
        How far from the beam's image the ball may be (and the half-length of the beam-angle
        profiles across it). 40 px for images up to VGA's size; a calibration from larger
        images scales it with their diagonal (:func:`search_margin_for`).
    beam_angle_source : {"image", "encoder", "level"}
        Measure the angle in each frame, take the encoder's, or assume the beam level.
    ball_colour_bgr : (B, G, R) or None
        The ball's colour as this camera sees it (0..255). When set, colour frames are searched
        through a chroma likelihood and fitted on the combination of CIE Lab L*, a*, b* that
        separates the ball best (:mod:`vision.appearance`); grey frames keep the grey path.
    colour_tolerance : float
        Chroma distance (OpenCV 8-bit Lab ``a*, b*`` units) at which the likelihood falls to
        ``exp(-1/2)``: how much the ball's colour may vary with the light.
    beam_edge_offset_px : float
        Where the beam's own edge runs, pixels from the ball-centre line's image along the
        plane's up normal (negative: below it); found by the calibration (the first strong
        edge below the resting ball). The beam angle is measured on that edge only, not on a
        shadow or a rail behind the beam. NaN: the strongest edge near the beam.
    silhouette_scale : float
        The ball's outline as the detector sees it over the one its radius (``ball_radius_m``)
        projects: 1 for most balls; below 1 for a mirror-like ball whose rim reflects the
        background and vanishes into it (a polished steel ball looked 0.87 of its radius on the
        POV set), so that the detector expects the outline it finds while the geometry keeps
        the ball's true radius. Measured by the calibration when the radius is typed.
    """

    polarity: str = "bright"
    ball_radius_px: float = 0.0
    min_circularity: float = 0.6
    search_margin_px: float = 40.0
    beam_angle_source: str = "image"
    ball_colour_bgr: tuple[float, float, float] | None = None
    colour_tolerance: float = 15.0
    beam_edge_offset_px: float = float("nan")
    silhouette_scale: float = 1.0


#: the default search margin's image diagonal, px (640 x 480)
_MARGIN_DIAGONAL_PX = 800.0


def search_margin_for(width_px: int, height_px: int, base_px: float = DetectionSettings.search_margin_px) -> float:
    """The search margin for images of this size: ``base_px`` up to VGA's diagonal, scaled with
    the diagonal above it (a 4000 x 3000 photo of the rig VGA frames show at 40 px: 250 px; the
    beam's edge below the ball is as many times farther in pixels)."""
    d = math.hypot(float(width_px), float(height_px))
    return float(base_px) * max(1.0, d / _MARGIN_DIAGONAL_PX)


@dataclass(frozen=True)
class Rig:
    """Everything needed to turn a frame of this rig into a position and a voltage."""

    camera: CameraModel
    plane: PlaneMap
    beam: BeamGeometry = BeamGeometry()
    voltage: VoltageMap = VoltageMap()
    detection: DetectionSettings = DetectionSettings()
    provenance: dict = field(default_factory=dict, compare=False)
    camera_file: str = ""             # when the camera was referenced by file, its path

    def with_provenance(self, command: str | None = None) -> "Rig":
        """A copy whose provenance records this tool, now, and the command line."""
        return replace(self, provenance=make_provenance(command))
