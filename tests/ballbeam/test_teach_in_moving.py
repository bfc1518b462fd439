"""Where the teach-in images changed (``ballbeam.teach_in_balls.moving_regions``): the hints the
ball's candidates are looked for around."""
from __future__ import annotations

import cv2
import numpy as np

from ballbeam.teach_in_balls import MOVING_MAX_SIDE_PX, moving_regions


def _scene(w: int, h: int, centres, r: float) -> list[np.ndarray]:
    """Grey frames of a textured wall with a dark disc of radius ``r`` at each centre."""
    rng = np.random.default_rng(2)
    wall = cv2.GaussianBlur(rng.integers(150, 200, (h, w)).astype(np.uint8), (0, 0), 3.0)
    out = []
    for x, y in centres:
        im = wall.copy()
        cv2.circle(im, (int(round(16 * x)), int(round(16 * y))), int(round(16 * r)), 40, -1, cv2.LINE_AA, 4)
        out.append(im)
    return out


def test_a_large_images_moving_ball_is_found_at_its_full_size_place():
    """Images over ``MOVING_MAX_SIDE_PX`` are compared reduced and the blobs scaled back: each
    image's first hint on its own disc (within 3 px of 2560 x 1920, the reduction's pixel is 2),
    its radius within 10 %; the same images at a quarter of the size (not reduced) agree."""
    centres = [(400.0, 900.0), (1000.0, 950.0), (1600.0, 1000.0), (2200.0, 1050.0)]
    big = _scene(2560, 1920, centres, 60.0)
    assert max(big[0].shape) > MOVING_MAX_SIDE_PX
    for hints, (x, y) in zip(moving_regions(big), centres):
        hx, hy, hr = hints[0]
        assert np.hypot(hx - x, hy - y) <= 3.0 and abs(hr - 60.0) <= 6.0
    small = [cv2.resize(im, (640, 480), interpolation=cv2.INTER_AREA) for im in big]
    for hints, (x, y) in zip(moving_regions(small), centres):
        hx, hy, hr = hints[0]
        assert np.hypot(4 * hx + 1.5 - x, 4 * hy + 1.5 - y) <= 4.0 and abs(4 * hr - 60.0) <= 8.0
