"""The detection image of a colour rig computed only where a search can look."""
from __future__ import annotations

import numpy as np

from calibration.rig import DetectionSettings
from vision.appearance import detection_image, detection_image_near


def test_the_likelihood_near_a_box_is_the_whole_frames_there_and_zero_elsewhere():
    """Lab per pixel: inside the box grown by the margin the same values as the whole frame's
    likelihood, 0 (not the ball) outside; a box covering most of the frame, the whole frame's."""
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (300, 400, 3), dtype=np.uint8)
    img[100:140, 200:240] = (40, 60, 220)                    # a red patch: likelihood high
    s = DetectionSettings(polarity="auto", ball_radius_px=20.0, ball_colour_bgr=(40, 60, 220))
    whole = detection_image(img, s)
    near = detection_image_near(img, s, (190, 90, 250, 150), 12.0)
    assert np.array_equal(near[78:162, 178:262], whole[78:162, 178:262])
    assert not near[:78].any() and not near[162:].any() and not near[:, :178].any() and not near[:, 262:].any()
    assert whole[120, 220] > 200 and near[120, 220] == whole[120, 220]
    assert np.array_equal(detection_image_near(img, s, (0, 0, 400, 290), 12.0), whole)
    grey = DetectionSettings(polarity="dark", ball_radius_px=20.0)
    assert np.array_equal(detection_image_near(img, grey, (190, 90, 250, 150), 12.0), detection_image(img, grey))
