"""The level teach-in images' balls in order along the beam (``ballbeam.calibrate_rig``): a ball
found in the wrong place (another round thing, under heavy noise) puts the positions out of
order along the balls' line, and the fit of the line refused the whole calibration."""
from __future__ import annotations

import pytest

from ballbeam.calibrate_rig import _in_order, level_subset
from calibration.rig import BeamGeometry
from calibration.teach_in import TeachPoint, fit_teach_in, nominal_camera
from calibration.validate import CalibrationError

CAMERA = nominal_camera(640, 480)
BEAM = BeamGeometry(length_m=1.0, pivot_from_left_m=0.5)


def _points(xs_px, positions_m, y_px=240.0):
    return [TeachPoint(s, x, y_px + 0.05 * x, "ball", f"teach_{k}.png")
            for k, (x, s) in enumerate(zip(xs_px, positions_m))]


def test_the_largest_set_in_order_is_kept():
    # 500 px per metre, one ball (the second) found 250 px right of where it is
    pts = _points([70.0, 420.0, 270.0, 370.0, 470.0], [0.1, 0.3, 0.5, 0.7, 0.9])
    assert _in_order(pts, CAMERA) == [0, 2, 3, 4]
    # in order already: all kept
    pts = _points([70.0, 170.0, 270.0, 370.0], [0.1, 0.3, 0.5, 0.7])
    assert _in_order(pts, CAMERA) == [0, 1, 2, 3]


def test_a_ball_out_of_order_is_left_out_of_the_level_set():
    """Before: ``level_subset`` returned every point and the line's fit refused ("the positions
    do not increase along the beam's image"); the caller now searches the left-out image again
    where the line puts its ball."""
    pts = _points([70.0, 420.0, 270.0, 370.0, 470.0], [0.1, 0.3, 0.5, 0.7, 0.9])
    with pytest.raises(CalibrationError, match="do not increase"):
        fit_teach_in(pts, CAMERA, BEAM)          # (what the caller got before)
    assert level_subset(pts, CAMERA, BEAM, projective=None) == [0, 2, 3, 4]
