"""Image point -> plane of the ball's centre -> position from the left end -> volts.

Pure functions of a :class:`calibration.rig.Rig`; see that module for the frames.
"""
from __future__ import annotations

import numpy as np

from calibration.rig import Rig


def image_to_plane(rig: Rig, xy_px: np.ndarray) -> np.ndarray:
    """Map distorted pixel coordinates to rig-frame (X, Y), metres.

    Parameters
    ----------
    rig : Rig
    xy_px : (N, 2) float array, pixels (origin at the centre of pixel (0, 0))

    Returns
    -------
    (N, 2) float64 array, metres, in the plane of the ball's centre
    """
    und = rig.camera.undistort_px(np.asarray(xy_px, dtype=np.float64).reshape(-1, 2))
    h = np.column_stack([und, np.ones(len(und))]) @ rig.plane.H.T
    return h[:, :2] / h[:, 2:3]


def plane_to_image(rig: Rig, XY_m: np.ndarray) -> np.ndarray:
    """Inverse of :func:`image_to_plane`: rig (X, Y) metres -> distorted pixels, (N, 2)."""
    XY = np.asarray(XY_m, dtype=np.float64).reshape(-1, 2)
    h = np.column_stack([XY, np.ones(len(XY))]) @ np.linalg.inv(rig.plane.H).T
    und = h[:, :2] / h[:, 2:3]
    return rig.camera.distort_px(und)


def plane_to_position(rig: Rig, XY_m: np.ndarray, beam_angle_rad: float | np.ndarray) -> np.ndarray:
    """Ball centre in the plane -> distance from the left end along the beam axis, metres.

    Parameters
    ----------
    XY_m : (N, 2) float array
    beam_angle_rad : float or (N,) array, paper convention (right end down is positive)
    """
    XY = np.asarray(XY_m, dtype=np.float64).reshape(-1, 2)
    a = np.asarray(beam_angle_rad, dtype=np.float64)
    along = XY[:, 0] * np.cos(a) - XY[:, 1] * np.sin(a)
    return along + rig.beam.pivot_from_left_m


def position_to_plane(rig: Rig, position_m: np.ndarray, beam_angle_rad: float | np.ndarray) -> np.ndarray:
    """Ball centre (X, Y) in the plane for a position from the left end and a beam angle."""
    x = np.asarray(position_m, dtype=np.float64) - rig.beam.pivot_from_left_m
    a = np.asarray(beam_angle_rad, dtype=np.float64)
    h = rig.beam.ball_centre_height_m
    X = x * np.cos(a) + h * np.sin(a)
    Y = -x * np.sin(a) + h * np.cos(a)
    return np.column_stack([np.ravel(X), np.ravel(Y)])


def position_to_voltage(rig: Rig, position_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sensor voltage for a position, clamped to the range, and an out-of-range flag.

    Returns
    -------
    voltage_V : array like ``position_m``
    out_of_range : bool array, True where the position is off the beam (voltage clamped)
    """
    p = np.asarray(position_m, dtype=np.float64)
    v0, v1 = rig.voltage.volts_at_left_V, rig.voltage.volts_at_right_V
    frac = p / rig.beam.length_m
    out = (frac < 0) | (frac > 1)
    v = v0 + np.clip(frac, 0.0, 1.0) * (v1 - v0)
    return v, out
