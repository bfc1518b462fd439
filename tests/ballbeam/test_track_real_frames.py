"""``ballbeam track`` in pixel mode (no rig) on real webcam footage (``tests/data/real``): a green
ball under a plate, a wide-angle lens, JPEG, 19 of 58 frames motion-blurred, labelled by hand
without our detector.

The user tells the ball's colour and size once, as the README says (``--ball-colour``, read off
one frame; ``--radius``, the labels' median rounded), and tracks the recording in order.
Measured (this command, the 58 frames): every frame ``ok``; sharp frames median 1.09 px from the
label, 38 of 39 within 3 px, max 3.3 px; blurred frames median 2.4 px (before the chroma's
variance floor of the colour fit, ``vision.appearance.CHROMA_FLOOR``, and the chroma brought to
the ball colour's lightness, ``CHROMA_LIGHTNESS_CAP``: 1.39 px, 33 of 39, 4.0 px, 3.2 px). The labels themselves are
good to about 0.3-1 px on sharp balls and 1-2 px on blurred ones (their README), so the bounds
are the measured figures with about 40 % margin; they catch a finder that loses the ball or
centres on a highlight (several px), not a tenth of a pixel.
"""
from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np

from ballbeam.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "real"


def test_pixel_mode_tracks_the_real_webcam_recording(tmp_path, capsys):
    frames = tmp_path / "frames"
    frames.mkdir()
    labels = {}
    for r in csv.DictReader(open(DATA / "labels.csv")):
        if r["source"] == "plate-webcam" and "test1_" in r["file"]:
            shutil.copy(DATA / r["file"], frames / Path(r["file"]).name)
            labels[Path(r["file"]).name] = r
    assert len(labels) == 58
    out = tmp_path / "track.csv"
    rc = main(["track", str(frames), "-o", str(out), "--ball-colour", "2,70,8", "--radius", "30", "--no-progress"])
    capsys.readouterr()
    assert rc == 0
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 58                            # one row per frame, in order
    err = {"0": [], "1": []}
    for row in rows:
        assert row["status"] == "ok", row
        lab = labels[Path(row["source"]).name]
        err[lab["blurred"]].append(float(np.hypot(float(row["x_px"]) - float(lab["x_px"]),
                                                  float(row["y_px"]) - float(lab["y_px"]))))
    sharp, blurred = np.array(err["0"]), np.array(err["1"])
    assert len(sharp) == 39 and len(blurred) == 19
    assert np.median(sharp) <= 1.5
    assert np.count_nonzero(sharp <= 3.0) >= 35
    assert sharp.max() <= 5.5
    assert np.median(blurred) <= 3.6


def test_a_told_colour_finds_the_ball_where_the_wide_first_look_merges_it_with_the_wall():
    """Frame 1049, cold: a sharp green ball on the beige plate. The told colour's wide first
    look (tolerance 30) takes the beige in with the ball and finds no circle; the told colour
    at its own tolerance finds it (it was no_ball). Our centre is 3.0 px from the label here:
    the colour fit misses the ball's dark limb by 2-3 px of radius on this footage (the
    benchmark's misses); the bound, 4 px, catches a lost ball or a circle elsewhere."""
    import cv2

    from calibration.rig import DetectionSettings
    from vision.pixel_tracker import PixelTracker
    from vision.types import Frame, Status

    lab = next(r for r in csv.DictReader(open(DATA / "labels.csv")) if r["file"].endswith("test1_f01049.jpg"))
    img = cv2.imread(str(DATA / lab["file"]), cv2.IMREAD_COLOR)
    det = PixelTracker(DetectionSettings(polarity="auto", ball_radius_px=28.0, ball_colour_bgr=(2, 70, 8))).measure(
        Frame(img, 0.0, 0))
    assert det.status is Status.OK
    assert np.hypot(det.x_px - float(lab["x_px"]), det.y_px - float(lab["y_px"])) <= 4.0


def test_no_ball_is_reported_in_windows_of_the_footage_without_it():
    """Windows (240 x 180) of every third video frame away from the ball (more than 2.5 radii
    outside), cold, the ball's colour and radius told: none may be ``ok``. Two were before:
    the lamp's glare and a grey patch cut by the window's edge, fitted as discs centred on
    or beyond the edge with 37-40 % of their outline (now a centre outside the frame is not a
    measurement, and a disc the frame's edge cuts needs 45 % of its rays, as a partly hidden
    one does). The same windows as ``benchmarks/bench_real_frames.py``."""
    import cv2

    from calibration.rig import DetectionSettings
    from vision.pixel_tracker import PixelTracker
    from vision.types import Frame, Status

    rows = [r for r in csv.DictReader(open(DATA / "labels.csv")) if "test1_" in r["file"]]
    ww, wh = 240, 180
    n, found = 0, []
    for r in rows[::3]:
        img = cv2.imread(str(DATA / r["file"]), cv2.IMREAD_COLOR)
        H, W = img.shape[:2]
        x, y, rad = float(r["x_px"]), float(r["y_px"]), float(r["radius_px"])
        for x0, y0 in ((0, 0), (W - ww, 0), (0, H - wh), (W - ww, H - wh)):
            cx, cy = min(max(x, x0), x0 + ww), min(max(y, y0), y0 + wh)
            if np.hypot(cx - x, cy - y) > 2.5 * rad:
                win = np.ascontiguousarray(img[y0:y0 + wh, x0:x0 + ww])
                det = PixelTracker(DetectionSettings(polarity="auto", ball_radius_px=29.0,
                                                     ball_colour_bgr=(2, 70, 8))).measure(Frame(win, 0.0, 0))
                n += 1
                if det.status is Status.OK:
                    found.append((r["file"], det.x_px, det.y_px))
                break
    assert n == 20
    assert found == []
