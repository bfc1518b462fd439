"""Real webcams calibrated from real chessboard photos (OpenCV's stereo sample, committed in
``tests/data/real_boards/opencv_webcams``; its README), and no ball found in those photos.

There is no ground truth for these cameras: a calibration is checked by what it predicts (views
left out of it) and against the calibration OpenCV ships beside the images. The figures quoted
are ``benchmarks/bench_real_boards.py``'s.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

DATA = Path(__file__).resolve().parents[1] / "data" / "real_boards" / "opencv_webcams"
LEFT = sorted(DATA.glob("left[0-9]*.jpg"))
ALL = sorted(DATA.glob("*[0-9].jpg"))


@pytest.fixture(scope="module")
def left_file(tmp_path_factory):
    from ballbeam.cli import main

    out = tmp_path_factory.mktemp("real_boards") / "left.yaml"
    code = main(["calibrate", "camera", *map(str, LEFT), "--pattern", "chessboard", "--size", "9x6",
                 "--spacing", "0.025", "-o", str(out)])
    assert code == 0
    return yaml.safe_load(out.read_text())


def test_a_real_webcam_calibrates_from_its_chessboard_photos(left_file):
    assert len(LEFT) == 13
    rep = left_file["calibration_report"]
    assert rep["views_used"] == 12
    # left02 is refused: OpenCV's own calibration of these views fits it at 1.18 px against
    # 0.16-0.38 px for the others (left_intrinsics.yml), and no intrinsics predict it better
    # than ~0.9 px (bench_real_boards.py): the view is inconsistent, not the lens
    assert [Path(v["image"]).name for v in rep["views_rejected"]] == ["left02.jpg"]
    # measured 0.183 px; OpenCV's calibration sample on the same views, with its older corner
    # finder, 0.393 px: this bar says our corners are at least as good as that
    assert rep["rms_px"] < 0.25
    K = np.array(left_file["camera_matrix"]["data"]).reshape(3, 3)
    fs = cv2.FileStorage(str(DATA / "left_intrinsics.yml"), cv2.FILE_STORAGE_READ)
    K_cv = fs.getNode("camera_matrix").mat()
    fs.release()
    # the same lens as OpenCV's file (fx 535.92 there, 533.07 here: 0.5 %; the two fits use other
    # corners and OpenCV's fixes the aspect ratio; the focal length trades against k3 across
    # views that cover 46 % of the image) and the principal point within 3 px (1.7 here)
    assert K[0, 0] == pytest.approx(K_cv[0, 0], rel=0.01)
    assert K[1, 1] == pytest.approx(K_cv[1, 1], rel=0.01)
    assert abs(K[0, 2] - K_cv[0, 2]) < 3 and abs(K[1, 2] - K_cv[1, 2]) < 3


def test_each_real_view_left_out_is_predicted_to_a_quarter_pixel():
    """Leave one view out, calibrate from the other 12, predict its corners (its pose fitted,
    the intrinsics fixed): what a calibration is for. ``bench_real_boards.py``: max 0.249 px
    on the left camera, 0.226 on the right without ``*02.jpg`` (OpenCV's tutorial pipeline on
    the same images 0.465 and 0.631); 0.3 px leaves room for another OpenCV's corner finder,
    below the 0.38 px OpenCV's own file leaves on its worst good view in-sample."""
    from calibration.intrinsics import calibrate_views
    from calibration.patterns import PatternSpec, detect_pattern

    spec = PatternSpec("chessboard", 9, 6, 0.025)
    for cam in ("left", "right"):
        dets = [(p.name, detect_pattern(cv2.imread(str(p), cv2.IMREAD_GRAYSCALE), spec))
                for p in sorted(DATA.glob(f"{cam}[0-9]*.jpg"))]
        assert len(dets) == 13 and all(d.found for _, d in dets), cam
        worst = 0.0
        for nm, d in dets:
            if nm.endswith("02.jpg"):
                continue
            cam_k = calibrate_views([v for v in dets if v[0] != nm], (640, 480), holdout_every=0).camera
            obj = np.asarray(d.object_points, np.float64)
            img = np.asarray(d.image_points, np.float64).reshape(-1, 1, 2)
            ok, rv, tv = cv2.solvePnP(obj, img, cam_k.matrix, cam_k.dist_coeffs)
            rv, tv = cv2.solvePnPRefineLM(obj, img, cam_k.matrix, cam_k.dist_coeffs, rv, tv)
            pr, _ = cv2.projectPoints(obj, rv, tv, cam_k.matrix, cam_k.dist_coeffs)
            worst = max(worst, float(np.sqrt(np.mean(np.sum((pr - img) ** 2, axis=2)))))
        assert worst < 0.3, (cam, worst)


@pytest.mark.parametrize("radius_px, at_most", [(0.0, 3), (15.0, 5), (25.0, 2)])
def test_the_squares_of_a_real_chessboard_are_not_balls(radius_px, at_most):
    """Pixel mode on the 26 photos (no ball in any): without the chessboard check the finder
    takes a square in 13-18 of them (``bench_real_boards.py``: 15, 18, 13 at these radii); with
    it 2, 4 and 1 (the rest are round clutter: a key, a gap between fingers); told 8 px it still
    answers on 20 of 26 (office clutter, none a square), which this test does not cover."""
    from calibration.rig import DetectionSettings
    from vision.pixel_tracker import PixelTracker, PixelTrackerParams
    from vision.types import Frame, Status

    s = DetectionSettings(polarity="auto", ball_radius_px=radius_px)
    images = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in ALL]
    assert len(images) == 26
    without = sum(PixelTracker(s, PixelTrackerParams(check_chessboard=False)).measure(Frame(g, 0.0, 0)).status
                  is Status.OK for g in images)
    dets = [PixelTracker(s).measure(Frame(g, 0.0, 0)) for g in images]
    with_check = sum(d.status is Status.OK for d in dets)
    assert without >= 10                  # the photos do fool a ball finder
    assert with_check <= at_most
    assert sum("chessboard's square" in d.note for d in dets) >= without - with_check
