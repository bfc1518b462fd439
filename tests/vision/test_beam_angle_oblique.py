"""The beam angle's profiles where the camera is far from square to the beam.

The profiles across the beam span the same offsets in the plane of the ball's centre at every
station (``vision.beam_angle._geometry``), so that a straight edge parallel to the beam, at
whatever depth, lies at one offset in every row. Checked on the geometry of POV-Ray's
``oblique_wide_colour`` (the camera 35 deg to the side and 22 deg above, a wide-angle lens) as
rendered, against edges projected here from 3-D.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from calibration.camera_model import CameraModel
from calibration.rig import BeamGeometry, DetectionSettings, PlaneMap, Rig
from vision import beam_angle as ba

TRUTH = Path(__file__).resolve().parents[1] / "data" / "pov" / "oblique_wide_colour" / "rig_truth.yaml"


def _rig(truth: dict) -> Rig:
    c, b = truth["camera"], truth["beam"]
    K = c["camera_matrix"]
    cam = CameraModel(int(c["image_width"]), int(c["image_height"]), K[0][0], K[1][1], K[0][2], K[1][2],
                      tuple(float(v) for v in c["dist_coeffs"]))
    plane = PlaneMap.from_pose(cam, np.asarray(c["rvec_cam_rig"], float), np.asarray(c["t_cam_rig_m"], float))
    beam = BeamGeometry(length_m=b["length_m"], pivot_from_left_m=b["pivot_from_left_m"],
                        ball_centre_height_m=b["ball_centre_height_m"], ball_radius_m=b["ball_radius_m"])
    return Rig(camera=cam, plane=plane, beam=beam, detection=DetectionSettings())


def _edge_offsets(rig: Rig, truth: dict, angle: float, below_m: float, depth_m: float, pts, nrm) -> np.ndarray:
    """Where the image of a 3-D line parallel to the beam (``below_m`` under the ball-centre
    line, ``depth_m`` towards the camera) crosses each station's profile, in profile units."""
    c = truth["camera"]
    b = rig.beam
    u = np.linspace(-b.pivot_from_left_m - 0.05, b.length_m - b.pivot_from_left_m + 0.05, 4001)
    ca, sa = np.cos(angle), np.sin(angle)
    w = b.ball_centre_height_m - below_m            # above the pivot axis, along the beam's normal
    P = np.column_stack([u * ca + w * sa, -u * sa + w * ca, np.full_like(u, depth_m)])
    img, _ = cv2.projectPoints(P, np.asarray(c["rvec_cam_rig"], float), np.asarray(c["t_cam_rig_m"], float),
                               rig.camera.matrix, rig.camera.dist_coeffs)
    img = img.reshape(-1, 2)
    out = []
    for p, n in zip(pts, nrm):
        # the profile line p + t n against the polyline: the sign change of the cross product
        d = img - p
        side = d[:, 0] * n[1] - d[:, 1] * n[0]
        k = int(np.flatnonzero(np.sign(side[:-1]) != np.sign(side[1:]))[0])
        f = side[k] / (side[k] - side[k + 1])
        q = img[k] + f * (img[k + 1] - img[k])
        out.append(float(np.dot(q - p, n) / np.dot(n, n)))
    return np.asarray(out)


@pytest.mark.parametrize("angle", [0.0, -0.15, 0.15])
@pytest.mark.parametrize("below_m, depth_m", [(0.019, 0.020), (0.039, 0.020), (0.019, -0.020)])
def test_an_edge_at_any_depth_lies_at_one_offset_in_every_profile(angle, below_m, depth_m):
    """The beam's top front edge, its bottom front edge and its top back edge: their offsets
    along the scaled profiles agree over the beam within 0.01-0.47 px (measured: the profile is
    a straight step in the image, the perspective along 4-30 px of it second order; the bound
    0.5 px, a sixth of the 3 px window the calibrated edge is looked for in); with unit normals
    they drift by 1.05-11.2 px on this geometry, measured here too: the scan took other edges."""
    truth = yaml.safe_load(TRUTH.read_text())
    rig = _rig(truth)
    assert ba.plane_scale_px(rig) == ba.plane_scale_px(rig) > 0     # scaled profiles on this rig
    positions, _, _ = ba._stations(rig.beam.length_m, 24, 0.9, 40.0)
    pts, nrm = ba._geometry(rig, np.array([angle]), positions)
    t = _edge_offsets(rig, truth, angle, below_m, depth_m, pts[0], nrm[0])
    assert np.ptp(t) < 0.5
    unit = nrm[0] / np.hypot(nrm[0][:, 0], nrm[0][:, 1])[:, None]
    t_unit = _edge_offsets(rig, truth, angle, below_m, depth_m, pts[0], unit)
    assert np.ptp(t_unit) > 1.0 and np.ptp(t) < 0.1 * np.ptp(t_unit)   # the unit normals' drift


def test_a_camera_square_to_the_beam_keeps_unit_profiles():
    """Where the plane's scale changes along the beam by under SCALED_PROFILES_MIN_CHANGE (a
    camera near square to the beam), the profiles stay in image pixels, as before."""
    truth = yaml.safe_load((TRUTH.parents[1] / "ivory_groove" / "rig_truth.yaml").read_text())
    rig = _rig(truth)
    assert not np.isfinite(ba.plane_scale_px(rig))
    positions, _, _ = ba._stations(rig.beam.length_m, 24, 0.9, 40.0)
    _, nrm = ba._geometry(rig, np.array([0.1]), positions)
    assert np.allclose(np.hypot(nrm[0][:, 0], nrm[0][:, 1]), 1.0)

