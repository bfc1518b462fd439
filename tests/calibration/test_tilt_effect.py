"""What a tilt of the ball-centre plane about the ball-centre line does to positions
(``calibration.rig_pose.tilt_position_error_m``, the calibration report's figure for a tilt the
teach-in images hardly measure), against the same numbers by another way: the tilted rig as a
pose of its own, its ball centres projected by OpenCV through the lens and read back through
the fitted rig's maps (``calibration.beam_map``)."""
from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from calibration.beam_map import image_to_plane, plane_to_position, position_to_plane
from calibration.camera_model import CameraModel
from calibration.rig import BeamGeometry, PlaneMap, Rig
from calibration.rig_pose import tilt_position_error_m

CAM = CameraModel(752, 480, 800.0, 805.0, 371.5, 236.0, (-0.2, 0.05, 0.001, -0.0005, 0.0))
BEAM = BeamGeometry(length_m=0.8, pivot_from_left_m=0.38, ball_centre_height_m=0.03, ball_radius_m=0.02)
# rig frame Y up, Z towards the camera (R0 flips y and z); the camera 1.2 m away, turned 5 deg
# about the beam's axis, 4 deg about the vertical, rolled 1 deg: not square to the beam
R0 = np.diag([1.0, -1.0, -1.0])
RVEC = cv2.Rodrigues(cv2.Rodrigues(np.array([0.0, 0.0, math.radians(1.0)]))[0]
                     @ cv2.Rodrigues(np.array([math.radians(5.0), math.radians(-4.0), 0.0]))[0] @ R0)[0].ravel()
TVEC = np.array([0.02, -0.01, 1.2])


def _by_projection(tilt: float, angle: float) -> float:
    """The largest position change, the ball at either end and the beam at +-angle, the true
    plane turned by +-tilt about the level ball-centre line (the axis through (0, h, 0) along X)."""
    fitted = Rig(camera=CAM, plane=PlaneMap.from_pose(CAM, RVEC, TVEC), beam=BEAM)
    R = cv2.Rodrigues(RVEC)[0]
    c = np.array([0.0, BEAM.ball_centre_height_m, 0.0])
    worst = 0.0
    for d in (-tilt, tilt):
        Rx = cv2.Rodrigues(np.array([d, 0.0, 0.0]))[0]
        rvec_t = cv2.Rodrigues(R @ Rx)[0].ravel()
        t_t = R @ (c - Rx @ c) + TVEC           # p_cam = R (Rx (p - c) + c) + t
        for a in (-angle, angle):
            s = np.array([BEAM.ball_radius_m, BEAM.length_m - BEAM.ball_radius_m])
            XY = position_to_plane(fitted, s, a)
            P = np.column_stack([XY, np.zeros(len(s))])
            px = cv2.projectPoints(P, rvec_t, t_t, CAM.matrix, CAM.dist_coeffs)[0].reshape(-1, 2)
            back = plane_to_position(fitted, image_to_plane(fitted, px), a)
            worst = max(worst, float(np.abs(back - s).max()))
    return worst


@pytest.mark.parametrize("tilt_deg,angle", [(2.0, 0.1), (5.6, 0.1), (4.0, 0.15)])
def test_the_tilts_effect_matches_a_projection_through_the_lens(tilt_deg, angle):
    """The two ways agree to 1e-4 mm: the lens cancels out (its undistortion inverts the
    projection to ~1e-6 px), the rest is the same geometry; a sign or axis mistake differs by
    the whole effect (0.6-1.8 mm here)."""
    e = tilt_position_error_m(CAM, RVEC, TVEC, BEAM, math.radians(tilt_deg), angle)
    assert e == pytest.approx(_by_projection(math.radians(tilt_deg), angle), abs=1e-7)
    assert e > 1e-4          # a tilt of degrees moves the ends' positions by a tenth of a mm or more


def test_no_tilt_no_change_and_about_proportional():
    """0 for no tilt; for small tilts about linear in the tilt (to 10 %: first order in it)."""
    assert tilt_position_error_m(CAM, RVEC, TVEC, BEAM, 0.0) == pytest.approx(0.0, abs=1e-12)
    e1 = tilt_position_error_m(CAM, RVEC, TVEC, BEAM, 0.01)
    e2 = tilt_position_error_m(CAM, RVEC, TVEC, BEAM, 0.02)
    assert e2 / e1 == pytest.approx(2.0, rel=0.1)
    assert math.isnan(tilt_position_error_m(CAM, RVEC, TVEC, BEAM, math.nan))
