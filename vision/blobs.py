"""Connected components of a foreground mask, with the shape measures used to gate them.

Circularity is measured on the filled outer contour (holes such as a specular highlight on a
steel ball are filled) from its second moments, because the isoperimetric ratio of a digital
contour is biased low for small blobs (a 3 px disc scores 0.76)::

    circularity = sqrt(lambda_min / lambda_max) * min(A, A_e) / max(A, A_e),
    A_e = 4 pi sqrt(lambda_min lambda_max)    (area of the ellipse with the same moments)

A disc scores 1 at any size, an ellipse its axis ratio, a bar or a ragged blob much less
(a square scores 0.95: the sub-pixel stage rejects it from its edge residuals).
This module does not decide which blob is the ball (see ``vision.detector``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vision.kernels import active_kernels
from vision.threshold import binarize


@dataclass(frozen=True)
class Blob:
    """One connected component, in the mask's pixel coordinates.

    Attributes
    ----------
    x_px, y_px : float
        Centroid of the filled outer contour (binary centroid).
    area_px : float
        Filled area, pixels.
    radius_px : float
        Radius of the disc of the same area.
    circularity : float
        ``4 pi A / P^2`` in [0, 1] (see the module docstring).
    bbox : tuple of int
        (x, y, w, h).
    axes_px : (float, float)
        Semi-axes (major, minor) of the ellipse with the same second moments (a motion streak's
        length and width); equal for a disc.
    angle_rad : float
        Direction of the major axis (x right, y down), radians.
    """

    x_px: float
    y_px: float
    area_px: float
    radius_px: float
    circularity: float
    bbox: tuple[int, int, int, int]
    axes_px: tuple[float, float] = (math.nan, math.nan)
    angle_rad: float = 0.0

    @property
    def axis_ratio(self) -> float:
        """Minor over major semi-axis (1 for a disc)."""
        a, b = self.axes_px
        return b / a if a > 0 else 1.0

    @property
    def ellipse_fill(self) -> float:
        """Area over the area of the equal-moment ellipse (or its inverse, the smaller): near 1
        for a disc, an ellipse or a motion streak, less for a ragged or hollow shape."""
        a, b = self.axes_px
        ae = math.pi * a * b
        return min(self.area_px, ae) / max(self.area_px, ae) if ae > 0 else 0.0


def find_blobs(mask: np.ndarray, min_area_px: float = 1.0, max_area_px: float = math.inf,
               max_blobs: int = 64) -> list[Blob]:
    """Components of ``mask`` with ``min_area_px <= area <= max_area_px``.

    Parameters
    ----------
    mask : (H, W) uint8 array, 0 or 255
    min_area_px, max_area_px : float
        Area gate on the component's pixel count (before hole filling).
    max_blobs : int
        Only the ``max_blobs`` largest components within the gate are measured.

    Returns
    -------
    list of Blob, largest first
    """
    # label only the bounding box of the foreground (usually the ball and a few specks: a
    # fraction of the image), with 16-bit labels when they cannot overflow (8-connected
    # components of an H x W mask are at most ceil(H/2) ceil(W/2)): the same components,
    # several times faster than OpenCV's labelling with statistics on the whole mask
    bx, by, bw, bh = cv2.boundingRect(mask)
    if bw == 0 or bh == 0:
        return []
    # even origin: the labelling scans 2 x 2 blocks, and the same block grid as the whole mask's
    # numbers the components in the same order (ties in area stay in the same order)
    bw, bh, bx, by = bw + bx % 2, bh + by % 2, bx - bx % 2, by - by % 2
    sub = mask[by:by + bh, bx:bx + bw]
    small = ((bh + 1) // 2) * ((bw + 1) // 2) < 65535
    n, labels, stats, cents = cv2.connectedComponentsWithStatsWithAlgorithm(
        sub, 8, cv2.CV_16U if small else cv2.CV_32S, cv2.CCL_DEFAULT)
    if n <= 1:
        return []
    areas = stats[1:, cv2.CC_STAT_AREA]
    # a hole-filled ball may have more area than its pixel count; gate generously here
    keep = np.nonzero((areas >= min_area_px) & (areas <= max_area_px))[0] + 1
    if len(keep) == 0:
        return []
    keep = keep[np.argsort(-stats[keep, cv2.CC_STAT_AREA])][:max_blobs]
    out = []
    for i in keep:
        x, y, w, h = (int(v) for v in stats[i, :4])
        crop = (labels[y:y + h, x:x + w] == i).astype(np.uint8)
        out.append(_measure(crop, x + bx, y + by, w, h, float(stats[i, cv2.CC_STAT_AREA]),
                            (cents[i][0] + bx, cents[i][1] + by)))
    return out


def _measure(crop: np.ndarray, x: int, y: int, w: int, h: int, count: float, cent) -> Blob:
    contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(contours, key=len)
    per = cv2.arcLength(c, True)
    poly_area = cv2.contourArea(c)
    # the polygon runs through boundary pixel centres: grow it by half a pixel all round
    area = max(poly_area + 0.5 * per + math.pi / 4, count)
    if len(c) >= 3 and poly_area > 0:
        filled = np.zeros_like(crop)
        cv2.drawContours(filled, [c], 0, 1, -1)
        m = cv2.moments(filled, binaryImage=True)
        cx, cy = m["m10"] / m["m00"] + x, m["m01"] / m["m00"] + y
        a, b, d = m["mu20"] / m["m00"], m["mu11"] / m["m00"], m["mu02"] / m["m00"]
        tr, det = a + d, max(a * d - b * b, 1e-12)
        disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
        lmax, lmin = tr / 2 + disc, max(tr / 2 - disc, 1e-12)
        # moments of pixel squares: each pixel adds 1/12 to the variance
        area_e = 4 * math.pi * math.sqrt(max(lmin - 1 / 12, 1e-12) * max(lmax - 1 / 12, 1e-12))
        area = max(float(m["m00"]), count)
        circ = math.sqrt(lmin / lmax) * min(area, area_e) / max(area, area_e)
        # a uniform ellipse of semi-axis s has variance s^2 / 4 along it
        axes = (2.0 * math.sqrt(max(lmax - 1 / 12, 1e-12)), 2.0 * math.sqrt(max(lmin - 1 / 12, 1e-12)))
        angle = 0.5 * math.atan2(2.0 * b, a - d)
    else:  # one- or two-pixel-wide components
        cx, cy = float(cent[0]), float(cent[1])
        circ = 1.0 if count <= 4 and w <= 2 and h <= 2 else 0.0
        axes, angle = (math.sqrt(area / math.pi),) * 2, 0.0
    return Blob(cx, cy, area, math.sqrt(area / math.pi), circ, (x, y, w, h), axes, angle)


def blobs_above(image: np.ndarray, threshold: int, min_area_px: float = 1.0, max_area_px: float = math.inf,
                max_blobs: int = 64) -> list[Blob]:
    """``find_blobs(binarize(image, threshold), ...)``: the components of the pixels brighter than
    ``threshold``; with the compiled kernels, in one call (``vision.search_kernels.label_blobs``,
    the same components in the same order with the same measures)."""
    kern = active_kernels()
    if kern is None:
        return find_blobs(binarize(image, threshold), min_area_px, max_area_px, max_blobs)
    areas, stats, meas = kern.label_blobs(np.ascontiguousarray(image), int(threshold), float(min_area_px),
                                          float(max_area_px))
    if np.any((meas[:, 9] > 0) & (areas > 2)):
        # a thin component (a contour without area): its perimeter is the reference's business
        return find_blobs(binarize(image, threshold), min_area_px, max_area_px, max_blobs)
    out = []
    for i in np.argsort(-areas)[:max_blobs].tolist():     # (as find_blobs orders them: int32 areas)
        cx, cy, area, circ, a, b, angle = meas[i, :7].tolist()
        x, y, w, h = stats[i].tolist()
        out.append(Blob(cx, cy, area, math.sqrt(area / math.pi), circ, (x, y, w, h), (a, b), angle))
    return out
