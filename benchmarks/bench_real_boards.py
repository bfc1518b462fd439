"""Calibrating real webcams from real chessboard photos, beside OpenCV's tutorial pipeline on the
same images; and what the ball finders answer on those photos, which hold no ball.

Data: ``tests/data/real_boards/opencv_webcams/`` (OpenCV's stereo sample: 13 views from each of
two webcams, 640 x 480, strong barrel distortion, a 9 x 6 chessboard held up in an office; see
its README). No ground truth exists, so each calibration is judged by what it predicts:

* ``leave-one-out``: each view in turn is left out, the camera calibrated from the other 12 by
  the same method, and the left-out view's corners predicted (its pose fitted with the
  intrinsics fixed, ``cv2.solvePnP``); the RMS of that prediction, median and max over the
  views, on the method's own corners and on the other method's corners of the same view (so a
  detector that moves corners consistently does not flatter its own calibration);
* ``leave-one-out`` without the view ``*02.jpg`` of either camera, the view OpenCV's own file
  (``left_intrinsics.yml``) fits worst (1.18 px against 0.16-0.38 for the others): no intrinsics
  predict it better than ~0.9 px (the max columns: 0.92-1.25 px whichever method and corners,
  0.91 for OpenCV's file fitted to it), the view itself is inconsistent (a bent board or
  motion), and our calibration refuses it.

Methods: ``ours``: ``calibration.intrinsics.calibrate_views`` as ``ballbeam calibrate camera``
runs it (``cv2.findChessboardCornersSB``, ``cornerSubPix``, views whose RMS is far above the
others refused, plumb_bob); ``OpenCV tutorial``: ``cv2.findChessboardCorners`` +
``cv2.cornerSubPix`` (11 x 11 window) + ``cv2.calibrateCamera`` on every view found, as OpenCV's
calibration tutorial does it. ``OpenCV's file``: the calibration shipped beside the images
(aspect ratio fixed; fitted to all 13 views, so its column is in-sample, not a prediction).

Second table: ``ballbeam track`` in pixel mode (no rig) on the 26 photos, told the ball's radius
(or not) as a user would; every ``ok`` is a false ball (there is none); beside it OpenCV's
HoughCircles and SimpleBlobDetector told the same radius (their gates as in
``bench_real_frames.py``), which answer wherever something round enough is.

Usage: ``python benchmarks/bench_real_boards.py [--data tests/data/real_boards/opencv_webcams]``
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_real_frames  # noqa: E402
from calibration.intrinsics import calibrate_views  # noqa: E402
from calibration.patterns import PatternSpec, detect_pattern  # noqa: E402
from calibration.rig import DetectionSettings  # noqa: E402
from vision.pixel_tracker import PixelTracker  # noqa: E402
from vision.types import Frame, Status  # noqa: E402

SPEC = PatternSpec("chessboard", 9, 6, 0.025)
SIZE_WH = (640, 480)
TUTORIAL_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)
RADII_PX = (0.0, 8.0, 15.0, 25.0, 40.0)


def _board_model() -> np.ndarray:
    obj = np.zeros((SPEC.cols * SPEC.rows, 3), np.float32)
    obj[:, :2] = np.mgrid[0:SPEC.cols, 0:SPEC.rows].T.reshape(-1, 2) * SPEC.spacing_m
    return obj


def corners_ours(images: dict) -> dict:
    """name -> (object points, image points) of our detector (views where it finds the board)."""
    out = {}
    for nm, g in images.items():
        d = detect_pattern(g, SPEC)
        if d.found:
            out[nm] = (np.asarray(d.object_points, np.float32), np.asarray(d.image_points, np.float32))
    return out


def corners_tutorial(images: dict) -> dict:
    out, obj = {}, _board_model()
    for nm, g in images.items():
        ok, c = cv2.findChessboardCorners(g, (SPEC.cols, SPEC.rows))
        if ok:
            c = cv2.cornerSubPix(g, c, (11, 11), (-1, -1), TUTORIAL_CRITERIA)
            out[nm] = (obj, np.asarray(c, np.float32).reshape(-1, 2))
    return out


def calibrate_ours(corners: dict) -> tuple[np.ndarray, np.ndarray, float, int]:
    """K, distortion, RMS, views used (our pipeline: its view rejection included)."""
    from calibration.patterns import PatternDetection

    dets = [(nm, PatternDetection(True, ip.astype(np.float64), op.astype(np.float64)))
            for nm, (op, ip) in sorted(corners.items())]
    res = calibrate_views(dets, SIZE_WH, holdout_every=0, pattern=SPEC)
    return res.camera.matrix, res.camera.dist_coeffs, res.rms_px, len(res.used)


def calibrate_tutorial(corners: dict) -> tuple[np.ndarray, np.ndarray, float, int]:
    O = [op for _, (op, _) in sorted(corners.items())]
    I = [ip.reshape(-1, 1, 2) for _, (_, ip) in sorted(corners.items())]
    rms, K, d, _, _ = cv2.calibrateCamera(O, I, SIZE_WH, None, None)
    return K, d.ravel(), float(rms), len(O)


def predict_rms(K, d, obj: np.ndarray, img: np.ndarray) -> float:
    """The view's corners predicted with the intrinsics fixed and its pose fitted: RMS, px."""
    ok, rv, tv = cv2.solvePnP(obj, img.reshape(-1, 1, 2), K, d)
    if not ok:
        return math.nan
    rv, tv = cv2.solvePnPRefineLM(obj, img.reshape(-1, 1, 2), K, d, rv, tv)
    pr, _ = cv2.projectPoints(obj, rv, tv, K, d)
    return float(np.sqrt(np.mean(np.sum((pr.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))


def leave_one_out(calibrate, own: dict, other: dict) -> dict:
    """name -> (RMS on own corners, RMS on the other method's corners) predicted without it."""
    out = {}
    for nm in sorted(own):
        K, d, _, _ = calibrate({k: v for k, v in own.items() if k != nm})
        out[nm] = (predict_rms(K, d, *own[nm]), predict_rms(K, d, *other[nm]) if nm in other else math.nan)
    return out


def read_opencv_file(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    if not path.is_file():
        return None
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    K, d = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
    fs.release()
    return K, d.ravel()


def _stats(values) -> str:
    v = np.asarray([x for x in values if math.isfinite(x)])
    return f"{np.median(v):6.3f} /{v.max():6.3f}" if v.size else f"{'nan':>6s} /{'nan':>6s}"


def calibration_table(data: Path) -> None:
    print("camera  method            found used  RMS px | leave-one-out RMS px, median / max: own corners"
          "    other's corners   without *02 | fx px    fy px    cx px   cy px    s")
    for cam in ("left", "right"):
        names = sorted(data.glob(f"{cam}[0-9]*.jpg"))
        images = {p.name: cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in names}
        c_ours, c_tut = corners_ours(images), corners_tutorial(images)
        for label, cal, own, other in (("ours", calibrate_ours, c_ours, c_tut),
                                       ("OpenCV tutorial", calibrate_tutorial, c_tut, c_ours)):
            t0 = time.perf_counter()
            K, d, rms, used = cal(own)
            loo = leave_one_out(cal, own, other)
            dt = time.perf_counter() - t0
            no02 = [v[0] for nm, v in loo.items() if not nm.endswith("02.jpg")]
            print(f"{cam:7s} {label:16s} {len(own):3d}/{len(images):<2d} {used:3d}  {rms:7.4f} |"
                  f"                          {_stats(v[0] for v in loo.values())}   {_stats(v[1] for v in loo.values())}"
                  f"  {_stats(no02)} | {K[0, 0]:7.2f}  {K[1, 1]:7.2f}  {K[0, 2]:6.2f}  {K[1, 2]:6.2f}  {dt:4.1f}")
        ref = read_opencv_file(data / f"{cam}_intrinsics.yml")
        if ref is not None:
            K, d = ref
            fit_own = [predict_rms(K, d, *c_ours[nm]) for nm in sorted(c_ours)]
            fit_tut = [predict_rms(K, d, *c_tut[nm]) for nm in sorted(c_tut)]
            no02 = [predict_rms(K, d, *c_ours[nm]) for nm in sorted(c_ours) if not nm.endswith("02.jpg")]
            print(f"{cam:7s} {'OpenCV file':16s}  in-sample (fitted to all 13)  |   on our corners "
                  f"{_stats(fit_own)}   {_stats(fit_tut)}  {_stats(no02)} | {K[0, 0]:7.2f}  {K[1, 1]:7.2f}"
                  f"  {K[0, 2]:6.2f}  {K[1, 2]:6.2f}")


def false_ball_table(data: Path) -> None:
    files = sorted(data.glob("*[0-9].jpg"))
    images = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in files]
    hough, sbd = bench_real_frames.hough(False), bench_real_frames.blob_detector(False)
    print(f"\nanswers on the {len(files)} photos (no ball in any): a false ball each")
    print("told radius px   ours (pixel mode)   of them squares refused   HoughCircles   SimpleBlobDetector")
    for r in RADII_PX:
        ok = checked = 0
        for g in images:
            det = PixelTracker(DetectionSettings(polarity="auto", ball_radius_px=r)).measure(Frame(g, 0.0, 0))
            ok += det.status is Status.OK
            checked += "chessboard's square" in det.note
        if r > 0:
            nh = sum(hough(g, r, None) is not None for g in images)
            ns = sum(sbd(g, r, None) is not None for g in images)
        told = f"{r:.0f}" if r > 0 else "none"
        print(f"{told:>14s}   {ok:8d}/{len(images)}          {checked:8d}            "
              + (f"{nh:6d}/{len(images)}      {ns:6d}/{len(images)}" if r > 0 else "   (need a radius)"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default=str(ROOT / "tests" / "data" / "real_boards" / "opencv_webcams"))
    args = ap.parse_args()
    data = Path(args.data)
    calibration_table(data)
    false_ball_table(data)


if __name__ == "__main__":
    main()
