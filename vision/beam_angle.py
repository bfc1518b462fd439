"""The beam's angle in one image, from the beam's straight edge near its expected image.

Method. Stations are spread along the image of the ball-centre line for a trial angle
(``calibration.beam_map.position_to_plane`` then ``plane_to_image``); at each station a profile
is sampled across the line (along the image of the plane's beam normal), ``+/- band_px``. The
beam's edge (its top face, or any long edge parallel to the axis: the strongest one) shows as a
peak of the profile derivative at the same offset in every row when the trial angle is right.

* No prior angle: trial angles over ``+/- max_angle_rad`` are scored by how well the rows'
  derivatives line up (the peak of their mean); the best one seeds the fit.
* The fit: in each row the edge is located to sub-pixel (parabola through the derivative peak
  near the common offset), the edge points are mapped into the plane of the ball's centre
  (``image_to_plane``), and a straight line is fitted there with outlier rejection (rows crossed
  by the ball, or by a reflection). A line parallel to the beam at another depth maps onto the
  plane with the same slope (central projection between parallel planes is a similarity), so the
  beam's front face works even though it is not in the plane of the ball's centre.
  ``alpha = -atan(dY/dX)`` (positive when the right end is down). Repeated once around the new
  angle.

Not for: the ball (``vision.detector``); the beam angle's use in metres (``vision.sensor``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from calibration.beam_map import image_to_plane, plane_to_image, position_to_plane
from calibration.rig import Rig
from vision.kernels import active_kernels, camera_arrays, read_only
from vision.small_arrays import median


@dataclass(frozen=True)
class BeamAngle:
    """A measured beam angle.

    Attributes
    ----------
    angle_rad : float
        Paper convention (right end down positive); NaN when no edge was found.
    sigma_rad : float
        One-sigma uncertainty from the line fit.
    rows_used : int
    edge_offset_px : float
        Offset of the edge used from the ball-centre line along the plane's normal, in image
        pixels at the pivot's scale (:func:`plane_scale_px`; the same offset in the plane at
        every station).
    """

    angle_rad: float
    sigma_rad: float
    rows_used: int
    edge_offset_px: float = math.nan

    @property
    def ok(self) -> bool:
        return math.isfinite(self.angle_rad)


NO_ANGLE = BeamAngle(math.nan, math.nan, 0)
#: how far the edge may be from the one followed in earlier frames, and from the calibrated one, px
_EDGE_WINDOW_PX = 6.0
_CALIBRATED_EDGE_WINDOW_PX = 3.0
#: the floor of a row's edge offset error in the line fit's weights, px: the parabola through a
#: derivative sampled every pixel is off by up to ~0.1 px, and a real beam's edge is straight
#: to about that
EDGE_FLOOR_PX = 0.1
#: fewer samples across the line (a band under 1.5 px) leave fewer than 3 derivative samples:
#: no peak to refine (and the window's neighbours would wrap around), so no angle
_MIN_PROFILE_SAMPLES = 4


@dataclass(frozen=True)
class BeamAngleParams:
    """Tuning of the beam-angle measurement (defaults live here).

    Attributes
    ----------
    stations : int
        Profiles across the beam, spread over ``span`` of its length.
    span : float
        Fraction of the beam length covered (centred on the beam's middle).
    band_px : float
        Half-length of each profile; 0 = the rig's ``search_margin_px``.
    max_angle_rad : float
        Largest beam angle searched when there is no prior.
    scan_step_rad : float
        Step of the trial angles when there is no prior.
    min_rows : int
        Fewer usable rows: no angle.
    min_row_fraction : float
        A fit from fewer rows than this fraction of the stations is not trusted (of the
        stations the ball does not hide, when the ball is excluded).
    max_sigma_rad : float
        A fit less certain than this is not trusted.
    max_step_rad : float
        Largest believable change from the prior in one frame; beyond it, all angles are searched.
    min_step, min_snr : float
        The edge's step across one pixel (grey levels), averaged over the rows, must reach
        ``min_step`` and ``min_snr`` times the rows' derivative noise over sqrt(rows), or there
        is no beam edge to measure.
    min_row_snr : float
        The median row's step must reach this many times the derivative noise.
    calibrated_window_px : float
        How far from the rig's calibrated edge offset (``DetectionSettings.beam_edge_offset_px``)
        the edge is looked for (the edge turns with the ball-centre line: within a pixel or two
        of it on a calibrated rig). The calibration's first look at a tilted teach-in image,
        before the pivot is measured, widens it where nothing is found within it
        (``ballbeam.calibrate_rig.FIRST_EDGE_WINDOW_PX``).
    faint_min_step : float
        ``min_step`` of the tracker's second try on a frame whose beam angle the first did not
        measure (:meth:`vision.sensor.BallSensor._angle`; the calibration keeps ``min_step``).
        ``min_step`` is the floor for a noise-free frame, where the noise terms are 0, and a faint
        edge defocused reaches less than 3 per pixel: POV rig yellow_far's beam edge, 6 levels,
        blurred by 1.5 px is 1.6 per pixel, its angle lost in 8 of 16 frames and their balls with
        it (lit by a gradient: 4 of 16). The second try at 1.5 (``bench_robustness.py``): blur
        135 -> 140 of 160 balls found, gradient 138 -> 142, the other changes as before. As the
        floor of every measurement (the calibration's too) it moved two rigs' calibrations
        (yellow_far 16 -> 15 found unchanged, green_clutter_colour 16 -> 15).
    """

    stations: int = 24
    span: float = 0.9
    band_px: float = 0.0
    max_angle_rad: float = 0.35
    scan_step_rad: float = 0.025
    min_rows: int = 6
    min_row_fraction: float = 0.5
    max_sigma_rad: float = 0.01
    max_step_rad: float = 0.04
    min_step: float = 3.0
    min_snr: float = 5.0
    min_row_snr: float = 3.0
    faint_min_step: float = 1.5
    calibrated_window_px: float = _CALIBRATED_EDGE_WINDOW_PX


def _geometry(rig: Rig, angles: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image points of the ball-centre line and the plane's normal there, for each angle.

    The normals are the image of one reference pixel of plane offset (:func:`plane_scale_px`):
    a profile ``pts + t * nrm`` spans the same offsets in the plane at every station, so a
    straight edge parallel to the beam, at any depth, lies at one ``t`` in every row (its map
    into the plane is a line parallel to the ball-centre line: central projection between
    parallel planes is a similarity). With unit normals it did only where the camera is square
    to the beam: seen from 35 degrees to the side (POV-Ray's oblique_wide_colour, the plane's
    scale across the beam 0.82-1.27 of the pivot's along it) an edge 22 px below the ball's line
    at the pivot lies 18-28 px below it, and the scan took other lines: its beam angles 83 mrad
    rms off, 2.6 mm (``bench_pov.py``; 2.3 mrad and 0.79 mm with the scaled profiles).

    Returns
    -------
    pts : (A, S, 2) float64, normals : (A, S, 2) float64 (image direction of the plane's up
    normal, i.e. pointing to the side where Y grows; length: the station's pixels per reference
    pixel, 1 at the pivot when level; 1 everywhere where the scale hardly changes,
    :data:`SCALED_PROFILES_MIN_CHANGE`)
    """
    A, S = len(angles), len(positions)
    aa = np.repeat(angles, S)
    pp = np.tile(positions, A)
    XY = position_to_plane(rig, pp, aa)
    up = np.column_stack([np.sin(aa), np.cos(aa)]) * _NORMAL_STEP_M
    img = plane_to_image(rig, np.vstack([XY, XY + up]))
    p, q = img[:A * S], img[A * S:]
    k0 = plane_scale_px(rig)
    if math.isfinite(k0):
        n = (q - p) / (_NORMAL_STEP_M * k0)
    else:
        n = (q - p) / np.linalg.norm(q - p, axis=1, keepdims=True)
    return p.reshape(A, S, 2), n.reshape(A, S, 2)


#: the step along the plane's normal that its image direction and scale are taken over
_NORMAL_STEP_M = 0.005
#: the profiles span the same offsets in the plane (:func:`_geometry`) where the plane's scale
#: across the beam changes along it by this share or more (over the beam at 0 and +/-0.15 rad);
#: below it unit normals, as before: the offset of a 20-25 px edge then drifts by under 2-2.5 px
#: along the beam, inside the 3 px window the calibrated edge is looked for in, while the
#: scale's change comes from the pose's least certain part (its tilt about the beam's axis,
#: seen through perspective alone; a rig's own map decides). POV-Ray's rigs as rendered
#: (``python benchmarks/bench_pov.py --scales``): 0.82-1.27 oblique_wide_colour
#: (35 deg to the side), 0.85-1.16 chrome_channel, 0.92-1.11 blue_backlit_colour, 0.94-1.09
#: green_clutter_colour, 0.95-1.06 orange_rods_colour and white_sidelit, the other seven within
#: 0.96-1.04. Chosen on their bench_pov.py tables (scratch runs, fourteenth session): scaled on
#: all, green_clutter from its images 0.47 -> 1.04 mm (its fitted tilt 2.5 -> 5.5 deg off); from
#: 0.05, green_clutter_colour with its board 0.57 -> 1.10 mm; from 0.10 (the final tables) the
#: other rigs' cells as before but blue_backlit_colour 0.24 -> 0.20 mm; oblique_wide_colour
#: from its images 2.60 -> 0.79 mm (83 -> 2.3 mrad), with its board 0/16 -> 16/16 at 0.51 mm;
#: chrome_channel from its images 16/16 at 3.86 mm -> 12/16 at 4.69 (with its board 5/16 at
#: 1.96 -> 13/16 at 4.40)
SCALED_PROFILES_MIN_CHANGE = 0.10
_SCALE_CACHE: dict = {}


def plane_scale_px(rig: Rig) -> float:
    """Image pixels per metre along the plane's normal at the ball-centre point above the pivot,
    the beam level: the reference of the profiles' offsets (``t`` and ``edge_offset_px`` are
    pixels at this scale); NaN where the scale changes along the beam by less than
    ``SCALED_PROFILES_MIN_CHANGE`` (unit normals, offsets in image pixels; cached per rig)."""
    hit = _SCALE_CACHE.get(id(rig))
    if hit is not None and hit[0] is rig:
        return hit[1]
    k0, lo, hi = plane_scale_change(rig)
    out = k0 if max(1.0 - lo, hi - 1.0) >= SCALED_PROFILES_MIN_CHANGE else math.nan
    if len(_SCALE_CACHE) > 8:
        _SCALE_CACHE.clear()
    _SCALE_CACHE[id(rig)] = (rig, out)
    return out


def plane_scale_change(rig: Rig) -> tuple[float, float, float]:
    """The plane's scale across the beam: image pixels per metre along its normal at the
    ball-centre point above the pivot, level; and its least and largest share of that over the
    beam (9 points from 5 to 95 % of the length) at 0 and +/-0.15 rad."""
    L = rig.beam.length_m
    pos = np.concatenate([[rig.beam.pivot_from_left_m], np.linspace(0.05 * L, 0.95 * L, 9)])
    aa = np.repeat([0.0, -0.15, 0.15], len(pos))
    XY = position_to_plane(rig, np.tile(pos, 3), aa)
    up = np.column_stack([np.sin(aa), np.cos(aa)]) * _NORMAL_STEP_M
    img = plane_to_image(rig, np.vstack([XY, XY + up]))
    k = np.hypot(*(img[len(aa):] - img[:len(aa)]).T) / _NORMAL_STEP_M
    ratio = k / k[0]
    return float(k[0]), float(ratio.min()), float(ratio.max())


def _across(rel: np.ndarray, nrm: np.ndarray) -> np.ndarray:
    """Distance (image pixels) of points ``rel`` (relative to each row's centre) from each row's
    line along its normal ``nrm`` (whatever its length)."""
    d = np.abs(rel[:, 0] * nrm[:, 1] - rel[:, 1] * nrm[:, 0])
    ln = np.hypot(nrm[:, 0], nrm[:, 1])
    return np.where(np.abs(ln - 1.0) < _UNIT_TOL, d, d / ln)


_GEOM_STEP_RAD = 2e-3
_GEOM_CACHE: dict = {}


def _geometry_at(rig: Rig, angles: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_geometry`, interpolated in a table over angles (computed per rig and stations as
    its rows are needed, vectorised): the tracking path's angle changes every frame.

    The table's step (2 mrad) makes linear interpolation exact to ~1e-4 px (the points move
    along circles of a few hundred pixels: error ``step^2 / 8 * |d2p/da2|``; the normals'
    directions are normalised and their lengths interpolated, so a table of unit normals gives
    unit normals); for angles
    outside the table (beyond ``+/- 0.5 rad``) the geometry is computed directly.
    """
    angles = np.asarray(angles, dtype=np.float64)
    if angles.size == 1:   # the tracking path: scalar arithmetic
        grid, pts, nrm = _geometry_table(rig, positions, float(angles.ravel()[0]))
        u1 = (float(angles.ravel()[0]) - grid[0]) / _GEOM_STEP_RAD
        i1 = math.floor(u1) if math.isfinite(u1) else -1
        if 0 <= i1 < len(grid) - 1:
            f1 = u1 - i1
            p = pts[i1] + f1 * (pts[i1 + 1] - pts[i1])
            n = nrm[i1] + f1 * (nrm[i1 + 1] - nrm[i1])
            n = _renormalised(n, nrm[i1], nrm[i1 + 1], f1)
            return p[None], n[None]
    grid, pts, nrm = _geometry_table(rig, positions, angles)
    u = (angles - grid[0]) / _GEOM_STEP_RAD
    i = np.floor(u).astype(np.intp)
    if i.min() < 0 or i.max() >= len(grid) - 1:
        return _geometry(rig, angles, positions)
    f = (u - i)[:, None, None]
    p = pts[i] + f * (pts[i + 1] - pts[i])
    n = nrm[i] + f * (nrm[i + 1] - nrm[i])
    return p, _renormalised(n, nrm[i], nrm[i + 1], f[..., 0])


def _renormalised(n: np.ndarray, n0: np.ndarray, n1: np.ndarray, f) -> np.ndarray:
    """Normals interpolated between two table rows, ``n``: their direction normalised, their
    length the rows' lengths interpolated; rows of unit normals (within ``_UNIT_TOL``) give unit
    normals, as the table of image-pixel profiles always did (the kernel,
    ``vision.track_kernels.beam_fit``, does the same per station)."""
    l0, l1 = np.sqrt((n0 * n0).sum(axis=-1)), np.sqrt((n1 * n1).sum(axis=-1))
    ln = np.where((np.abs(l0 - 1.0) < _UNIT_TOL) & (np.abs(l1 - 1.0) < _UNIT_TOL), 1.0, l0 * (1.0 - f) + l1 * f)
    n /= (np.sqrt((n * n).sum(axis=-1)) / ln)[..., None]
    return n


#: a table row's normal this close to unit length is a unit normal (:func:`_renormalised`)
_UNIT_TOL = 1e-9


#: rows of the geometry table computed at once when a tracked angle needs a row not yet computed
#: (a run's beam stays within a few blocks: a seventh of the table's projections for +/- 0.1 rad)
_GEOM_BLOCK = 16


def _geometry_table(rig: Rig, positions: np.ndarray, angles=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The table of :func:`_geometry_at`: angles (G,), points and normals (G, S, 2), per rig and
    stations (cached, :func:`_geometry_entry`), with the rows that interpolating at ``angles``
    (a float or an array; None: every angle of the table) reads computed (:func:`_fill_rows`).
    Callers that hand the table to a kernel pass the angle it interpolates at."""
    entry = _geometry_entry(rig, positions)
    _fill_rows(entry, positions, angles)
    return entry[1], entry[2], entry[3]


def _geometry_entry(rig: Rig, positions: np.ndarray) -> tuple:
    """The cached table of a rig and stations: (rig, grid (G,), points, normals (G, S, 2), rows
    computed (G,) bool); its rows NaN until :func:`_fill_rows` computes them."""
    key = (id(rig), positions.tobytes())
    hit = _GEOM_CACHE.get(key)
    if hit is None or hit[0] is not rig:
        grid = np.arange(-0.5, 0.5 + 1e-9, _GEOM_STEP_RAD)
        G, S = len(grid), len(positions)
        if len(_GEOM_CACHE) > 8:
            _GEOM_CACHE.clear()
        hit = _GEOM_CACHE[key] = (rig, grid, np.full((G, S, 2), np.nan), np.full((G, S, 2), np.nan),
                                  np.zeros(G, bool))
    return hit


def _fill_rows(entry: tuple, positions: np.ndarray, angles=None) -> None:
    """Compute the rows of a table (:func:`_geometry_entry`) that interpolating at ``angles``
    reads (None: all), in place.

    For one angle the row's block of ``_GEOM_BLOCK`` rows (the beam moves little from frame to
    frame), for several exactly the rows read (the scan's angles spread over the table). A row
    is :func:`_geometry` at its angle whichever rows are computed with it (each point is
    projected on its own: the same numbers as the whole table at once, tested).
    """
    rig, grid, pts, nrm, done = entry
    G = len(grid)
    if angles is None:
        need = np.arange(G)
    elif np.ndim(angles) == 0:
        u = (float(angles) - grid[0]) / _GEOM_STEP_RAD
        if not math.isfinite(u):
            return
        i1 = math.floor(u)
        if not (0 <= i1 < G - 1) or (done[i1] and done[i1 + 1]):
            return
        b0 = (i1 // _GEOM_BLOCK) * _GEOM_BLOCK
        need = np.arange(b0, min(max(b0 + _GEOM_BLOCK, i1 + 2), G))
    else:
        u = (np.asarray(angles, dtype=np.float64).ravel() - grid[0]) / _GEOM_STEP_RAD
        i = np.floor(u[np.isfinite(u)]).astype(np.intp)
        i = i[(i >= 0) & (i < G - 1)]
        need = np.unique(np.concatenate([i, i + 1]))
    need = need[~done[need]]
    if len(need):
        p, n = _geometry(rig, grid[need], positions)
        pts[need], nrm[need] = p, n
        done[need] = True


def _profiles(image: np.ndarray, pts: np.ndarray, nrm: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Bilinear samples ``pts + t * nrm``: (..., S, M) float32; NaN rows outside the image."""
    # in float32 from the start (the maps are float32 anyway): half the time of float64 then a cast
    p32, n32, t32 = pts.astype(np.float32), nrm.astype(np.float32), t.astype(np.float32)
    mx = p32[..., 0:1] + t32 * n32[..., 0:1]
    my = p32[..., 1:2] + t32 * n32[..., 1:2]
    shp = mx.shape
    P = cv2.remap(image, mx.reshape(-1, shp[-1]), my.reshape(-1, shp[-1]), cv2.INTER_LINEAR,
                  borderMode=cv2.BORDER_CONSTANT, borderValue=0).astype(np.float32).reshape(shp)
    H, W = image.shape
    if mx.min() >= 0 and my.min() >= 0 and mx.max() <= W - 1 and my.max() <= H - 1:
        return P     # (the usual case, tracking: every row inside)
    # rows are straight segments and the image is convex: a row is inside when both its ends are
    ends_x, ends_y = mx[..., [0, -1]], my[..., [0, -1]]
    inside = ((ends_x >= 0) & (ends_x <= W - 1) & (ends_y >= 0) & (ends_y <= H - 1)).all(axis=-1)
    P[~inside] = np.nan
    return P


_SCAN_CACHE: dict = {}


def _scan_profiles(image: np.ndarray, rig: Rig, angles: np.ndarray, positions: np.ndarray,
                   t: np.ndarray) -> np.ndarray:
    """:func:`_profiles` for the scan without a prior: its angles are fixed, so the sample maps
    (and which rows leave the image) depend on the rig and the image size alone; they are
    computed once and each frame is one remap (the same samples: OpenCV's fixed-point maps,
    ``cv2.convertMaps``, would round 3 % of them differently).
    """
    key = (id(rig), angles.tobytes(), positions.tobytes(), t.tobytes(), image.shape)
    hit = _SCAN_CACHE.get(key)
    if hit is None or hit[0] is not rig:
        pts, nrm = _geometry_at(rig, angles, positions)
        p32, n32, t32 = pts.astype(np.float32), nrm.astype(np.float32), t.astype(np.float32)
        mx = p32[..., 0:1] + t32 * n32[..., 0:1]
        my = p32[..., 1:2] + t32 * n32[..., 1:2]
        shp = mx.shape
        m1, m2 = mx.reshape(-1, shp[-1]), my.reshape(-1, shp[-1])
        H, W = image.shape
        ends_x, ends_y = mx[..., [0, -1]], my[..., [0, -1]]
        outside = ~((ends_x >= 0) & (ends_x <= W - 1) & (ends_y >= 0) & (ends_y <= H - 1)).all(axis=-1)
        if len(_SCAN_CACHE) > 8:
            _SCAN_CACHE.clear()
        hit = _SCAN_CACHE[key] = (rig, m1, m2, outside if outside.any() else None, shp)
    _, m1, m2, outside, shp = hit
    P = cv2.remap(image, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                  borderValue=0).astype(np.float32).reshape(shp)
    if outside is not None:
        P[outside] = np.nan
    return P


def measure_beam_angle(image: np.ndarray, rig: Rig, prior_rad: float | None = None, *,
                       exclude_xy: tuple[float, float] | None = None, exclude_radius_px: float = 0.0,
                       edge_offset_px: float | None = None,
                       params: BeamAngleParams = BeamAngleParams()) -> BeamAngle:
    """Measure the beam angle in an image.

    Parameters
    ----------
    image : (H, W) uint8 array
    rig : Rig
    prior_rad : float, optional
        Expected angle (last frame's); None scans ``+/- params.max_angle_rad``.
    exclude_xy, exclude_radius_px : optional
        Rows passing within this distance of this point (the ball) are not used.
    edge_offset_px : float, optional
        Offset of the edge found in earlier frames; the search keeps to it (+/- 6 px).
    params : BeamAngleParams

    Returns
    -------
    BeamAngle
    """
    if prior_rad is not None and math.isfinite(prior_rad):
        res = _measure(image, rig, prior_rad, exclude_xy, exclude_radius_px, edge_offset_px, params)
        if (_good(res, params, rig, exclude_xy, exclude_radius_px)
                and abs(res.angle_rad - prior_rad) <= params.max_step_rad):
            return res
        # the beam moved more than a frame's worth, or the edge was lost: search all angles
    res = _measure(image, rig, None, exclude_xy, exclude_radius_px, None, params)
    return res if _good(res, params, rig, exclude_xy, exclude_radius_px) else NO_ANGLE


def beam_edges(image: np.ndarray, rig: Rig, angle_rad: float = 0.0, *,
               exclude_xy: tuple[float, float] | None = None, exclude_radius_px: float = 0.0,
               params: BeamAngleParams = BeamAngleParams()) -> list[tuple[float, float]]:
    """The straight edges parallel to the ball-centre line at this angle: (offset px along the
    plane's up normal, mean step across one pixel in grey levels, signed), strongest first; the
    local maxima of the rows' mean derivative that stand out of its noise (for the calibration,
    which tells the beam's own edge from a shadow's)."""
    positions, t, tm = _stations(rig.beam.length_m, params.stations, params.span,
                                 float(params.band_px or rig.detection.search_margin_px))
    if len(t) < _MIN_PROFILE_SAMPLES:
        return []
    pts, nrm = _geometry(rig, np.array([angle_rad]), positions)
    D, use = _row_derivatives(image, pts[0], nrm[0], t, exclude_xy, exclude_radius_px)
    if np.count_nonzero(use) < params.min_rows:
        return []
    m = D[use].mean(axis=0)
    noise = 1.4826 * float(np.median(np.abs(D[use] - np.median(D[use])))) / math.sqrt(np.count_nonzero(use))
    a = np.abs(m)
    peaks = [(float(tm[j]), float(m[j])) for j in range(1, len(m) - 1)
             if a[j] >= a[j - 1] and a[j] >= a[j + 1] and a[j] >= max(params.min_step, params.min_snr * noise)]
    return sorted(peaks, key=lambda p: -abs(p[1]))


def _row_derivatives(image, pts: np.ndarray, nrm: np.ndarray, t: np.ndarray, exclude_xy, exclude_r: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The stations' profile derivatives (S, M-1) and which rows count: inside the image and not
    passing within ``exclude_r`` of ``exclude_xy`` (the ball)."""
    D = np.diff(_profiles(image, pts, nrm, t), axis=-1)
    use = ~np.isnan(D[:, 0])
    if exclude_xy is not None and exclude_r > 0:
        rel = np.asarray(exclude_xy)[None, :] - pts
        use &= _across(rel, nrm) > exclude_r
    return D, use


def _good(res: BeamAngle, params: BeamAngleParams, rig: Rig | None = None,
          exclude_xy: tuple[float, float] | None = None, exclude_radius_px: float = 0.0) -> bool:
    """A measured angle to trust: certain enough, and from at least ``min_row_fraction`` of the
    stations that could see the beam (the rows the ball hides are no evidence against an edge:
    a ball near the beam's end hides a larger share of the few rows beside it)."""
    if not (res.ok and res.sigma_rad <= params.max_sigma_rad):
        return False
    need = params.min_row_fraction * params.stations
    if res.rows_used >= need:
        return True
    if rig is None or exclude_xy is None or not exclude_radius_px > 0:
        return False
    positions, _, _ = _stations(rig.beam.length_m, params.stations, params.span,
                                float(params.band_px or rig.detection.search_margin_px))
    pts, nrm = _geometry_at(rig, np.array([res.angle_rad]), positions)
    rel = np.asarray(exclude_xy, np.float64)[None, :] - pts[0]
    hidden = int(np.count_nonzero(_across(rel, nrm[0]) <= exclude_radius_px))
    return res.rows_used >= params.min_row_fraction * (params.stations - hidden)


def _measure(image, rig, prior_rad, exclude_xy, exclude_radius_px, edge_offset_px, params) -> BeamAngle:
    window = _EDGE_WINDOW_PX
    if edge_offset_px is None and math.isfinite(rig.detection.beam_edge_offset_px):
        # the beam's own edge, found by the calibration: it turns with the ball-centre line, so
        # its offset keeps within a pixel or two of the calibrated one
        edge_offset_px, window = rig.detection.beam_edge_offset_px, params.calibrated_window_px
    positions, t, tm = _stations(rig.beam.length_m, params.stations, params.span,
                             float(params.band_px or rig.detection.search_margin_px))
    if len(t) < _MIN_PROFILE_SAMPLES:
        return NO_ANGLE
    if prior_rad is None or not math.isfinite(prior_rad):
        angles = np.arange(-params.max_angle_rad, params.max_angle_rad + 1e-9, params.scan_step_rad)
        P = _scan_profiles(image, rig, angles, positions, t)
        coh = _coherence(np.diff(P, axis=-1), t, edge_offset_px, window)
        per = coh.max(axis=1)
        if per.max() <= 0:
            return NO_ANGLE
        # the fit from the scan's best angle, or where it finds no good edge there, from the
        # best angles refined (:func:`_finer`)
        res = _fit_from(image, rig, float(angles[int(np.argmax(per))]), positions, t, tm, exclude_xy,
                        exclude_radius_px, edge_offset_px, params, window)
        if _good(res, params, rig, exclude_xy, exclude_radius_px):
            return res
        prior_rad = _finer(image, rig, angles, per, positions, t, edge_offset_px, window, params)
    return _fit_from(image, rig, prior_rad, positions, t, tm, exclude_xy, exclude_radius_px, edge_offset_px,
                     params, window)


def _fit_from(image, rig, prior_rad, positions, t, tm, exclude_xy, exclude_radius_px, edge_offset_px, params,
              window) -> BeamAngle:
    """:func:`_fit` from ``prior_rad``, again from its result when that moved more than 0.02 rad."""
    res = NO_ANGLE
    for _ in range(2):
        res = _fit(image, rig, prior_rad, positions, t, exclude_xy, exclude_radius_px,
                   edge_offset_px if not res.ok else res.edge_offset_px, params, tm, window)
        if not res.ok:
            return res
        # rows a little off the perpendicular still cross the edge where it is: one pass is exact
        if abs(res.angle_rad - prior_rad) < 0.02:
            break
        prior_rad = res.angle_rad
    if res.sigma_rad > SPLIT_SIGMA_RAD:
        # an uncertain line: its rows may be split between two parallel edges
        one = _one_edge(image, rig, res, positions, t, tm, exclude_xy, exclude_radius_px, params)
        if one.ok and one.sigma_rad < res.sigma_rad and one.rows_used >= 0.75 * res.rows_used:
            return one
    return res


def _coherence(D: np.ndarray, t: np.ndarray, edge_offset_px, window: float) -> np.ndarray:
    """The rows' mean derivative's magnitude, (A, M-1), from the profiles' derivatives ``D``
    (A, S, M-1), kept to ``window`` of the edge's offset if given. Rows are NaN whole (outside
    the image) or not at all: the mean over the rows inside (np.nanmean, without its overhead)."""
    valid = ~np.isnan(D[..., 0])
    cnt = valid.sum(axis=1)
    coh = np.abs(np.where(valid[..., None], D, 0.0).sum(axis=1)) / np.maximum(cnt, 1)[:, None]
    coh[cnt == 0] = 0.0
    if edge_offset_px is not None and math.isfinite(edge_offset_px):
        tm = 0.5 * (t[1:] + t[:-1])
        coh = coh * (np.abs(tm - edge_offset_px) < window)
    return coh


#: the scan's best angles (local maxima over the angles) refined on the finer grid
_FINER_PEAKS = 3


def _finer(image, rig, angles: np.ndarray, per: np.ndarray, positions, t, edge_offset_px, window: float,
           params) -> float:
    """The scan's angle: its ``_FINER_PEAKS`` best (each angle's coherence ``per``, local
    maxima) refined on a grid a fifth of the scan's step around each, the best there. A long,
    thin edge is a pixel or two wide, and half a step off the rows at the beam's ends miss it
    (POV rig yellow_far, 540 px of beam: 0.0125 rad is 3.4 px at its ends): its coarse score is
    smeared below a shadow's at another angle, and the fit started there finds the rows' mean
    step below the floor, so a clear edge gave no angle."""
    A = len(angles)
    peaks = [i for i in range(A) if per[i] > 0 and (i == 0 or per[i] >= per[i - 1])
             and (i == A - 1 or per[i] >= per[i + 1])]
    peaks = sorted(peaks, key=lambda i: -per[i])[:_FINER_PEAKS]
    step = params.scan_step_rad
    fine = (angles[peaks][:, None] + step * np.linspace(-0.5, 0.5, 11)[None, :]).ravel()
    pts, nrm = _geometry_at(rig, fine, positions)
    coh = _coherence(np.diff(_profiles(image, pts, nrm, t), axis=-1), t, edge_offset_px, window)
    i = int(np.argmax(coh.max(axis=1)))
    return float(fine[i])


@lru_cache(maxsize=32)
def _stations(L: float, stations: int, span: float, band: float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions of the stations along the beam (m), offsets across it (px) and the offsets of
    the profile derivative's samples (between those), read-only."""
    positions = L * (0.5 + span * (np.arange(stations) + 0.5) / stations - 0.5 * span)
    t = np.arange(-band, band + 0.5, 1.0)
    tm = 0.5 * (t[1:] + t[:-1])
    for arr in (positions, t, tm):
        arr.setflags(write=False)
    return positions, t, tm


def _fit(image, rig, angle, positions, t, exclude_xy, exclude_r, edge_offset, params, tm=None,
         window: float = 6.0) -> BeamAngle:
    if len(t) < _MIN_PROFILE_SAMPLES:
        return NO_ANGLE
    tm = 0.5 * (t[1:] + t[:-1]) if tm is None else tm
    kern = active_kernels()
    if kern is not None and image.dtype == np.uint8 and image.ndim == 2:
        res = _fit_compiled(kern, image, rig, angle, positions, t, tm, exclude_xy, exclude_r, edge_offset,
                            params, window)
        if res is not None:
            return res
    pts, nrm = _geometry_at(rig, np.array([angle]), positions)
    pts, nrm = pts[0], nrm[0]
    P = _profiles(image, pts, nrm, t)
    D = np.diff(P, axis=-1)
    use = ~np.isnan(D[:, 0])       # rows are NaN whole (outside the image) or not at all
    if exclude_xy is not None and exclude_r > 0:
        # distance from the ball centre to each row's segment (rows are short: use the centre point
        # and the along-row distance)
        rel = np.asarray(exclude_xy)[None, :] - pts
        use &= _across(rel, nrm) > exclude_r
    n_use = np.count_nonzero(use)
    if n_use < params.min_rows:
        return NO_ANGLE
    mean_d = D[use].sum(axis=0) / n_use
    if edge_offset is not None and math.isfinite(edge_offset):
        mean_d = mean_d * (np.abs(tm - edge_offset) < window)
    j0 = int(np.argmax(np.abs(mean_d)))
    sign = 1.0 if mean_d[j0] >= 0 else -1.0
    lo, hi = max(0, j0 - 6), min(len(tm), j0 + 7)
    win = sign * D[:, lo:hi]
    nw = win.shape[1]
    jj = np.argmax(win, axis=1)
    # flat indices into the window (one index array: a third of the fancy-indexing overhead)
    wf = win.ravel()
    base = nw * np.arange(len(win))
    peak = wf[base + jj]
    # parabola through the peak and its neighbours (edges of the window: no shift)
    jc = np.minimum(np.maximum(jj, 1), nw - 2)     # (np.clip: 10x the overhead)
    b = base + jc
    ym, y0, yp = wf[b - 1], wf[b], wf[b + 1]
    den = ym - 2 * y0 + yp
    neg = den < 0
    shift = np.where(neg, 0.5 * (ym - yp) / np.where(neg, den, -1.0), 0.0)
    shift = np.minimum(np.maximum(shift, -0.5), 0.5)
    off = tm[lo + jc] + shift
    use &= (jj == jc) & np.isfinite(peak)
    n_use = np.count_nonzero(use)
    if n_use < params.min_rows:
        return NO_ANGLE
    # a real edge, not the strongest noise of each row: averaged over the rows (aligned on the
    # common offset) its step must stand above the rows' derivative noise / sqrt(rows)
    Du = D[use]
    noise = 1.4826 * median(np.abs(Du - median(Du)))
    coherent = abs(float(mean_d[j0]))
    if coherent < max(params.min_step, params.min_snr * noise / math.sqrt(max(n_use, 1))):
        return NO_ANGLE
    # and most rows must see it: the median row's step above 3 noise sigmas (noise alone
    # gives ~2 over a 13-sample window); one or two rows crossing the ball do not make a beam
    med_peak = median(peak[use])
    if med_peak < params.min_row_snr * noise:
        return NO_ANGLE
    use &= peak > 0.3 * med_peak
    if np.count_nonzero(use) < params.min_rows:
        return NO_ANGLE
    edge_img = pts[use] + off[use, None] * nrm[use]
    XY = image_to_plane(rig, edge_img)
    # weights: 1 / each row's offset variance, the noise's share (noise / step)^2 plus a floor
    # (EDGE_FLOOR_PX: the parabola's sub-pixel error, the edge's own straightness): a few rows
    # crossing a much stronger edge nearby (a bracket at the pivot) count about twice a typical
    # row, not 16 times, and do not pull the line (black_glossy: 10 mrad with step^2 weights)
    w = 1.0 / ((noise / peak[use].astype(np.float64)) ** 2 + EDGE_FLOOR_PX ** 2)
    return _plane_line(XY, w, off[use], params)


def _plane_line(XY: np.ndarray, w: np.ndarray, off: np.ndarray, params: BeamAngleParams) -> BeamAngle:
    """The beam's angle from its edge points mapped into the plane (``XY``, weights ``w``, their
    offsets ``off`` from the line searched, px): a weighted line, two passes of 3-MAD outlier
    rejection, its slope's sigma from the residuals."""
    X, Y = XY[:, 0], XY[:, 1]
    keep = np.ones(len(X), bool)
    a, b_ = _line(X, Y, w)
    for _ in range(2):
        r_all = Y - (a + b_ * X)
        mad = 1.4826 * median(np.abs(r_all[keep])) + 1e-5
        new = np.abs(r_all) < max(3 * mad, 2e-4)
        if np.count_nonzero(new) < params.min_rows or (new == keep).all():
            break
        keep = new
        a, b_ = _line(X[keep], Y[keep], w[keep])
    Xk, Yk = X[keep], Y[keep]
    res = Yk - (a + b_ * Xk)
    n = len(Xk)
    s2 = float(res @ res) / max(n - 2, 1)
    Xc = Xk - Xk.sum() / n
    sig_b = math.sqrt(s2 / max(float(Xc @ Xc), 1e-12))
    ang = -math.atan(b_)
    return BeamAngle(ang, sig_b / (1 + b_ ** 2), n, float(median(off[keep])))


#: a fitted beam angle less certain than this is checked for rows split between two parallel
#: edges (:func:`_one_edge`); the POV rigs' track frames, measured cold with their rigs
#: calibrated with the board, fit at 0.05-0.4 mrad where the angle is right (a scratch run, not
#: a bench's column), and 0.8-10 mrad where it was 1-18 mrad off
SPLIT_SIGMA_RAD = 6e-4
#: a row's edge lies on the line within this, px (the one-edge search's inliers)
_ONE_EDGE_TOL_PX = 0.7
#: a row's strongest peaks the one-edge search keeps (the pairs grow with their square)
_ONE_EDGE_PEAKS = 3


def _one_edge(image, rig, res: BeamAngle, positions, t, tm, exclude_xy, exclude_r, params) -> BeamAngle:
    """The beam's angle from one straight edge where the rows' strongest peaks may be on two.

    Two edges parallel to the beam a few pixels apart (the lit top face's far edge and the front
    face's top edge, seen from above) can each be the stronger in half the rows: each row taking
    its strongest peak, the line through them is tilted by the step between them over half the
    beam (POV white_sidelit, one frame 11.4 mrad off, its fit's sigma 1.8 mrad). Here every
    row's peaks (local maxima of the edge's sign within the fit's window, at least ``min_step``
    and ``min_row_snr`` times the rows' derivative noise; a row's ``_ONE_EDGE_PEAKS`` strongest)
    are candidates, and the straight line through two of them (rows at least a third of the
    stations apart) that most rows have a peak on (within ``_ONE_EDGE_TOL_PX``), then the most
    edge strength, wins; its rows' peaks are fitted as :func:`_fit` fits its rows
    (the caller takes it only if it is more certain and uses three quarters of the rows or more).
    """
    pts, nrm = _geometry_at(rig, np.array([res.angle_rad]), positions)
    pts, nrm = pts[0], nrm[0]
    D, use = _row_derivatives(image, pts, nrm, t, exclude_xy, exclude_r)
    if np.count_nonzero(use) < params.min_rows:
        return NO_ANGLE
    j0 = int(np.argmin(np.abs(tm - res.edge_offset_px)))
    sign = 1.0 if float(D[use, j0].mean()) >= 0 else -1.0
    lo, hi = max(1, j0 - 6), min(len(tm) - 1, j0 + 7)
    W = sign * D[:, lo - 1:hi + 1]
    mid = W[:, 1:-1]
    Du = D[use]
    noise = 1.4826 * median(np.abs(Du - median(Du)))
    # (a peak stands out of the rows' derivative noise as the fit's median row must: a noisy
    # frame's noise peaks would otherwise offer lines of their own)
    floor = max(params.min_step, params.min_row_snr * noise)
    is_peak = (mid > W[:, :-2]) & (mid >= W[:, 2:]) & (mid >= floor) & use[:, None]
    if mid.shape[1] > _ONE_EDGE_PEAKS:
        # (a row's strongest few: a noisy row's many weak peaks add pairs, not lines)
        rank = np.argsort(np.argsort(-np.where(is_peak, mid, -np.inf), axis=1), axis=1)
        is_peak &= rank < _ONE_EDGE_PEAKS
    k_idx, j_idx = np.nonzero(is_peak)
    if len(k_idx) < params.min_rows:
        return NO_ANGLE
    ym, y0, yp = W[k_idx, j_idx], W[k_idx, j_idx + 1], W[k_idx, j_idx + 2]
    den = ym - 2 * y0 + yp
    shift = np.where(den < 0, 0.5 * (ym - yp) / np.where(den < 0, den, -1.0), 0.0).clip(-0.5, 0.5)
    o = tm[lo + j_idx] + shift
    strength = y0.astype(np.float64)
    u = pts[-1] - pts[0]
    u = u / max(float(np.hypot(*u)), 1e-9)
    s_px = (pts - pts[0]) @ u
    sk = s_px[k_idx]
    S = len(positions)
    # every pair of peaks in rows a third of the stations apart: a line o = a + b s
    ii, jj = np.triu_indices(len(k_idx), 1)
    far = np.abs(k_idx[ii] - k_idx[jj]) >= max(2, S // 3)
    ii, jj = ii[far], jj[far]
    if not len(ii):
        return NO_ANGLE
    b = (o[jj] - o[ii]) / (sk[jj] - sk[ii])
    a = o[ii] - b * sk[ii]
    near = np.abs(o[None, :] - (a[:, None] + b[:, None] * sk[None, :])) < _ONE_EDGE_TOL_PX   # (pairs, peaks)
    # the line most rows see (a strong short edge, a bracket's, does not outweigh the beam's own
    # along the whole beam), then the most edge strength on it
    rows_on = np.zeros((len(a), S), bool)
    pair, peak = np.nonzero(near)
    rows_on[pair, k_idx[peak]] = True
    score = rows_on.sum(axis=1) + (near * strength[None, :]).sum(axis=1) / (1.0 + strength.sum())
    best = int(np.argmax(score))
    inl = near[best]
    # one peak a row: the nearest to the line
    resid = np.abs(o - (a[best] + b[best] * sk))
    chosen = []
    for k in np.unique(k_idx[inl]):
        m = np.nonzero(inl & (k_idx == k))[0]
        chosen.append(m[np.argmin(resid[m])])
    chosen = np.asarray(chosen)
    if len(chosen) < params.min_rows:
        return NO_ANGLE
    kk = k_idx[chosen]
    XY = image_to_plane(rig, pts[kk] + o[chosen, None] * nrm[kk])
    w = 1.0 / ((noise / strength[chosen]) ** 2 + EDGE_FLOOR_PX ** 2)
    return _plane_line(XY, w, o[chosen], params)


def _fit_compiled(kern, image, rig, angle, positions, t, tm, exclude_xy, exclude_r, edge_offset, params,
                  window) -> BeamAngle | None:
    """:func:`_fit` by ``vision.track_kernels.beam_fit`` (one call); None when the kernel cannot
    (an angle outside the geometry table, a camera it does not model)."""
    cam = camera_arrays(rig)
    if cam is None:
        return None
    grid, pts_tab, nrm_tab = _geometry_table(rig, positions, float(angle))
    ex_x, ex_y = (float(exclude_xy[0]), float(exclude_xy[1])) if exclude_xy is not None else (0.0, 0.0)
    out = kern.beam_fit(np.ascontiguousarray(image), pts_tab, nrm_tab, float(grid[0]), _GEOM_STEP_RAD, float(angle), read_only(t), read_only(tm), ex_x, ex_y,
                        float(exclude_r) if exclude_xy is not None else 0.0,
                        math.nan if edge_offset is None else float(edge_offset), float(window), int(params.min_rows),
                        float(params.min_step), float(params.min_snr), float(params.min_row_snr), cam.camera, cam.H, EDGE_FLOOR_PX)
    if out[0] == kern.FALLBACK:
        return None
    if out[0] != kern.OK:
        return NO_ANGLE
    return BeamAngle(out[1], out[2], out[3], out[4])


def _line(X, Y, w) -> tuple[float, float]:
    """Weighted least-squares line Y = a + b X; returns (a, b).

    Closed form (the normal equations of two unknowns, around the weighted mean of X so that
    they stay well conditioned): np.linalg.lstsq's overhead dominates at this size.
    """
    sw = float(w.sum())
    xm = float(w @ X) / sw
    ym = float(w @ Y) / sw
    Xc = X - xm
    sxx = float(w @ (Xc * Xc))
    b = float(w @ (Xc * (Y - ym))) / sxx if sxx > 0 else 0.0
    return ym - b * xm, b
