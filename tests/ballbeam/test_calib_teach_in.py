"""Rig calibration on rendered frames: the synthetic rig's camera is not square to the beam.

Teach-in frames and test frames come from ``vision.synthetic.render`` (ground truth exact);
the ball is found by ``vision.detector.find_ball`` as at run time. Positions are compared with
the truth both for the truth pixels (the calibration's own error) and for the detected centres
(what the sensor will see).
"""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from ballbeam.calibrate_rig import calibrate_beam
from calibration.beam_map import beam_points_px, image_to_plane, plane_to_image, plane_to_position, position_to_plane
from calibration.patterns import PatternSpec
from calibration.rig import Rig
from calibration.rig_file import load_rig, save_camera, save_rig
from vision import sensor as sensor_mod
from vision.detector import find_ball
from vision.synthetic import render
from vision.types import Frame, Status

TEACH_POS = (0.05, 0.27, 0.49, 0.71, 0.93)
TEST_POS = np.linspace(0.03, 0.95, 24)
FACE_Z_M = 0.02        # SceneParams.beam_depth_m / 2: the front face is 20 mm before the ball's plane
PLATE = PatternSpec("chessboard", 9, 6, 0.025)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("rig")
    truth = render.default_rig()
    ren = render.Renderer(truth, rng=np.random.default_rng(20261213))
    teach = []
    for p in TEACH_POS:
        img, _gt = ren.render(render.SceneState(0.0, p, 0.0))
        f = d / f"ball_{p:.2f}.png"
        cv2.imwrite(str(f), img)
        teach.append((p, f))
    test = [ren.render(render.SceneState(0.1 * k, p, 0.0)) for k, p in enumerate(TEST_POS)]
    cam_file = save_camera(truth.camera, d / "camera.yaml")
    return {"dir": d, "truth": truth, "teach": teach, "test": test, "camera_file": cam_file, "renderer": ren}


def _plate_image(truth: Rig, path) -> None:
    """A chessboard held flat on the beam's front face, left of the pivot, rendered through the lens."""
    import sys
    from pathlib import Path

    # the pattern renderer lives with the lens tests; reachable also when tests/ballbeam runs alone
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "calibration"))
    from test_calib_intrinsics import render_pattern

    R_cam_rig, _ = cv2.Rodrigues(np.asarray(truth.plane.rvec_cam_rig).reshape(3, 1))
    t = np.asarray(truth.plane.t_cam_rig_m)
    R_rig_pattern = np.diag([1.0, -1.0, -1.0])   # pattern x along the beam, y down, z into the face
    centre_cam = R_cam_rig @ np.array([-0.1, 0.0, FACE_Z_M]) + t
    cv2.imwrite(str(path), render_pattern(truth.camera, PLATE, R_cam_rig @ R_rig_pattern, centre_cam))


def _errors_mm(rig: Rig, scene, angle: float = 0.0):
    """Position errors over the beam for the truth pixels and for the detected centres."""
    truth_xy = np.array([[gt.x_px, gt.y_px] for _, gt in scene["test"]])
    det_xy = []
    for (img, _gt), p in zip(scene["test"], TEST_POS):
        # the run-time tracker searches a window around the prediction; here the rig's own
        guess = plane_to_image(rig, position_to_plane(rig, np.array([p]), angle))[0]
        x, y = int(round(guess[0])), int(round(guess[1]))
        d = find_ball(img, rig.detection, radius_px=11.0, region=(x - 34, y - 34, x + 35, y + 35))
        assert d.status is Status.OK
        det_xy.append((d.x_px, d.y_px))
    pos_truth = plane_to_position(rig, image_to_plane(rig, truth_xy), angle)
    pos_det = plane_to_position(rig, image_to_plane(rig, np.array(det_xy)), angle)
    return (pos_truth - TEST_POS) * 1e3, (pos_det - TEST_POS) * 1e3


def test_teach_in_projective_within_half_a_millimetre(scene):
    beam = scene["truth"].beam
    rig, res, notes = calibrate_beam(beam=beam, ball_at=scene["teach"], camera_file=scene["camera_file"],
                                     rig_dir=scene["dir"], command="test")
    assert "projective" in res.model
    e_truth, e_det = _errors_mm(rig, scene)
    # the requirement: within 0.5 mm over the beam. The truth pixels also carry the
    # detector's mean bias absorbed by the teach-in (~0.1 px), the detected centres its
    # position-dependent part.
    assert np.max(np.abs(e_truth)) < 0.5, e_truth
    assert np.max(np.abs(e_det)) < 0.5, e_det
    assert np.max(np.abs(res.residual_m)) < 0.5e-3
    assert rig.detection.polarity == "bright"        # the synthetic ball is brighter than the beam


def test_teach_in_with_plane_pose_two_points(scene):
    truth = scene["truth"]
    plate = scene["dir"] / "plate.png"
    _plate_image(truth, plate)
    two = [scene["teach"][0], scene["teach"][-1]]
    rig, res, notes = calibrate_beam(beam=truth.beam, ball_at=two, camera_file=scene["camera_file"],
                                     plane_image=plate, plane_offset_m=FACE_Z_M, pattern=PLATE,
                                     rig_dir=scene["dir"], command="test")
    assert res.model.startswith("plane pose")
    # squares of 11 px at 1.3 m: the corner detector is good to a few tenths of a pixel there
    assert res.plane_rms_px < 0.5
    e_truth, e_det = _errors_mm(rig, scene)
    assert np.max(np.abs(e_truth)) < 0.5, e_truth
    assert np.max(np.abs(e_det)) < 0.5, e_det
    # the plane's orientation comes from the pattern: a tilted beam maps correctly too (the
    # truth pixels of a ball on a beam at -0.1 rad, with the angle known)
    ren = scene["renderer"]
    tilted = [ren.render(render.SceneState(0.0, p, -0.1))[1] for p in (0.1, 0.5, 0.9)]
    xy = np.array([[g.x_px, g.y_px] for g in tilted])
    err = plane_to_position(rig, image_to_plane(rig, xy), -0.1) - np.array([0.1, 0.5, 0.9])
    assert np.max(np.abs(err)) < 0.5e-3, err


def test_end_points_and_rig_file(scene, tmp_path):
    truth = scene["truth"]
    ends = beam_points_px(truth)[[0, 2]]
    ref = scene["teach"][0][1]
    rig, res, _ = calibrate_beam(beam=truth.beam, ends_px=(tuple(ends[0]), tuple(ends[1])),
                                 reference_image=ref, camera_file=scene["camera_file"],
                                 rig_dir=tmp_path, command="test")
    assert "similarity" in res.model
    out = save_rig(rig, tmp_path / "rig.yaml")
    back = load_rig(out)
    assert back == rig and back.camera == truth.camera
    # the pivot in the image, from the end points: a similarity puts it midway, off by the
    # perspective of a camera that is not square (~1.5 deg yaw: a few px)
    assert np.hypot(*(np.array(res.pivot_px) - beam_points_px(truth)[1])) < 6.0


def test_dark_ball_polarity_proposed(scene, tmp_path):
    inverted = []
    for p, f in scene["teach"][:3]:
        g = tmp_path / f.name
        cv2.imwrite(str(g), 255 - cv2.imread(str(f), cv2.IMREAD_GRAYSCALE))
        inverted.append((p, g))
    rig, res, notes = calibrate_beam(beam=scene["truth"].beam, ball_at=inverted,
                                     camera_file=scene["camera_file"], rig_dir=tmp_path, command="test")
    assert rig.detection.polarity == "dark"
    assert any("dark" in n for n in notes)
    assert np.max(np.abs(res.residual_m)) < 1e-9   # 3 points, 3 parameters: exact by construction


def test_single_teach_in_image_with_end_points(scene, tmp_path):
    """One ball image cannot be compared with others (no motion cue): the end points keep the
    search near the beam, and together with the ball they fix the map."""
    truth = scene["truth"]
    ends = beam_points_px(truth)[[0, 2]]
    rig, res, _ = calibrate_beam(beam=truth.beam, ball_at=[scene["teach"][2]],
                                 ends_px=(tuple(ends[0]), tuple(ends[1])),
                                 camera_file=scene["camera_file"], rig_dir=tmp_path, command="test")
    ball = [p for p in res.points if p.on == "ball"][0]
    # found on the beam, within a pixel of the truth (the detector's bias is ~0.2 px)
    gt = plane_to_image(truth, position_to_plane(truth, np.array([TEACH_POS[2]]), 0.0))[0]
    assert np.hypot(ball.x_px - gt[0], ball.y_px - gt[1]) < 1.0


def test_strongly_yawed_camera(tmp_path):
    """A camera 10 degrees off square: a similarity bends by centimetres, the projective map
    along the beam stays within half a millimetre."""
    import dataclasses

    from calibration.rig import PlaneMap
    from ballbeam.teach_in_balls import find_teach_in_balls
    from calibration.teach_in import TeachPoint, fit_without_plane
    from vision.synthetic.scene import look_at_pose

    base = render.default_rig()
    rvec, tvec = look_at_pose((0.22, 0.18, 1.2), (0.0, -0.03, 0.0), np.deg2rad(-1.5))
    truth = dataclasses.replace(base, plane=PlaneMap.from_pose(base.camera, rvec, tvec, source="synthetic"))
    ren = render.Renderer(truth, rng=np.random.default_rng(11))
    images = [(f"{p}", ren.render(render.SceneState(0.0, p, 0.0))[0]) for p in TEACH_POS]
    dets = find_teach_in_balls(images, truth.detection).detections
    pts = [TeachPoint(p, d.x_px, d.y_px) for p, d in zip(TEACH_POS, dets)]
    xy = np.array([[g.x_px, g.y_px] for g in (ren.render(render.SceneState(0.0, p, 0.0))[1] for p in TEST_POS)])

    def max_error_mm(res):
        rig = Rig(camera=truth.camera, plane=res.plane, beam=truth.beam)
        return float(np.max(np.abs(plane_to_position(rig, image_to_plane(rig, xy), 0.0) - TEST_POS)) * 1e3)

    assert max_error_mm(fit_without_plane(pts, truth.camera, truth.beam)) < 0.5
    assert max_error_mm(fit_without_plane(pts[::4], truth.camera, truth.beam)) > 10.0


def test_plane_pose_with_five_points_and_a_tilted_beam(scene):
    """Five teach-in points refine the plane's distance and its rotation across the beam; the
    pattern keeps the rotation about the beam's axis, so a tilted beam still maps right."""
    truth = scene["truth"]
    plate = scene["dir"] / "plate5.png"
    _plate_image(truth, plate)
    rig, res, _ = calibrate_beam(beam=truth.beam, ball_at=scene["teach"], camera_file=scene["camera_file"],
                                 plane_image=plate, plane_offset_m=FACE_Z_M, pattern=PLATE,
                                 rig_dir=scene["dir"], command="test")
    assert any("turned by" in n for n in res.notes)
    e_truth, e_det = _errors_mm(rig, scene)
    assert np.max(np.abs(e_truth)) < 0.5 and np.max(np.abs(e_det)) < 0.5, (e_truth, e_det)
    ren = scene["renderer"]
    for angle in (-0.12, 0.1):
        gts = [ren.render(render.SceneState(0.0, p, angle))[1] for p in (0.08, 0.49, 0.9)]
        xy = np.array([[g.x_px, g.y_px] for g in gts])
        err = plane_to_position(rig, image_to_plane(rig, xy), angle) - np.array([0.08, 0.49, 0.9])
        assert np.max(np.abs(err)) < 0.5e-3, (angle, err)


def test_sensor_with_the_calibrated_rig(scene):
    """End to end: the rig written by the teach-in (plane pose + 5 points), used by the run-time
    sensor on fresh frames, level and tilted: positions within 0.5 mm."""
    truth = scene["truth"]
    plate = scene["dir"] / "plate_sensor.png"
    _plate_image(truth, plate)
    rig, _, _ = calibrate_beam(beam=truth.beam, ball_at=scene["teach"], camera_file=scene["camera_file"],
                               plane_image=plate, plane_offset_m=FACE_Z_M, pattern=PLATE,
                               rig_dir=scene["dir"], command="test")
    ren = render.Renderer(truth, rng=np.random.default_rng(99))
    for angle in (0.0, 0.08):
        sensor = sensor_mod.BallSensor(rig)
        errors = []
        for k, p in enumerate(np.linspace(0.05, 0.93, 12)):
            img, _gt = ren.render(render.SceneState(0.05 * k, p, angle))
            _det, m = sensor.measure(Frame(img, 0.05 * k, k))
            assert m.valid
            errors.append(m.position_m - p)
        assert np.max(np.abs(errors)) < 0.5e-3, (angle, np.round(np.array(errors) * 1e3, 3))


def test_a_sweep_image_far_off_the_rigid_beam_is_left_out_of_the_plane_fit():
    """``_sweep_outlier`` on the residuals of the fit with the pattern's plane: the POV set's
    green_clutter_colour gave a sweep image whose angle was measured on another edge, its ball
    8.8 mm off the beam the others fit within 0.0-2.8 mm (the fit RMS 2.6 mm, the pivot 23 mm
    off; without it 0.45 mm). Only a sweep image (position fitted, NaN) is dropped, only when it
    is over 3 mm and 3 times the median off, and only with four or more tilted images."""
    from ballbeam.calibrate_rig import _sweep_outlier
    from calibration.teach_in import TeachPoint

    pts = [TeachPoint(0.264, 0, 0, "ball", "teach_03.jpg")] + [TeachPoint(float("nan"), 0, 0, "ball", f"sweep_{i}")
                                                               for i in range(6)]
    resid = np.array([[-0.67, -2.7], [0.31, -2.13], [0.1, -1.15], [0.01, -0.4], [0.03, 0.9], [0.05, 0.62],
                      [-0.7, -8.82]]) * 1e-3
    tilted = list(range(7))
    assert _sweep_outlier(pts, tilted, resid) == 6
    assert _sweep_outlier(pts, tilted[:6], resid[:6]) is None       # the rest agree
    # a teach-in image (position known) is not the sweep's to drop
    assert _sweep_outlier(pts, tilted, resid[[6, 1, 2, 3, 4, 5, 0]]) is None
    # too few to tell which one is wrong
    assert _sweep_outlier(pts[:3] + pts[6:], [0, 1, 2], resid[[0, 1, 6]]) is None
