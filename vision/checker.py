"""Is a found "ball" a chessboard's square? The X-junctions at its corners say so.

A calibration board in view (on the beam for ``--plane``, held up for ``calibrate camera``) is a
grid of squares the ball's size and polarity: a blurred or noisy square passes the blob gates and
the disc fit now and then (POV-Ray rigs' ``board_on_beam`` views under the changes of
``benchmarks/bench_robustness.py``: 8 of its 12 ``ok`` on frames without a ball were squares,
looked at in a scratch run).
What no ball has around it is the square's corners: each is an X-junction (four sectors
alternating dark and bright) about ``sqrt(2)`` times the fitted radius from its centre, and an
inner square has four, one on the board's edge two, 90 or 180 degrees apart.

At an X-junction a small circle around the point crosses four sectors of two levels: its samples'
second angular harmonic is large, the first small (a straight edge through the point gives the
first, an L-corner both), and their mean lies half-way between the extremes (a thin line through
the point gives the second harmonic too, but its mean lies at the background's level).
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from vision.appearance import disc_ring_medians

#: the annulus searched for corners, in fitted radii: a square of side s fitted as a disc has
#: r between s/2 and s/sqrt(2), its corners at 1.0-1.41 r (1.2-1.7 with the blur's rounding)
CORNER_RADII = (1.15, 1.3, 1.45, 1.6, 1.75)
#: directions searched around the candidate (degrees apart)
CORNER_STEP_DEG = 5.0
#: samples on the small circle around each trial point
RING_SAMPLES = 16
#: the small circle's radius, in fitted radii (and at least RING_MIN_PX): small enough not to
#: reach the ball's own edge from 1.15 r, large enough to cross a blurred junction's sectors
RING_RADII, RING_MIN_PX = 0.3, 1.6
#: an X-junction: the second harmonic's amplitude at least this share of the samples' range
#: (a clean X: 4 / pi / 2 = 0.64), the first harmonic under this share of the second, the mean
#: within this share of the range from the middle, and the range at least this share of the
#: candidate's own contrast (its inside against the annulus)
MIN_X_SHARE, MAX_FIRST_OVER_SECOND, MAX_MEAN_OFF, MIN_RANGE_SHARE = 0.45, 0.4, 0.2, 0.6
#: the X's sector of the candidate's level within this of the direction back to the candidate
#: (degrees; the sector is 90 wide: a centre fitted off the square's, a corner seen obliquely).
#: From a scratch run on POV-Ray's frames under bench_robustness.py's changes: the boards'
#: squares taken for balls 0-15 off; at 35 three balls were refused (where a striped poster's
#: stripes or the rods meet the ball's outline: 26-34 off), at 25 none (the bench's counts)
MAX_SECTOR_OFF_DEG = 25.0
#: two corners of one square lie 90 or 180 degrees apart as seen from it, within this (degrees;
#: perspective and a centre fitted off the square's move them)
PAIR_SEPARATION_TOL_DEG = 25.0
#: two junctions of one board have axes parallel or perpendicular within this (degrees)
MAX_AXES_DISAGREE_DEG = 15.0
#: junctions closer than this (degrees, seen from the candidate) are one
JUNCTION_SEPARATION_DEG = 30.0


_ANGLES = np.deg2rad(np.arange(0.0, 360.0, CORNER_STEP_DEG))
_COS, _SIN = np.cos(_ANGLES), np.sin(_ANGLES)
_PSI = np.arange(RING_SAMPLES) * (2 * math.pi / RING_SAMPLES)
_COS_PSI, _SIN_PSI = np.cos(_PSI), np.sin(_PSI)
_E1, _E2 = np.exp(-1j * _PSI), np.exp(-2j * _PSI)


def corner_junctions(grey: np.ndarray, x_px: float, y_px: float, radius_px: float) -> list[tuple[float, float]]:
    """The X-junctions around a candidate, as (direction from its centre, the X's bright axis),
    both in degrees (the axis modulo 180).

    Parameters
    ----------
    grey : (H, W) uint8 array
        The frame in grey (a calibration board is black and white in any colour model).
    x_px, y_px, radius_px : float
        The candidate's fitted centre and radius.

    Returns
    -------
    list of (float, float)
        One per junction found (the strongest point of each cluster of directions), empty when
        none.
    """
    r = float(radius_px)
    if not (r > 0 and math.isfinite(x_px) and math.isfinite(y_px)):
        return []
    ang = _ANGLES
    rho = max(RING_MIN_PX, RING_RADII * r)
    # the frame's part the samples reach (remap of the whole frame would convert it all)
    H, W = grey.shape[:2]
    m = CORNER_RADII[-1] * r + rho + 2
    x0, y0 = max(0, int(x_px - m)), max(0, int(y_px - m))
    x1, y1 = min(W, int(math.ceil(x_px + m)) + 1), min(H, int(math.ceil(y_px + m)) + 1)
    if x1 - x0 < 2 or y1 - y0 < 2:
        return []
    crop = np.ascontiguousarray(grey[y0:y1, x0:x1], dtype=np.float32)
    dist = np.asarray(CORNER_RADII) * r
    px = (x_px - x0) + dist[:, None] * _COS[None, :]          # (D, A) trial points, crop pixels
    py = (y_px - y0) + dist[:, None] * _SIN[None, :]
    sx = (px[..., None] + rho * _COS_PSI).astype(np.float32)     # (D, A, S)
    sy = (py[..., None] + rho * _SIN_PSI).astype(np.float32)
    D, A, S = sx.shape
    g = cv2.remap(crop, sx.reshape(D * A, S), sy.reshape(D * A, S),
                  cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).reshape(D, A, S).astype(np.float64)
    c1 = np.abs(g @ _E1) * (2.0 / S)
    z2 = g @ _E2 * (2.0 / S)
    c2 = np.abs(z2)
    lo, hi = g.min(axis=2), g.max(axis=2)
    span = hi - lo
    mean_off = np.abs(g.mean(axis=2) - 0.5 * (lo + hi))
    contrast = _own_contrast(grey, x_px, y_px, r)
    # the sector of the X that points back at the candidate has the candidate's level (a bright
    # square: the bright axis along the direction from it; a dark one: across it); the sector is
    # 90 degrees wide, so a fitted centre off the square's still lies within it
    bright_axis = -np.angle(z2) / 2.0          # (D, A), radians mod pi (sum g e^-2ipsi: e^-2i axis)
    expected = ang[None, :] + (0.0 if contrast >= 0 else 0.5 * math.pi)
    off = np.abs((bright_axis - expected + 0.5 * math.pi) % math.pi - 0.5 * math.pi)
    ok = ((c2 >= MIN_X_SHARE * span) & (c1 <= MAX_FIRST_OVER_SECOND * c2) & (mean_off <= MAX_MEAN_OFF * span)
          & (span >= max(MIN_RANGE_SHARE * abs(contrast), 4.0)) & (off <= math.radians(MAX_SECTOR_OFF_DEG)))
    score = np.where(ok, c2 / np.maximum(span, 1e-9), 0.0)
    best = score.argmax(axis=0)                                  # per direction: its best distance
    out: list[tuple[float, float]] = []
    for i in sorted(range(A), key=lambda i: -score[best[i], i]):
        if score[best[i], i] <= 0:
            break
        a = i * CORNER_STEP_DEG
        if all(_apart_deg(a, b) >= JUNCTION_SEPARATION_DEG for b, _ in out):
            out.append((a, math.degrees(bright_axis[best[i], i]) % 180.0))
    return out


def is_chessboard_square(grey: np.ndarray, x_px: float, y_px: float, radius_px: float) -> bool:
    """Whether a candidate is a chessboard's square: two X-junctions or more around it, 90 or 180
    degrees apart (within ``PAIR_SEPARATION_TOL_DEG``) as seen from it, their axes parallel or perpendicular (within
    ``MAX_AXES_DISAGREE_DEG``: one board's grid), as an inner square's four corners or an edge
    square's two are (a corner square's one is not enough)."""
    j = corner_junctions(grey, x_px, y_px, radius_px)
    for i in range(len(j)):
        for k in range(i + 1, len(j)):
            sep = _apart_deg(j[i][0], j[k][0])
            axes = abs(j[i][1] - j[k][1]) % 90.0
            right = abs(sep - 90.0) <= PAIR_SEPARATION_TOL_DEG or abs(sep - 180.0) <= PAIR_SEPARATION_TOL_DEG
            if right and min(axes, 90.0 - axes) <= MAX_AXES_DISAGREE_DEG:
                return True
    return False


def _apart_deg(a: float, b: float) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _own_contrast(grey: np.ndarray, x_px: float, y_px: float, r: float) -> float:
    """Median inside 0.6 r minus the median of the annulus the corners are searched in, grey
    levels (positive: a bright candidate; 0 when either has no pixel in the frame)."""
    m = disc_ring_medians(grey, x_px, y_px, r, 0.6, (CORNER_RADII[0], CORNER_RADII[-1]))
    if m is None or not math.isfinite(m[1]):
        return 0.0
    return m[0] - m[1]
