"""A second look at a noisy frame: how noisy it is, and the frame smoothed for the ball's size.

What this module is for: a camera with high gain (a dim lab, a cheap sensor, a small far ball)
gives frames whose per-pixel noise is a large part of the ball's contrast. The edge fit then
finds the outline on too few rays and the threshold breaks the ball's blob into specks, so the
ball is not found although a person sees it at once. A Gaussian blur of a fraction of the ball's
radius averages the noise away and leaves a disc's centre where it was (the blur is symmetric;
it widens the edge, which the fit's edge width absorbs); a blur along the beam's image averages
the noise on its straight edge and keeps the edge's profile across it (:func:`smoothed_along`).
The sensor (:meth:`vision.sensor.BallSensor._second_look`) uses them only on a noisy frame
(:func:`noise_sigma`) whose first look found no ball, no beam angle or only a weak candidate, so
every frame its first look measures is measured exactly as before; the calibration
(:mod:`ballbeam.calibrate_rig`) on a noisy camera's teach-in images.

Not for: the synthetic camera's noise model (:mod:`vision.synthetic.photometry`).
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from vision.appearance import to_grey

#: rows of the frame used for the noise estimate: every this many (the estimate is a median of
#: tens of thousands of differences either way)
NOISE_ROW_STEP = 4


def noise_sigma(image: np.ndarray) -> float:
    """The frame's per-pixel noise, grey levels (a robust estimate).

    The median absolute difference of horizontally adjacent pixels (every
    ``NOISE_ROW_STEP``-th row of the grey frame), as the standard deviation of Gaussian noise
    (``1.4826 MAD / sqrt 2``). Edges and texture are few of the differences and leave the median
    where the flat parts put it. Integer grey levels round the median: 0 or 1.05 on clean frames
    (rendered, webcam JPEG), 8.4 on a frame with Gaussian noise of sigma 8 added.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8 array
    """
    g = to_grey(image) if image.ndim == 3 else image
    rows = g[::NOISE_ROW_STEP].astype(np.int16)
    if rows.shape[1] < 2:
        return 0.0
    d = np.abs(np.diff(rows, axis=1))
    return 1.4826 * float(np.median(d)) / math.sqrt(2.0)


def smoothing_sigma_px(noise: float, radius_px: float, *, per_level: float = 0.25,
                       max_fraction_of_radius: float = 0.25, max_px: float = 3.0) -> float:
    """The blur for a second look: ``per_level`` px per grey level of noise (1 px leaves a
    quarter of white noise's standard deviation, 2 px an eighth), at least 1 px, at most
    ``max_fraction_of_radius`` of the ball's radius (so that a small ball stays a disc) and
    ``max_px``."""
    return float(min(max(1.0, per_level * noise), max_fraction_of_radius * radius_px, max_px))


def smoothed(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """The frame blurred by a Gaussian of ``sigma_px`` (every channel; borders reflected), uint8."""
    return cv2.GaussianBlur(image, (0, 0), sigma_px, borderType=cv2.BORDER_REFLECT)


def along_line_sigma_px(noise: float, *, per_level: float = 0.5, min_px: float = 2.0, max_px: float = 8.0) -> float:
    """The blur along the beam for the beam's angle on a noisy frame: ``per_level`` px per grey
    level of noise, within [``min_px``, ``max_px``] (4 px at noise 8: a quarter of the noise's
    standard deviation left in the edge profile across the beam)."""
    return float(min(max(min_px, per_level * noise), max_px))


def smoothed_along(image: np.ndarray, direction: tuple[float, float], sigma_px: float) -> np.ndarray:
    """The frame blurred by a 1-D Gaussian of ``sigma_px`` along an image direction (the beam's),
    uint8: a straight edge along it keeps its profile across, the noise on that profile is
    averaged over the edge's length.

    The kernel is the Gaussian sampled at whole steps along the direction's major axis and split
    linearly between the two nearest pixels across it (a sheared line).

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8 array
    direction : (dx, dy)
        The line's direction in the image (any length).
    sigma_px : float
        Standard deviation along the line, pixels (measured along the line).
    """
    dx, dy = float(direction[0]), float(direction[1])
    n = math.hypot(dx, dy)
    if not n > 0 or not sigma_px > 0:
        return image
    dx, dy = dx / n, dy / n
    swap = abs(dy) > abs(dx)            # the line is steeper than 45 degrees: step along y
    major, minor = (dy, dx) if swap else (dx, dy)
    slope = minor / major               # |slope| <= 1
    step = math.sqrt(1.0 + slope * slope)   # the line's length per step along the major axis
    sig_steps = sigma_px / step
    K = max(1, int(math.ceil(3.0 * sig_steps)))
    M = int(math.ceil(K * abs(slope))) + 1
    kern = np.zeros((2 * M + 1, 2 * K + 1), np.float32)
    for i in range(-K, K + 1):
        w = math.exp(-0.5 * (i / sig_steps) ** 2)
        off = i * slope
        j0 = math.floor(off)
        f = off - j0
        kern[M + j0, K + i] += w * (1.0 - f)
        if f > 0:
            kern[M + j0 + 1, K + i] += w * f
    kern /= kern.sum()
    if swap:
        kern = kern.T.copy()
    return cv2.filter2D(image, -1, kern, borderType=cv2.BORDER_REFLECT)
