"""A chessboard's square told from a ball (vision/checker.py), on frames drawn here."""
import math

import cv2
import numpy as np
import pytest

from vision.checker import corner_junctions, is_chessboard_square


def _draw(shapes, blur: float, noise: float, seed: int, size=(120, 160), wall: float = 150.0) -> np.ndarray:
    """A wall with ``shapes`` (callables (xx, yy) -> (mask, level)) drawn 4x supersampled, then
    blurred and noised."""
    ss, (H, W) = 4, size
    yy, xx = np.mgrid[0:H * ss, 0:W * ss]
    xx = (xx + 0.5) / ss - 0.5
    yy = (yy + 0.5) / ss - 0.5
    img = np.full(xx.shape, wall)
    for shape in shapes:
        m, level = shape(xx, yy)
        img = np.where(m, level, img)
    img = img.reshape(H, ss, W, ss).mean(axis=(1, 3))
    if blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur)
    img = img + np.random.default_rng(seed).normal(0.0, noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _board(cx, cy, side, n, rot, margin=0.6):
    """An n x n chessboard (white margin of ``margin`` squares) centred at (cx, cy), rotated."""
    c, s = math.cos(rot), math.sin(rot)

    def shape(xx, yy):
        u = (c * (xx - cx) + s * (yy - cy)) / side + n / 2
        v = (-s * (xx - cx) + c * (yy - cy)) / side + n / 2
        inside = (u >= 0) & (u < n) & (v >= 0) & (v < n)
        dark = (np.floor(u).astype(int) + np.floor(v).astype(int)) % 2 == 0
        level = np.where(inside & dark, 40.0, 235.0)
        return (u >= -margin) & (u < n + margin) & (v >= -margin) & (v < n + margin), level
    return shape


def _disc(cx, cy, r, level):
    return lambda xx, yy: ((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r, level)


def _band(y0, y1, level, x0=-1e9, x1=1e9):
    return lambda xx, yy: ((yy >= y0) & (yy < y1) & (xx >= x0) & (xx < x1), level)


@pytest.mark.parametrize("side, rot, blur, noise", [(16, 0.0, 0.8, 2.0), (16, 0.35, 1.5, 2.0),
                                                    (12, -0.2, 0.8, 6.0), (20, 0.1, 2.0, 3.0)])
def test_a_boards_squares_are_told_by_their_corners(side, rot, blur, noise):
    """The middle square of a 6 x 6 board (four X-junctions) and a square on its edge (two) are
    chessboard squares at the radius a disc fit gives them (0.55 of the side, between the
    inscribed and the circumscribed circle's), rotated, blurred 0.8-2 px, noisy."""
    cx, cy = 80.0, 60.0
    img = _draw([_board(cx, cy, side, 6, rot)], blur, noise, seed=side)
    c, s = math.cos(rot), math.sin(rot)
    for du, dv in ((0.5, 0.5), (2.5, -0.5)):      # the square right of the middle; the edge column's
        x = cx + side * (c * du - s * dv)
        y = cy + side * (s * du + c * dv)
        assert is_chessboard_square(img, x, y, 0.55 * side), (du, dv, corner_junctions(img, x, y, 0.55 * side))


@pytest.mark.parametrize("seed", range(4))
def test_a_ball_on_a_beam_or_rods_before_clutter_is_not_a_square(seed):
    """A dark ball resting on a dark beam, on two rods, touching a box's corner or in front of a
    striped poster, blurred and noisy: no two X-junctions 90 or 180 degrees apart around it (a
    rod seen through the small circle is a line, its mean at the wall's level; the box's corner
    an L)."""
    rng = np.random.default_rng(seed)
    r = float(rng.uniform(7.0, 14.0))
    cx, cy = 80.0 + rng.uniform(-1, 1), 55.0 + rng.uniform(-1, 1)
    scenes = [
        [_band(cy + r, cy + r + 6, 60.0), _disc(cx, cy, r, 45.0)],
        [_band(cy + 0.6 * r, cy + 0.6 * r + 3, 70.0), _band(cy + 0.95 * r, cy + 0.95 * r + 3, 70.0),
         _disc(cx, cy, r, 45.0)],
        [_band(cy - 2 * r, cy + 0.2 * r, 235.0, cx + 0.8 * r, cx + 4 * r), _disc(cx, cy, r, 45.0)],
        [lambda xx, yy: ((np.floor((xx + yy) / (0.8 * r)) % 2 == 0), 200.0), _disc(cx, cy, r, 45.0)],
    ]
    for k, shapes in enumerate(scenes):
        img = _draw(shapes, blur=float(rng.uniform(0.6, 1.8)), noise=float(rng.uniform(1.0, 6.0)), seed=seed)
        assert not is_chessboard_square(img, cx, cy, r), (k, r, corner_junctions(img, cx, cy, r))
