"""Adaptive thresholding of the ball against its surroundings, for either polarity.

Method (lighting-invariant by construction). The image is first turned "ball-up": kept as it is
for a bright ball (``polarity="bright"``) and inverted for a dark or shiny steel ball
(``polarity="dark"``). Inside the search region (a ROI around the beam's image, or around the
predicted ball position when tracking) two levels are read from the grey-level histogram:

* the *background* level: the median of the region (the ball covers a small part of it);
* the *ball* level: the grey value reached by the brightest ``k`` pixels, with ``k`` a fraction
  (``ball_fraction``) of the ball's expected area, so that a specular highlight or a few hot
  pixels smaller than that do not set it.

The threshold is halfway between the two. Scaling the image (lamps dimmed to half, camera gain)
or adding an offset moves both levels alike, so the threshold follows. When the two levels are
closer than ``min_contrast`` grey levels there is no ball in the region and the threshold is
returned as 256 (nothing passes). This is not a segmentation of the beam or the scene; the
sub-pixel stage (``vision.subpixel``) uses local levels around the ball, not this threshold.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.kernels import active_kernels


@dataclass(frozen=True)
class Levels:
    """Grey levels read from one region (ball-up image, 0..255).

    Attributes
    ----------
    threshold : int
        Pixels ``> threshold`` are foreground; 256 when there is no contrast.
    background : float
        Median grey level of the region.
    ball : float
        Level reached by the brightest ``k`` pixels.
    """

    threshold: int
    background: float
    ball: float

    @property
    def contrast(self) -> float:
        """Ball level minus background, grey levels."""
        return self.ball - self.background


def ball_up(image: np.ndarray, polarity: str) -> np.ndarray:
    """The image with the ball brighter than its surroundings.

    Parameters
    ----------
    image : (H, W) uint8 array
    polarity : {"bright", "dark"}
        "dark" inverts (dark ball or shiny steel ball on a bright scene).
    """
    if polarity == "bright":
        return image
    if polarity == "dark":
        return cv2.bitwise_not(image)
    raise ValueError(f"polarity: expected 'bright' or 'dark', got {polarity!r}")


def region_levels(image: np.ndarray, expected_area_px: float, *, ball_fraction: float = 0.3,
                  min_contrast: float = 6.0) -> Levels:
    """Background level, ball level and threshold of a region of a ball-up image.

    Parameters
    ----------
    image : (h, w) uint8 array
        The region (a view is fine).
    expected_area_px : float
        Expected ball area in this image's pixels (0 when unknown: 0.2 % of the region).
    ball_fraction : float
        ``k = ball_fraction * expected_area_px`` brightest pixels set the ball level.
    min_contrast : float
        Below this difference (grey levels) between the two levels, no threshold (256).

    Returns
    -------
    Levels
    """
    n = image.size
    hist = cv2.calcHist([image], [0], None, [256], [0, 256]).ravel()
    cum = np.cumsum(hist)
    background = float(np.searchsorted(cum, 0.5 * n))
    area = expected_area_px if expected_area_px > 0 else 0.002 * n
    k = max(3.0, min(ball_fraction * area, 0.25 * n))
    # from the top: first grey level g such that count(>= g) >= k
    ball = float(np.searchsorted(cum, n - k))
    if ball - background < min_contrast:
        return Levels(256, background, ball)
    return Levels(int(0.5 * (background + ball)), background, ball)


def binarize(image: np.ndarray, threshold: int) -> np.ndarray:
    """Foreground mask (uint8 0/255) of pixels brighter than ``threshold`` (256: all zero)."""
    if threshold >= 255:
        return np.zeros_like(image)
    _, out = cv2.threshold(image, threshold, 255, cv2.THRESH_BINARY)
    return out


def coarse_levels(up: np.ndarray, region: tuple[int, int, int, int], scale: int, expected_area_px: float,
                  min_contrast: float = 6.0) -> tuple[np.ndarray, Levels]:
    """The search region's coarse copy (area-averaged by an integer ``scale``: the ball a few
    pixels across) and its :func:`region_levels`.

    Parameters
    ----------
    up : (H, W) uint8 array
        Ball-up image.
    region : (x0, y0, x1, y1)
        Half-open pixel bounds inside the image.
    scale : int
        1 = the region itself.
    expected_area_px, min_contrast
        As for :func:`region_levels` (the area in the coarse copy's pixels).

    Returns
    -------
    (sub, Levels) : ((y1 - y0) // scale, (x1 - x0) // scale) uint8 array and its levels
    """
    x0, y0, x1, y1 = region
    s = int(scale)
    kern = active_kernels()
    if kern is not None and (x1 - x0) >= s and (y1 - y0) >= s:
        sub, thr, bg, ball = kern.coarse_levels(np.ascontiguousarray(up), int(x0), int(y0), int(x1), int(y1), s,
                                                float(expected_area_px),
                                                0.3, float(min_contrast))
        return sub, Levels(int(thr), bg, ball)
    sub = up[y0:y1, x0:x1]
    if s > 1:
        w, h = (x1 - x0) // s, (y1 - y0) // s
        sub = cv2.resize(sub[:h * s, :w * s], (w, h), interpolation=cv2.INTER_AREA)
    return sub, region_levels(sub, expected_area_px, min_contrast=min_contrast)
