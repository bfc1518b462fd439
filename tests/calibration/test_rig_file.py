"""Rig and camera files: a person edits them, so every mistake is refused naming the key."""
from __future__ import annotations

import copy

import cv2
import numpy as np
import pytest
import yaml

from calibration.camera_model import CameraModel
from calibration.rig import PlaneMap, Rig
from calibration.beam_map import beam_points_px
from calibration.rig_file import load_camera, load_rig, rig_from_dict, rig_to_dict, save_camera, save_rig
from calibration.validate import RigFileError

CAM = CameraModel(752, 480, 800.0, 805.0, 371.5, 236.0, (-0.2, 0.05, 0.001, -0.0005, 0.0), "c")


def _rig() -> Rig:
    R, _ = cv2.Rodrigues(np.array([0.05, -0.03, 0.01]))
    rvec, _ = cv2.Rodrigues(R @ np.diag([1.0, -1.0, -1.0]))
    return Rig(camera=CAM, plane=PlaneMap.from_pose(CAM, rvec.ravel(), np.array([0.01, -0.02, 1.25])))


BASE = rig_to_dict(_rig())


def _edit(path, value=None, delete=False):
    d = copy.deepcopy(BASE)
    node = d
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


def _refused(d, key_regex):
    with pytest.raises(RigFileError, match=key_regex):
        rig_from_dict(d)


def test_written_file_is_readable_and_round_trips(tmp_path):
    rig = _rig().with_provenance("test")
    text = save_rig(rig, tmp_path / "rig.yaml").read_text()
    assert text.startswith("# ballbeam rig file") and "pivot_px:" in text and "length_m: 0.98" in text
    assert load_rig(tmp_path / "rig.yaml") == rig
    # the beam's points in the image are written for people, and agree with the homography
    assert np.allclose(BASE["plane"]["pivot_px"], beam_points_px(rig)[1], atol=1e-3)


@pytest.mark.parametrize("section", ["format", "version", "camera", "beam", "plane", "voltage"])
def test_missing_section_named(section):
    _refused(_edit((section,), delete=True), rf"{section}: missing|rig\.{section}: missing")


@pytest.mark.parametrize("path", [("beam", "length_m"), ("beam", "pivot_from_left_m"),
                                  ("plane", "plane_from_image"), ("voltage", "volts_at_right_V"),
                                  ("camera", "camera_matrix"), ("camera", "image_height")])
def test_missing_key_named(path):
    _refused(_edit(path, delete=True), rf"{path[0]}\.{path[1]}: missing")


@pytest.mark.parametrize("path,value,key", [
    (("beam", "length_m"), "long", r"beam\.length_m: expected a number"),
    (("beam", "length_m"), True, r"beam\.length_m: expected a number"),
    (("plane", "plane_from_image"), [[1, 0], [0, 1]], r"plane\.plane_from_image: expected shape 3x3"),
    (("plane", "pivot_px"), "middle", r"plane\.pivot_px: expected a list"),
    (("detection", "min_circularity"), "high", r"detection\.min_circularity: expected a number"),
    (("camera", "distortion_coefficients"), {"rows": 1, "cols": 3, "data": [0, 0, 0]},
     r"camera\.distortion_coefficients: expected 4, 5, 8"),
    (("beam",), [0.98], r"beam: expected a mapping"),
])
def test_wrong_type_named(path, value, key):
    _refused(_edit(path, value), key)


@pytest.mark.parametrize("path,value,key", [
    (("version",), 2, r"version: unknown rig file version 2"),
    (("format",), "other-rig", r"format: expected 'ballbeam-rig'"),
    (("beam", "length_m"), -0.98, r"beam\.length_m: must be positive"),
    (("beam", "length_m"), 980.0, r"beam\.length_m: .*metres expected"),
    (("beam", "pivot_from_left_m"), 1.5, r"beam\.pivot_from_left_m: .*beyond the beam length"),
    (("beam", "ball_centre_height_m"), -0.01, r"beam\.ball_centre_height_m: must not be negative"),
    (("beam", "ball_radius_m"), 0.0, r"beam\.ball_radius_m: must be positive"),
    (("beam", "ball_radius_m"), float("nan"), r"beam\.ball_radius_m: must be finite"),
    (("voltage", "volts_at_right_V"), 0.0, r"voltage\.volts_at_right_V: must differ"),
    (("camera", "image_width"), -640, r"camera\.image_width: must be positive"),
    (("detection", "min_circularity"), 1.5, r"detection\.min_circularity: must be in \[0, 1\]"),
    (("detection", "polarity"), "grey", r"detection\.polarity: expected one of bright, dark"),
    (("plane", "plane_from_image"), [[0, 0, 0], [0, 0, 0], [0, 0, 1]], r"plane\.plane_from_image: singular"),
    (("detection", "silhouette_scale"), 0.2, r"detection\.silhouette_scale: must be in \[0.5, 1.5\]"),
    (("detection", "silhouette_scale"), "small", r"detection\.silhouette_scale: expected a number"),
])
def test_unknown_version_and_non_physical_values_named(path, value, key):
    _refused(_edit(path, value), key)


@pytest.mark.parametrize("path", [("colour",), ("beam", "width_m"), ("plane", "pivot"), ("voltage", "gain"),
                                  ("detection", "thresh")])
def test_unknown_key_refused(path):
    # a misspelt key must not be silently ignored (the default would be used instead)
    _refused(_edit(path, 1.0), rf"{path[-1]}: unknown key")


def test_edited_pixel_points_disagreeing_with_the_map_refused():
    d = copy.deepcopy(BASE)
    d["plane"]["pivot_px"] = [d["plane"]["pivot_px"][0] + 3.0, d["plane"]["pivot_px"][1]]
    _refused(d, r"plane\.pivot_px: .* disagrees by 3\.0 px")
    d = copy.deepcopy(BASE)
    for k in ("left_end_px", "pivot_px", "right_end_px"):
        del d["plane"][k]
    assert rig_from_dict(d) == rig_from_dict(BASE)   # they are optional


def test_camera_reference(tmp_path):
    cam_file = save_camera(CAM, tmp_path / "camera.yaml")
    d = copy.deepcopy(BASE)
    d["camera"] = {"file": "camera.yaml"}
    (tmp_path / "rig.yaml").write_text(yaml.safe_dump(d))
    rig = load_rig(tmp_path / "rig.yaml")        # relative to the rig file's folder
    assert rig.camera == CAM and rig.camera_file == "camera.yaml" and cam_file.exists()
    d["camera"] = {"file": "nowhere.yaml"}
    (tmp_path / "rig2.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(RigFileError, match=r"camera\.file: .*nowhere\.yaml does not exist"):
        load_rig(tmp_path / "rig2.yaml")


def test_files_missing_or_not_yaml(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_rig(tmp_path / "absent.yaml")
    with pytest.raises(FileNotFoundError):
        load_camera(tmp_path / "absent.yaml")
    (tmp_path / "bad.yaml").write_text("beam: [unclosed\n")
    with pytest.raises(RigFileError, match="not valid YAML"):
        load_rig(tmp_path / "bad.yaml")


def test_camera_file_keys_named(tmp_path):
    d = CAM.to_ros_dict()
    del d["camera_matrix"]
    (tmp_path / "cam.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(RigFileError, match=r"cam\.yaml: camera\.camera_matrix: missing"):
        load_camera(tmp_path / "cam.yaml")
    d = CAM.to_ros_dict()
    d["camera_matrix"]["data"][0] = -800.0
    (tmp_path / "cam.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(RigFileError, match=r"camera\.camera_matrix: focal lengths must be positive"):
        load_camera(tmp_path / "cam.yaml")


def test_pose_disagreeing_with_the_plane_map_refused():
    """The renderer uses the pose, the vision the homography: an edit of one alone is refused."""
    d = copy.deepcopy(BASE)
    t = list(d["plane"]["t_cam_rig_m"])
    t[0] += 0.01                                   # 1 cm sideways: ~6 px at 1.25 m, f = 800 px
    d["plane"]["t_cam_rig_m"] = t
    _refused(d, r"plane\.rvec_cam_rig: the pose .* disagrees by [5-7]\.\d px with plane_from_image")
    d = copy.deepcopy(BASE)
    d["detection"]["polarity_"] = "bright"
    _refused(d, r"detection\.polarity_: unknown key \(known: ")


@pytest.mark.parametrize("model,n,key", [
    ("equidistant", 4, r"camera\.distortion_model: 'equidistant' is not supported"),
    ("rational_polynomial", 5, r"camera\.distortion_model: 'rational_polynomial' does not take 5"),
])
def test_distortion_model_must_match_the_coefficients(model, n, key):
    # a fisheye's 4 coefficients read as k1 k2 p1 p2 would bend every ray the wrong way
    cam = copy.deepcopy(BASE["camera"])
    cam["distortion_model"] = model
    cam["distortion_coefficients"] = {"rows": 1, "cols": n, "data": [0.0] * n}
    _refused(_edit(("camera",), cam), key)


def test_matrix_of_strings_refused():
    # YAML reads '1' (quoted) as a string; numpy would have turned it into 1.0 without a word
    H = [list(row) for row in BASE["plane"]["plane_from_image"]]
    H[0][0] = str(H[0][0])
    _refused(_edit(("plane", "plane_from_image"), H), r"plane\.plane_from_image: expected a matrix of numbers")


def test_camera_reference_with_other_keys_refused():
    # {file: ..., fx...}: which one counts? Neither is guessed
    _refused(_edit(("camera",), {"file": "camera.yaml", "image_width": 640}), r"camera\.image_width: unknown key")
    _refused(_edit(("version",), True), r"version: unknown rig file version True")


def test_binary_file_refused_naming_it(tmp_path):
    png = tmp_path / "frame.png"
    cv2.imwrite(str(png), np.zeros((4, 6), np.uint8))
    with pytest.raises(RigFileError, match=r"frame\.png: not a text file"):
        load_rig(png)
    with pytest.raises(RigFileError, match=r"frame\.png: not a text file"):
        load_camera(png)


def test_silhouette_scale_round_trips_and_scales_the_expected_outline(tmp_path):
    """A rig whose ball shows a smaller outline than its radius (a mirror-like ball): the scale
    is written, read back, and the detector's expected radius and conic scale by it while the
    geometry (the radius) stays."""
    from dataclasses import replace

    from calibration.silhouette import expected_radius_px, silhouette_conics_px2

    rig = _rig()
    k = 0.875
    small = replace(rig, detection=replace(rig.detection, silhouette_scale=k))
    assert "silhouette_scale" not in rig_to_dict(rig)["detection"]        # (absent: 1)
    assert load_rig(save_rig(small, tmp_path / "rig.yaml")).detection.silhouette_scale == k
    assert expected_radius_px(small) == pytest.approx(k * expected_radius_px(rig), rel=1e-12)
    pts = np.array([[300.0, 240.0], [500.0, 200.0]])
    (S1, r1), (S2, r2) = silhouette_conics_px2(rig, pts), silhouette_conics_px2(small, pts)
    assert np.allclose(S2, k * k * S1, rtol=1e-12) and np.allclose(r2, k * r1, rtol=1e-12)
    assert small.beam == rig.beam
