"""Find the ball in one image: adaptive threshold, gated blobs, sub-pixel refinement.

Pure functions; the stateful tracker that calls them frame after frame is
``vision.sensor.BallSensor``. Stages (each its own module):

1. ``vision.appearance``: the detection image (grey, inverted for a dark ball; or the chroma
   likelihood of the rig's ball colour) and the fit image; ``vision.threshold``: levels of the
   search region, thresholds.
2. ``vision.blobs``: connected components of a coarse (area-averaged) copy of the region, so
   that the ball is a few pixels across there whatever the lens; area and circularity gates.
3. Candidates are scored by circularity, agreement with the expected radius, closeness to the
   beam's image (when a beam segment is given) and to the predicted position (when tracking);
   a candidate outside the beam band or outside the gate is not the ball, whatever it looks like.
4. ``vision.subpixel``: the best few candidates are refined on the full-resolution image; a
   candidate whose edge is not a circle (reflection, square, merged blob) fails and is dropped.
5. Two good candidates far apart and no prediction to choose between them: ``ambiguous``.

A motion-blurred ball is a streak (a stadium: the ball's disc swept along its path), not a
disc: a blob elongated beyond ``streak_axis_ratio`` but filling its ellipse like one is fitted
with the blob's ellipse as the expected outline (:func:`vision.subpixel.refine_disc` with
``shape_px2``); the centre is the streak's middle, the mid-exposure position, and the radius
the streak's half width. On a rig, where no disc fits along the ball-centre line (a streak
longer than about half a radius: its ends are ramps, not steps), the line's spots are fitted
as the ball's disc swept along the line (:func:`refine_swept_at`, ``vision.swept``): a ball on a
beam moves along it.

Not for: the beam angle (``vision.beam_angle``) or metres (``vision.sensor``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from dataclasses import replace

from calibration.rig import DetectionSettings
from vision.appearance import FitImage, detection_image, detection_image_near, disc_ring_medians, to_grey
from vision.blobs import Blob, blobs_above
from vision.fast_search import search_fast
from vision.subpixel import DiscFit, profile_radius, refine_disc
from vision.swept import refine_swept_disc
from vision.threshold import coarse_levels
from vision.types import Detection, Status

#: how far beyond its region, in expected radii (plus 10 px), a search reads the detection image:
#: a blob cut by the region's edge, its ring of background (to 2.2 radii) and a radius a
#: perspective makes up to a third larger, with room; a colour rig's likelihood is computed there
#: only (:func:`vision.appearance.detection_image_near`)
_SEARCH_LOOK_RADII = 4.0


@dataclass(frozen=True)
class DetectorParams:
    """Tuning of the detector that is not a property of the rig (defaults live here).

    Attributes
    ----------
    coarse_radius_px : float
        The search image is area-averaged so that the ball's radius is about this (>= 1x).
    min_contrast : float
        Grey levels between background and ball below which there is no ball (the search
        region's brightest few pixels over its median; the edge fit and the gates decide what is
        a ball). 6: with half the light the POV rig yellow_far's 7 px ball is 10 levels above its
        wall, and at 12 (before) it was lost in all 16 frames; ``bench_robustness.py``: half the
        light 127 -> 143 of 160 found, gamma 0.6 141 -> 147, the unchanged frames, the POV
        calibrations, the real frames and our renderer's table as before; one more wrong ball
        under four of the changes, all on chrome_channel (already failing: a chrome ball half
        hidden in a channel).
    radius_tolerance : float
        A candidate's radius must be within ``(1 +/- radius_tolerance) * expected``.
    ambiguity_ratio : float
        A second candidate scoring at least this fraction of the best one -> ambiguous.
    refine_half_width_px : float
        Half-range searched for each ray's edge in the sub-pixel fit's last iterations.
    max_candidates : int
        How many of the best-scoring blobs are refined.
    threshold_levels : tuple of float
        Thresholds tried, as fractions of the way from the background level to the ball level.
    min_score : float
        Candidates scoring less (shape x size x rays used x nearness) are not reported as the
        ball: a fit to a partly hidden ball that leans on the occluder's edge scores ~0.1.
    relaxed_circularity, relaxed_min_rays : float
        When nothing passes, a second look with the blob circularity gate times
        ``relaxed_circularity`` (a partly occluded ball), accepting only edge fits that use at
        least ``relaxed_min_rays`` of the rays.
    round_min_rays, round_axis_ratio : float
        A blob at least this round (minor / major axis) whose disc fit keeps fewer than
        ``round_min_rays`` of its rays is not a ball: its outline is not a circle where its blob
        is round (a chessboard's square on the board's edge fitted off its centre kept 0.35-0.37
        of its rays on POV-Ray's green_clutter; a scratch log of the fits). A ball smeared by its
        motion keeps as few (0.3-0.4 at 10 px on POV-Ray's rigs, the same log) but its blob is long. 0 (off) by default; the sensor's
        detector sets 0.4 (:class:`vision.sensor.SensorParams`): ``bench_robustness.py``, ``ok``
        on frames without a ball 8 -> 5 of 468, every ball found as before (a plain floor of 0.4
        on every blob cost four balls swept 10 px).
    refit_shift_px : float
        A sub-pixel fit that failed the gates or scored below ``min_score`` and moved farther
        than this from the blob's centroid is repeated from its own result (see
        :func:`_refine_candidate`).
    edge_bias_coeff : float
        Model term of a detection's covariance, see :func:`detection_from_fit`. Default 0:
        ``sigma_m`` is then the frame-to-frame (random) error, which is what a Kalman filter
        needs as its measurement noise. The soft-edge bias is systematic (it changes slowly
        along the beam); counted as white noise it only slows the filter (camera in the loop,
        LQG/LTR, dry friction: limit cycle 26 mm median with 0, ``python
        benchmarks/bench_controllers.py --camera``; 37 mm with 0.8 on 6 seeds). Set 0.8 (fitted on
        rendered frames) for a conservative total-error sigma, e.g. under heavy blur, where the
        bias dominates (blur 2 px: error / sigma RMS 1.7 with 0, 0.7-0.9 with 0.8).
    radius_prior_sigma : float
        Relative standard deviation of the expected radius in the sub-pixel fit (small when the
        radius comes from a calibrated pose: the fit then relies on it where the edge is weak).
    min_radius_px : float
        Without an expected radius, smaller blobs are not candidates.
    streak_axis_ratio : float
        A candidate blob with its minor / major axis below this is fitted as a motion streak.
    min_streak_axis_ratio, min_streak_fill : float
        Streaks longer than ``1 / min_streak_axis_ratio`` diameters, or filling their ellipse less
        than ``min_streak_fill``, are not candidates.
    streak_radius_prior : bool
        A streak is fitted as the expected ball's disc swept by the blob's length, not as the
        blob's own ellipse (:func:`_refine_streak`).
    min_colour_match : float
        With a ball colour: the median colour likelihood inside half the fitted radius must
        exceed the median in the ring 1.4 r .. 2.2 r around it by this (0..1), so that a speck or
        an object that is not the ball's colour (more than its surroundings are) is not taken
        for it, whatever its shape.
    line_max_rms_px, line_max_rms_edge_widths : float
        The search along the beam's line (:func:`find_ball_on_line`) takes a fit only when its
        edge points lie on its circle within ``max(line_max_rms_px, line_max_rms_edge_widths *
        edge width)`` (RMS, pixels): a ball's outline is a circle to the precision its edge's
        sharpness allows, while straight edges that happen to touch a circle on the line (a
        poster's corner above the beam, a pattern's edges) leave their points off it by more
        than a sharp edge's width. Measured on the POV set under the changes of
        ``bench_robustness.py`` (a scratch run logging the line search's own answers, their
        fits' ``rms_px``): balls found 0.17 px median,
        99 % under 0.66 px (those at edge widths >= 1.15 px); the look-alikes 0.55-0.84 px, all
        but one at an edge width of 0.55 px. Over the twelve rigs and twelve changes, when the
        gate was added: wrong balls 19 -> 8, ``ok`` on frames without a ball 20 -> 13, balls
        found 2066 -> 2055 (10 of them chrome_channel's, whose calibration from its images moved;
        one yellow_far's at noise 8); the retry on the neighbouring line that followed moved the
        totals to 2084 found and 19 wrong, the new ones chrome_channel's (``bench_robustness.py``'s
        last line).
    """

    coarse_radius_px: float = 4.0
    min_contrast: float = 6.0
    radius_tolerance: float = 0.45
    ambiguity_ratio: float = 0.8
    refine_half_width_px: float = 1.5
    max_candidates: int = 3
    radius_prior_sigma: float = 0.02
    threshold_levels: tuple[float, ...] = (0.5, 0.75)
    relaxed_circularity: float = 0.5
    min_score: float = 0.25
    relaxed_min_rays: float = 0.45
    round_min_rays: float = 0.0
    round_axis_ratio: float = 0.85
    refit_shift_px: float = 1.0
    edge_bias_coeff: float = 0.0
    min_radius_px: float = 2.0
    streak_axis_ratio: float = 0.75
    min_streak_axis_ratio: float = 0.3
    min_streak_fill: float = 0.85
    min_colour_match: float = 0.3
    streak_radius_prior: bool = True
    line_max_rms_px: float = 0.5
    line_max_rms_edge_widths: float = 1.0


def find_ball(image: np.ndarray, settings: DetectionSettings, *, radius_px: float | None = None,
              region: tuple[int, int, int, int] | None = None,
              predicted_xy: tuple[float, float] | None = None, gate_px: float | None = None,
              beam_segment: np.ndarray | None = None, beam_margin_px: float | None = None,
              radius_at=None, shape_at=None, params: DetectorParams = DetectorParams()) -> Detection:
    """Find the ball in an image (full-frame or in a region) with a sub-pixel centre.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8 array
        Grey or BGR frame. A colour frame is searched through the settings' ball colour when
        they have one (:mod:`vision.appearance`), else in grey.
    settings : DetectionSettings
        Polarity, ball colour, expected radius (0: unknown, any radius from 2 px to a quarter
        of the image), minimum circularity.
    radius_px : float, optional
        Expected radius, overriding ``settings.ball_radius_px`` (the sensor derives it from the
        rig's geometry).
    region : (x0, y0, x1, y1), optional
        Search only there (half-open pixel bounds); default the whole image.
    predicted_xy : (x, y), optional
        Predicted centre when tracking; candidates farther than ``gate_px`` are rejected and
        nearer ones preferred. The search region is the gate's bounding box unless ``region``.
    gate_px : float, optional
        Gate radius (default ``2 * radius + 10``).
    beam_segment : (2, 2) or (K, 2, 2) array, optional
        Image of the ball-centre line (left end, right end), pixels; or K such lines (the line
        at several angles, when the beam's angle is unknown: the nearest counts). Candidates
        farther than ``beam_margin_px`` (default ``settings.search_margin_px``) from it are
        rejected.
    radius_at : callable (x_px, y_px) -> float, optional
        Expected radius at an image point (the sensor's, from the rig's geometry); used for the
        gates and as the sub-pixel fit's radius prior at each candidate.
    shape_at : callable (x_px, y_px) -> (2, 2) array or None, optional
        Expected silhouette (ellipse conic, see :func:`vision.subpixel.refine_disc`).
    params : DetectorParams

    Returns
    -------
    Detection
        ``ok`` with the refined centre, ``no_ball``, or ``ambiguous`` (centre of the best).
    """
    if image.dtype != np.uint8 or not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (1, 3, 4))):
        raise ValueError(f"image: expected (H, W) or (H, W, 3) uint8, got {image.shape} {image.dtype}")
    H, W = image.shape[:2]
    r_exp = float(radius_px if radius_px else settings.ball_radius_px)
    gate = gate_px if gate_px else (2.0 * r_exp + 10.0 if r_exp > 0 else 0.25 * min(H, W))
    if region is None:
        if predicted_xy is not None:
            m = gate + 1.5 * max(r_exp, 3.0) + 2
            region = (int(predicted_xy[0] - m), int(predicted_xy[1] - m),
                      int(predicted_xy[0] + m) + 1, int(predicted_xy[1] + m) + 1)
        else:
            region = (0, 0, W, H)
    x0, y0 = max(0, int(region[0])), max(0, int(region[1]))
    x1, y1 = min(W, int(region[2])), min(H, int(region[3]))
    if x1 - x0 < 4 or y1 - y0 < 4:
        return Detection(Status.NO_BALL, note="search region outside the image")
    up = detection_image_near(image, settings, (x0, y0, x1, y1), _SEARCH_LOOK_RADII * max(r_exp, 3.0) + 10.0)
    fit_image = FitImage(image, settings, up)

    # a grey frame with the compiled kernels: the same search with less Python around them
    det = search_fast(up, fit_image, (x0, y0, x1, y1), r_exp, settings, params, predicted_xy, gate, beam_segment,
                      beam_margin_px, radius_at, shape_at)
    if det is not None:
        return det
    return _select(up, fit_image, (x0, y0, x1, y1), r_exp, settings, params, predicted_xy, gate, beam_segment,
                   beam_margin_px, radius_at, shape_at, relaxed=False)


def _select(up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment, beam_margin_px,
            radius_at, shape_at, relaxed: bool) -> Detection:
    """Score, refine and choose among the region's candidates (see the module docstring)."""
    refined, scored = _refine_all(up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment,
                                  beam_margin_px, radius_at, shape_at, relaxed, params.max_candidates)
    if not refined:
        if not relaxed and params.relaxed_circularity < 1.0:
            # a partly hidden ball (a finger, a cable) is not round as a blob: look again with a
            # looser blob gate, and let the edge fit (which drops the hidden rays) decide
            det = _select(up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment,
                          beam_margin_px, radius_at, shape_at, relaxed=True)
            if det.status is not Status.NO_BALL:
                return det
        why = "no blob passed the gates" if not scored else "no candidate had a circular edge"
        return Detection(Status.NO_BALL, note=why)
    refined = [t for t in refined if t[0] >= params.min_score]
    if not refined:
        return Detection(Status.NO_BALL, note="only weak candidates (partly hidden, or not a ball)")
    refined.sort(key=lambda t: -t[0])
    q, fit = refined[0]
    status, note = Status.OK, ""
    if len(refined) > 1 and predicted_xy is None:
        q2, fit2 = refined[1]
        far = math.hypot(fit2.x_px - fit.x_px, fit2.y_px - fit.y_px) > fit.radius_px
        if far and q2 >= params.ambiguity_ratio * q:
            status, note = Status.AMBIGUOUS, f"two balls: ({fit.x_px:.1f}, {fit.y_px:.1f}) and ({fit2.x_px:.1f}, {fit2.y_px:.1f})"
    return detection_from_fit(fit, status, q, note, params.edge_bias_coeff)


def find_candidates(image: np.ndarray, settings: DetectionSettings, *, radius_px: float | None = None,
                    region: tuple[int, int, int, int] | None = None, beam_segment: np.ndarray | None = None,
                    beam_margin_px: float | None = None, max_candidates: int = 8,
                    params: DetectorParams = DetectorParams()) -> list[Detection]:
    """Every candidate that passes the gates and the sub-pixel fit, best first (status ``ok``,
    ``score`` its quality), for a caller that chooses among them with more knowledge than one
    image has (several teach-in images: the ball moves, a round bolt head does not).

    Parameters as :func:`find_ball`; ``max_candidates``: how many of the best-scoring blobs are
    refined.
    """
    if image.dtype != np.uint8:
        raise ValueError(f"image: expected uint8, got {image.dtype}")
    H, W = image.shape[:2]
    r_exp = float(radius_px if radius_px else settings.ball_radius_px)
    x0, y0, x1, y1 = (0, 0, W, H) if region is None else region
    box = (max(0, int(x0)), max(0, int(y0)), min(W, int(x1)), min(H, int(y1)))
    if box[2] - box[0] < 4 or box[3] - box[1] < 4:
        return []
    up = detection_image_near(image, settings, box, _SEARCH_LOOK_RADII * max(r_exp, 3.0) + 10.0)
    fit_image = FitImage(image, settings, up)
    gate = 0.25 * min(H, W)
    out = {}
    for relaxed in (False, True):
        refined, _ = _refine_all(up, fit_image, box, r_exp, settings, params, None, gate, beam_segment,
                                 beam_margin_px, None, None, relaxed, max_candidates)
        for q, fit in refined:
            if q < params.min_score:
                continue
            key = (round(fit.x_px / max(fit.radius_px, 1.0)), round(fit.y_px / max(fit.radius_px, 1.0)))
            if key not in out or out[key][0] < q:
                out[key] = (q, fit)
    ranked = sorted(out.values(), key=lambda t: -t[0])
    return [detection_from_fit(fit, Status.OK, q, "", params.edge_bias_coeff) for q, fit in ranked]


def _refine_all(up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment, beam_margin_px,
                radius_at, shape_at, relaxed: bool, max_candidates: int) -> tuple[list, list]:
    """(refined, scored): the best ``max_candidates`` blobs' sub-pixel fits with their quality,
    and every scored blob."""
    cands = _candidates(up, region, r_exp, settings, params,
                        min_circularity=settings.min_circularity * (params.relaxed_circularity if relaxed else 1.0))
    margin = beam_margin_px if beam_margin_px else settings.search_margin_px
    scored = []
    min_circ = settings.min_circularity * (params.relaxed_circularity if relaxed else 1.0)
    for b, x, y, r in cands:
        sc = candidate_score(b.circularity, b.axis_ratio, b.ellipse_fill, x, y, r, r_exp, min_circ, radius_at,
                             beam_segment, margin, predicted_xy, gate)
        if sc is not None:
            scored.append((sc[0], x, y, sc[1], sc[2], b, sc[3]))
    scored.sort(key=lambda t: -t[0])

    refined = []
    for score, x, y, r, r_here, b, round_enough in scored[:max_candidates]:
        if r_here > 0 and abs(r / r_here - 1.0) > params.radius_tolerance:
            continue  # (the blob of a shaded ball is its cap: smaller, within the tolerance)
        q = None
        if round_enough:
            q, fit = _refine_candidate(fit_image, x, y, r, r_here, score, params, shape_at, relaxed,
                                       b.axis_ratio >= params.streak_axis_ratio)
            if q is not None and b.axis_ratio >= params.round_axis_ratio \
                    and fit.rays_used < params.round_min_rays * fit.rays_total:
                q = None
        if q is None and b.axis_ratio < params.streak_axis_ratio:
            rs = r * math.sqrt(b.axis_ratio) if round_enough else r
            q, fit = _refine_streak(fit_image, b, x, y, rs, r_here, score, params, r)
        if q is not None and fit_image.colour and _colour_match(up, fit) < params.min_colour_match:
            continue
        if q is not None and not (0.0 <= fit.x_px <= up.shape[1] - 1 and 0.0 <= fit.y_px <= up.shape[0] - 1):
            continue    # a centre outside the frame: less than half the outline in view, the rest guessed
        if q is not None:
            refined.append((q, fit))
    return refined, scored


def candidate_score(circularity: float, axis_ratio: float, ellipse_fill: float, x: float, y: float, r: float,
                    r_exp: float, min_circ: float, radius_at, beam_segment, margin: float, predicted_xy,
                    gate: float) -> tuple[float, float, float, bool] | None:
    """A blob's score before its fit (its shape, its size against the expected radius, its
    distance to the beam's image and to the prediction) as ``(score, radius, expected radius,
    round enough)``, or None when it lies outside the beam's band or the gate (then it is not the
    ball, whatever it looks like). Shared by :func:`_refine_all` and ``vision.fast_search``."""
    round_enough = circularity >= min_circ
    if not round_enough:
        r = r * math.sqrt(axis_ratio)     # a streak's radius is its half width
    # a streak is a second choice: a round candidate with the same support comes first
    score = circularity if round_enough else ellipse_fill * axis_ratio
    r_here = float(radius_at(x, y)) if radius_at is not None else r_exp
    if r_here > 0:
        score *= math.exp(-0.5 * ((r / r_here - 1.0) / 0.25) ** 2)
    if beam_segment is not None:
        dist = _distance_to_segments(x, y, np.asarray(beam_segment, dtype=np.float64))
        if dist > margin:
            return None
        score *= math.exp(-0.5 * (dist / margin) ** 2)
    if predicted_xy is not None:
        dp = math.hypot(x - predicted_xy[0], y - predicted_xy[1])
        if dp > gate:
            return None
        score *= math.exp(-0.5 * (dp / (0.5 * gate)) ** 2)
    return score, r, r_here, round_enough


def _colour_match(likelihood: np.ndarray, fit: "DiscFit | Detection") -> float:
    """Median colour likelihood (0..1) inside half the fitted radius minus the median in the
    ring 1.4 r .. 2.2 r (the part of the ring inside the image; 0 where none of it is)."""
    m = disc_ring_medians(likelihood, fit.x_px, fit.y_px, fit.radius_px, 0.5, (1.4, 2.2))
    if m is None:
        return 0.0
    return (m[0] - (m[1] if math.isfinite(m[1]) else 0.0)) / 255.0


def _quality(up: np.ndarray, fit: DiscFit, x: float, y: float, r: float, r_here: float, score: float,
             params: DetectorParams, relaxed: bool, by_fit: bool = False) -> float | None:
    """A candidate's quality after its sub-pixel fit (None: the fit is not the ball); ``up`` is
    the fit image and every coordinate in its pixels."""
    if not fit.ok:
        return None
    if r_here > 0 and abs(fit.radius_px / r_here - 1.0) > params.radius_tolerance:
        return None
    # the blob of a shaded ball is its bright cap: its centroid can sit half a radius off (with
    # ``by_fit``, the fitted disc's radius: a large ball's cap is half of it)
    if math.hypot(fit.x_px - x, fit.y_px - y) > max(3.0, 0.6 * max(r, r_here, fit.radius_px if by_fit else 0.0)):
        return None
    # a disc the frame's edge cuts is not round as a blob either (its roundness was measured
    # on the part inside): the relaxed pass's floor on the outline it shows
    H, W = up.shape[:2]
    rf = fit.radius_px
    cut = fit.x_px - rf < 0 or fit.y_px - rf < 0 or fit.x_px + rf > W - 1 or fit.y_px + rf > H - 1
    if (relaxed or cut) and fit.rays_used < params.relaxed_min_rays * fit.rays_total:
        return None
    q = score * min(1.0, fit.rays_used / (0.6 * fit.rays_total))
    if r_here > 0:
        # size from the edge itself (the blob of a shaded ball is only its bright cap, and the
        # fit leans on the radius prior): a smaller glint or a bigger blob is not the ball
        rp = profile_radius(up, fit.x_px, fit.y_px, 0.5 * r_here, 1.5 * r_here)
        if not math.isfinite(rp) or abs(rp / r_here - 1.0) > params.radius_tolerance / 2:
            return None
        # (the profile's peak is as sharp as the edge: on a soft edge the shading inside the
        # ball pulls it in, by ~0.2 r at an edge width of 0.2 r, so the score's width grows)
        es = fit.edge_sigma_px if math.isfinite(fit.edge_sigma_px) else 0.0
        q *= math.exp(-0.5 * ((rp / r_here - 1.0) / max(0.1, 0.7 * es / r_here)) ** 2)
        q /= math.exp(-0.5 * ((r / r_here - 1.0) / 0.25) ** 2)
    return q


def _refine_streak(fit_image: FitImage, blob: Blob, x: float, y: float, r: float, r_here: float,
                   score: float, params: DetectorParams, r_score: float) -> tuple[float | None, DiscFit]:
    """Sub-pixel fit of a motion streak (module docstring): the blob's ellipse (full-resolution
    semi-axes ``s * axes``, ``s`` the coarse copy's scale, given by ``r`` / the blob's radius) is
    the expected outline; the result's radius is the fitted outline's half width. ``r_score``:
    the radius the candidate's score was sized with.

    With an expected radius ``r_here`` the outline is the ball's disc swept by the blob's length:
    semi-axes ``r_here + (a - b)`` and ``r_here`` (a shaded ball's streak blob is its lit cap's,
    narrower and shorter than the ball's streak, its centroid off the centre), the size term of
    the score is the fitted width's instead of the blob's, and the width must be within half the
    radius tolerance. Measured (``bench_robustness.py``): the ball swept 10 px 88 -> 97 of 160
    (yellow_far 0 -> 3 of 16, chrome_channel 1 -> 7: its half-hidden ball's visible part is
    elongated too, unchanged frames 7 -> 8, ``bench_pov.py`` with the board 3 -> 5), 1.5x the
    light 136 -> 140 with 2 -> 0 wrong balls; the real frames and our renderer's table as before;
    but steel_rods' pivot block (a dark rectangle the ball's size) taken on 1-2 of its 3 frames
    without a ball under noise 8 and JPEG 40 (by the relaxed pass's disc fit, which the refused
    streak fits now leave room for). Without the half tolerance a streak fit 27% narrower than
    the ball took green_clutter_colour's frame 4 (6 mm off).
    """
    s = r / (blob.radius_px * math.sqrt(blob.axis_ratio))
    a, b = blob.axes_px[0] * s, blob.axes_px[1] * s
    prior = r_here > 0 and params.streak_radius_prior
    if prior:
        a, b = r_here + max(a - b, 0.0), r_here
    c, sn = math.cos(blob.angle_rad), math.sin(blob.angle_rad)
    u, v = np.array([c, sn]), np.array([-sn, c])
    S = a * a * np.outer(u, u) + b * b * np.outer(v, v)
    img, ox, oy = fit_image.around(x, y, a)
    f = refine_disc(img, x - ox, y - oy, math.sqrt(a * b), half_width_px=params.refine_half_width_px,
                    first_extra_px=max(3.0, 0.3 * b), shape_px2=S)
    if not f.ok or f.rays_used < 0.6 * f.rays_total or math.hypot(f.x_px - (x - ox), f.y_px - (y - oy)) > 0.5 * a:
        return None, f
    width = b * f.radius_px / math.sqrt(a * b)          # the outline scaled by the fit
    if r_here > 0 and abs(width / r_here - 1.0) > (0.5 if prior else 1.0) * params.radius_tolerance:
        return None, f
    q = score * min(1.0, f.rays_used / (0.8 * f.rays_total))
    if prior:
        q *= math.exp(-0.5 * ((width / r_here - 1.0) / 0.25) ** 2) / math.exp(-0.5 * ((r_score / r_here - 1.0) / 0.25) ** 2)
    return q, replace(f, x_px=f.x_px + ox, y_px=f.y_px + oy, radius_px=width)


def _refine_candidate(fit_image: FitImage, x: float, y: float, r: float, r_here: float, score: float,
                      params: DetectorParams, shape_at, relaxed: bool, round_blob: bool = False
                      ) -> tuple[float | None, DiscFit]:
    """Sub-pixel fit of a blob and its quality (:func:`_quality`; None: not the ball).

    The blob of a shaded ball is its bright cap, its centroid up to half a radius from the
    centre: a fit started there may settle on a compromise (a wrong edge width, few rays) when
    the edge is soft and faint, and then fails the gates or scores below ``min_score``. Only
    then, and when the fit moved more than ``refit_shift_px`` (so it is a new start), it is
    started again from its own result, within a pixel or two of the centre, where it converges;
    the better of the two is kept. A candidate that passes at once is never refitted, so a
    look-alike that does (a round glint) gains nothing; the gates apply to every try. A round
    blob (``round_blob``: not a motion streak's) without an expected radius is also started
    again when its first fit has not settled (:func:`_unsettled`), and the second try's centre
    may then be as far from the blob's as the fitted disc's radius allows (the cap of a large
    shaded ball is half of it).

    Returns
    -------
    (quality or None, fit)
        The best try (the first fit when none passed the gates).
    """
    q, fit = _attempt(fit_image, x, y, r, r_here, score, params, shape_at, relaxed, x, y, r)
    again = round_blob and _unsettled(r_here, r, fit.radius_px)
    if q is not None and q >= params.min_score and not again:
        return q, fit
    if not fit.ok or math.hypot(fit.x_px - x, fit.y_px - y) <= params.refit_shift_px:
        return q, fit
    q2, fit2 = _attempt(fit_image, x, y, r, r_here, score, params, shape_at, relaxed, fit.x_px, fit.y_px,
                        fit.radius_px, by_fit=again)
    if q2 is not None and (q is None or q2 > q):
        return q2, fit2
    return q, fit


#: a fit without an expected radius that ended this far (relative) from the blob's radius has not
#: settled: its last passes search the edge within ``refine_half_width_px`` of a circle that was
#: still moving. The cap blob of a shaded ball is half its radius on a large ball (POV-Ray's
#: yellow_far at twice its resolution, a scratch trace of the fits: a 7.2 px cap, the fit from it
#: 10.1 px with 18 of 45 rays, from there 13.5 with 47 of 64; the ball 14.3; the teach-in radii
#: are ``tests/ballbeam/test_pov_set.py``'s check), and the first fit passes the gates: it is
#: started again from its own result too, and the better kept (a tie keeps the first). Round
#: blobs only: a motion streak's goes on to the streak fit (restarted, the disc fit on a 20 px
#: streak passed and took its place: ``tests/vision/test_fast_search.py``). Tried and dropped:
#: the restart kept at a tie too, which brought yellow_far's teach-in radii at its own size from
#: 6.1-6.5 to 7.0-7.2 px (7.1 true) but moved its calibration onto the beam's bottom edge, whose
#: steep images it then lost (height assumed, ``bench_pov.py``)
UNSETTLED_RADIUS_CHANGE = 0.2


def _unsettled(r_here: float, r_blob: float, r_fit: float) -> bool:
    """Whether a fit (radius ``r_fit``) from a blob of radius ``r_blob`` is to be started again
    from its own result even though it passed (:data:`UNSETTLED_RADIUS_CHANGE`)."""
    return not r_here > 0 and math.isfinite(r_fit) and abs(r_fit / r_blob - 1.0) > UNSETTLED_RADIUS_CHANGE


def _attempt(fit_image: FitImage, x, y, r, r_here, score, params, shape_at, relaxed, x0, y0, r0,
             by_fit: bool = False) -> tuple[float | None, DiscFit]:
    """One sub-pixel fit from (x0, y0, r0) of the blob (x, y, r) and its :func:`_quality`, in the
    fit image around the start (frame coordinates in and out)."""
    img, ox, oy = fit_image.around(x0, y0, max(r0, r_here))
    f = refine_disc(img, x0 - ox, y0 - oy, r0, half_width_px=params.refine_half_width_px,
                    first_extra_px=max(3.0, 0.45 * max(r, r_here)), radius_prior_px=r_here or None,
                    radius_prior_sigma=params.radius_prior_sigma,
                    shape_px2=shape_at(x0, y0) if shape_at is not None else None)
    q = _quality(img, f, x - ox, y - oy, r, r_here, score, params, relaxed, by_fit)
    if ox or oy:
        f = replace(f, x_px=f.x_px + ox, y_px=f.y_px + oy)
    return q, f


#: The search along the beam's line refines its peaks best first, at most this many within
#: ``_CLUSTER_RADII`` expected radii of each other: a textured patch on the line (a poster's
#: pattern, a chessboard) lights a run of peaks a radius apart and would otherwise take every
#: refinement the search makes.
_CLUSTER_PEAKS = 2
_CLUSTER_RADII = 3.0
#: the search along the line takes a disc fit with 0.7 of its rays or more (a circle straddling the
#: beam's straight edges fits about half), or with _LINE_MIN_RAYS when its edge points lie within
#: _LINE_FEW_RAYS_RMS_PX of its circle (RMS; the usual floor is DetectorParams.line_max_rms_px,
#: 0.5): on POV-Ray's green_clutter two balls on the true centre had 39 of 56 rays at 0.25 px (a
#: scratch log of the line search's fits; the bench figures below are bench_robustness.py's).
#: bench_robustness over the 13 changes: 2327 -> 2339 found, wrong balls 7 and ok on frames
#: without a ball 11 as before; without the tighter RMS (0.65 at 0.5 px) 2369, but 14 ok without
#: a ball (a circle on chrome_channel's, steel_rods' and white_sidelit's fixtures)
_LINE_MIN_RAYS = 0.65
_LINE_FEW_RAYS_RMS_PX = 0.3
#: the line's best spots whose disc fit failed that are fitted again as a ball swept along the line
#: (motion blur: :func:`refine_swept_at`; 30-80 ms each, so not every spot of a frame without a
#: ball; 5 found 1 more ball of 192 swept 10 px on POV-Ray's rigs)
_SWEPT_PEAKS = 3
#: a sweep shorter than this many radii is no reason for the disc fit to have failed there (0.4
#: let POV-Ray's steel_rods' pivot block through, fitted as 0.49 radii, its frames blurred 1.5 px)
_MIN_SWEEP_RADII = 0.6
#: the share of a swept fit's rays that must fit (a disc on the line needs 0.7: a circle that
#: straddles the beam's edges fits half; a swept ball on two rods keeps 0.64-0.77 on POV-Ray's
#: orange_rods swept 10 px, its lower rays lost where the blurred rods cross its ramps; 0.5 let
#: one `ok` in on a rig's unchanged frames without a ball)
_SWEPT_MIN_RAYS = 0.6
#: the share of a swept fit's rays on which the ball must be the brighter side of the ball-up
#: image (:class:`vision.swept.SweptFit`), and the longest sweep taken (radii; the fit tries up
#: to ``vision.swept.SWEEP_RADII[-1]``, 1.75). From a scratch run logging every swept fit of
#: ``bench_robustness.py``'s frames (the counts it prints are the check): on the ball swept 10 px
#: (0.8-1.4 radii) the fits at the ball had 0.5-1.0 and 0.8-1.4; on its frames without a ball the
#: fits that passed the other gates (a chessboard's corner, a poster's edge, a box) 0.0-0.6 and
#: 1.3-2.1, and none both above a half and within 1.5 radii but one chessboard (0.58, 1.29 radii,
#: refused by its RMS, 0.60 px; the balls' 0.06-0.42)
_SWEPT_MIN_BRIGHTER = 0.5
_MAX_SWEEP_RADII = 1.5
#: a swept ball's centre along the motion is uncertain by this share of the sweep beyond what its
#: residuals show (the covariance gets it as a model term): on POV-Ray's frames swept 10 px (a
#: scratch run comparing each swept detection with its truth row) the centres along the rows were
#: off by 1.7 px rms on yellow_far (7 px ball, 24 levels of contrast,
#: a fixture behind one end), about 0.5 on orange_rods, 0.1-0.3 px on drawn frames; the fit's own
#: sigma was 0.1-0.4 px, 10x too small on yellow_far. The larger figure, so a Kalman filter is
#: not misled (pessimistic for a ball well seen)
_SWEPT_ALONG_SIGMA = 0.18
#: the sweep (radii) the line's spots are scored for when looking for a swept ball
_SCORE_SWEEP_RADII = 1.0


def find_ball_on_line(image: np.ndarray, settings: DetectionSettings, segment_px: np.ndarray, radius_at, *,
                      shape_at=None, max_peaks: int = 6, offsets_r: tuple = (0.0, -0.5, 0.5),
                      params: DetectorParams = DetectorParams()) -> Detection:
    """The ball on a known line (the ball-centre line's image at the beam's measured angle),
    where the blob search found none: a circle of the expected radius is scored at points every
    third of a radius along the line by the edge strength on it (the radial derivative's
    magnitude, polarity-free: a sphere whose shading crosses the wall's level still scores), and
    the best are refined with the edge fit (:func:`refine_at`, allowed to move a radius; at
    most ``_CLUSTER_PEAKS`` spots within ``_CLUSTER_RADII`` radii of each other, a spot tried
    again on a neighbouring line when its first fit failed out of the fit's reach; the fit taken
    only when its edge points lie on its circle, ``DetectorParams.line_max_rms_px``). Clutter
    off the line cannot compete, and a ball that touches a rod as dark as itself needs no blob
    of its own.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8 array
    settings : DetectionSettings
    segment_px : (2, 2) array
        The line's ends, pixels.
    radius_at : callable (x_px, y_px) -> float
        Expected radius along the line.
    max_peaks : int
        At most this many areas of the line are refined (an area: spots within
        ``_CLUSTER_RADII`` radii of each other).
    offsets_r : tuple of float
        The lines searched, offset from the given one by these fractions of a radius.
    """
    grey = to_grey(image) if image.ndim == 3 else image
    fit_image = FitImage(image, settings)
    (xa, ya), (xb, yb) = np.asarray(segment_px, np.float64)
    L = math.hypot(xb - xa, yb - ya)
    r0 = float(radius_at(0.5 * (xa + xb), 0.5 * (ya + yb)))
    if not (L > 0 and r0 > 1.5):
        return Detection(Status.NO_BALL, note="no line to search")
    n_along = int(math.ceil(L / (r0 / 3.0))) + 1
    t = np.tile(np.linspace(0.0, 1.0, n_along), len(offsets_r))
    # and on lines beside it, a fraction of a radius off (the rig's line is not exact)
    nx, ny = -(yb - ya) / L, (xb - xa) / L
    ux, uy = ny, -nx
    off = np.repeat(np.asarray(offsets_r, np.float64) * r0, n_along)
    cx, cy = xa + t * (xb - xa) + off * nx, ya + t * (yb - ya) + off * ny
    n = len(cx)
    rr = np.array([float(radius_at(x, y)) for x, y in zip(cx, cy)])
    th = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
    ct, st = np.cos(th), np.sin(th)
    g = grey.astype(np.float32)
    score = np.zeros(n)
    for k in (0.9, 1.0, 1.1):   # a little either way of the radius: the fit's job is the rest
        score = np.maximum(score, _edge_score(g, cx, cy, rr, ct, st, np.full_like(ct, k - 0.15),
                                              np.full_like(ct, k + 0.15)))
    # a ball stands out of the line's own edges (the beam's edges cross every circle along it):
    # a peak well above the line's typical score
    typical = float(np.median(score))
    order = [i for i in np.argsort(-score) if score[i] > max(params.min_contrast, 2.5 * typical)]
    # best first. A peak within a radius of one tried before is skipped, but the same spot on a
    # neighbouring line (along the line within a third of a radius) is tried again when the
    # first try failed and the fit could not have reached it (refine_at's first search: 2 px +
    # refine_half_width_px): where rods or the beam's edges cross the circle on a line beside
    # the ball's, that line's peak can outscore the ball's own and fail (POV-Ray orange_rods
    # with the ball swept 4 px: 5 of 16 lost so). At most ``_CLUSTER_PEAKS`` spots within
    # ``_CLUSTER_RADII`` radii of each other, at most ``max_peaks`` such areas.
    reach = min(r0, 2.0 + params.refine_half_width_px)
    tried: list[tuple[int, bool, bool]] = []       # (peak, fit taken, a spot's second try)
    best, like = None, None
    areas = 0
    for i in order:
        retry, skip, n_close = False, False, 0
        for j, taken, again in tried:
            dj = math.hypot(cx[i] - cx[j], cy[i] - cy[j])
            if dj <= r0:
                same_spot = (j // n_along != i // n_along
                             and abs((cx[i] - cx[j]) * ux + (cy[i] - cy[j]) * uy) <= r0 / 3.0)
                if taken or again or not same_spot or dj <= reach:
                    skip = True
                    break
                retry = True
            n_close += dj <= _CLUSTER_RADII * r0 and not again
        if skip or (not retry and (n_close >= _CLUSTER_PEAKS or (n_close == 0 and areas >= max_peaks))):
            continue
        areas += n_close == 0 and not retry
        # most of the outline must be seen (a circle that straddles the beam's straight edges
        # fits half its rays); a fit with fewer than 0.7 of its rays only when its points lie on
        # its circle more tightly (_LINE_FEW_RAYS_RMS_PX)
        det = refine_at(fit_image, float(cx[i]), float(cy[i]), float(rr[i]),
                        shape_px2=shape_at(float(cx[i]), float(cy[i])) if shape_at is not None else None,
                        max_shift_px=float(rr[i]), params=params,
                        max_rms=(params.line_max_rms_px, params.line_max_rms_edge_widths),
                        few_rays=(0.7, _LINE_FEW_RAYS_RMS_PX))
        taken = det is not None and det.score >= _LINE_MIN_RAYS
        if taken and fit_image.colour:
            if like is None:
                like = detection_image(image, settings)
            # (the blob path's colour gate: an outline on a chessboard is not the ball)
            taken = _colour_match(like, det) >= params.min_colour_match
        tried.append((i, taken, retry))
        if taken and (best is None or det.score > best.score):
            best = det
    if best is None:
        best = _swept_on_line(image, fit_image, settings, g, cx, cy, rr, off, ct, st, (ux, uy), params)
    if best is None:
        return Detection(Status.NO_BALL, note="no ball along the beam's line")
    return best


def _edge_score(grey: np.ndarray, cx: np.ndarray, cy: np.ndarray, rr: np.ndarray, ct: np.ndarray,
                st: np.ndarray, inner: np.ndarray, outer: np.ndarray) -> np.ndarray:
    """Per spot ``(cx, cy)`` of radius ``rr``: the median over the rays ``(ct, st)`` of the
    absolute difference between the image at ``inner`` and at ``outer`` radii (per ray, in
    radii). Most of the outline must show an edge: the median, not the mean (a straight edge
    crossing the circle lights a few rays only)."""
    def ring(scale: np.ndarray) -> np.ndarray:
        x = cx[:, None] + rr[:, None] * (scale * ct)[None, :]
        y = cy[:, None] + rr[:, None] * (scale * st)[None, :]
        return cv2.remap(grey, x.astype(np.float32), y.astype(np.float32), cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
    return np.median(np.abs(ring(outer) - ring(inner)), axis=1)


def _swept_on_line(image, fit_image: FitImage, settings: DetectionSettings, grey: np.ndarray, cx, cy, rr, off,
                   ct: np.ndarray, st: np.ndarray, direction: tuple[float, float], params: DetectorParams
                   ) -> Detection | None:
    """A ball rolling fast along the line, swept during the exposure (where no disc fitted): the
    spots scored as :func:`find_ball_on_line` does but across the sweep's ramps (the inner and
    outer circles pushed ``_SCORE_SWEEP_RADII / 2`` radii apart along the motion, where the sweep
    spreads the edge), the best ``_SWEPT_PEAKS`` a radius or more apart fitted with
    :func:`refine_swept_at`; the best accepted (most rays), or None."""
    ux, uy = direction
    nrm = (-uy, ux)
    along = np.abs(ct * ux + st * uy)                     # the rays' share along the motion
    spread = 0.5 * _SCORE_SWEEP_RADII * along
    score = _edge_score(grey, cx, cy, rr, ct, st, 0.85 - spread, 1.15 + spread)
    typical = float(np.median(score))
    order = [i for i in np.argsort(-score) if score[i] > max(params.min_contrast, 2.5 * typical)]
    tried: list[tuple[float, float]] = []
    best, like = None, None
    for i in order:
        if len(tried) >= _SWEPT_PEAKS:
            break
        # started on the given line (the ball's centre is on it to the rig's accuracy; a spot on
        # a line beside it is half a radius off, more than the fit's first search reaches)
        x0, y0 = float(cx[i] - off[i] * nrm[0]), float(cy[i] - off[i] * nrm[1])
        if any(math.hypot(x0 - xj, y0 - yj) <= rr[i] for xj, yj in tried):
            continue
        tried.append((x0, y0))
        det = refine_swept_at(fit_image, x0, y0, float(rr[i]), direction,
                              max_shift_px=float(rr[i]), params=params, max_rms=params.line_max_rms_px)
        if det is None:
            continue
        if fit_image.colour:
            if like is None:
                like = detection_image(image, settings)
            if _colour_match(like, det) < params.min_colour_match:
                continue
        if best is None or det.score > best.score:
            best = det
    return best


def refine_at(fit_image: FitImage, x_px: float, y_px: float, radius_px: float, *,
              shape_px2: np.ndarray | None = None, edge_sigma_px: float | None = None,
              min_contrast: float = 0.0, max_shift_px: float = 2.5,
              params: DetectorParams = DetectorParams(),
              max_rms: tuple[float, float] | None = None,
              few_rays: tuple[float, float] | None = None,
              radius_prior_sigma: float | None = None) -> Detection | None:
    """The tracker's fast path: a sub-pixel fit straight at a predicted centre, accepted only when
    it is the ball there (radius and profile radius within the tolerances, at least half the
    rays, moved less than ``max_shift_px``, contrast at least ``min_contrast``); else None.

    Parameters
    ----------
    fit_image : FitImage
    x_px, y_px, radius_px : float
        The prediction and the expected radius there.
    shape_px2 : (2, 2) array, optional
        Expected silhouette conic (see :func:`vision.subpixel.refine_disc`).
    edge_sigma_px : float, optional
        The edge width of the last frame (None: chosen by the fit).
    max_rms : (floor_px, edge_widths), optional
        Also required: the edge points' RMS distance from the fitted circle at most
        ``max(floor_px, edge_widths * edge width)`` (see ``DetectorParams.line_max_rms_px``).
    few_rays : (share, rms_px), optional
        And a fit with less than ``share`` of its rays: the RMS at most ``rms_px``.
    radius_prior_sigma : float, optional
        Relative sigma of ``radius_px`` as the fit's prior (default ``params.radius_prior_sigma``,
        for a radius the rig predicts); a rough one (a difference blob's) needs a looser prior,
        or a ball larger than ~15 px whose radius is a tenth off has its edges outside the
        fit's last search range (``params.refine_half_width_px``) and loses its rays.
    """
    img, ox, oy = fit_image.around(x_px, y_px, radius_px)
    x, y = x_px - ox, y_px - oy
    fit = refine_disc(img, x, y, radius_px, half_width_px=params.refine_half_width_px, first_extra_px=2.0,
                      radius_prior_px=radius_px,
                      radius_prior_sigma=params.radius_prior_sigma if radius_prior_sigma is None else radius_prior_sigma,
                      shape_px2=shape_px2, iterations=2, edge_sigma_px=edge_sigma_px)
    if not (fit.ok and abs(fit.radius_px / radius_px - 1) < params.radius_tolerance
            and fit.rays_used >= 0.5 * fit.rays_total
            and math.hypot(fit.x_px - x, fit.y_px - y) < max_shift_px
            and fit.contrast >= min_contrast
            and abs(profile_radius(img, fit.x_px, fit.y_px, 0.5 * radius_px, 1.5 * radius_px)
                    / radius_px - 1) < 0.5 * params.radius_tolerance):
        return None
    if max_rms is not None and not fit.rms_px <= max(max_rms[0], max_rms[1] * fit.edge_sigma_px):
        return None
    if few_rays is not None and fit.rays_used < few_rays[0] * fit.rays_total and not fit.rms_px <= few_rays[1]:
        return None
    if ox or oy:
        fit = replace(fit, x_px=fit.x_px + ox, y_px=fit.y_px + oy)
    return detection_from_fit(fit, Status.OK, fit.rays_used / fit.rays_total,
                              edge_bias_coeff=params.edge_bias_coeff)


def refine_swept_at(fit_image: FitImage, x_px: float, y_px: float, radius_px: float,
                    direction: tuple[float, float], *, max_shift_px: float, params: DetectorParams = DetectorParams(),
                    max_rms: float | None = None) -> Detection | None:
    """The ball swept along ``direction`` during the exposure (:func:`vision.swept.refine_swept_disc`),
    fitted at ``(x_px, y_px)``; accepted as :func:`refine_at` accepts a disc (radius within the
    tolerance, moved less than ``max_shift_px``, the edge points on the fit within ``max_rms``
    pixels, each scaled to a sharp edge's noise) and only when the sweep is ``_MIN_SWEEP_RADII``
    to ``_MAX_SWEEP_RADII`` radii long, ``_SWEPT_MIN_RAYS`` of the rays fit, and the ball is the
    brighter side on ``_SWEPT_MIN_BRIGHTER`` of them in at most two sectors; else None. The
    detection's centre is the mid-exposure position, its covariance widened along the motion
    (``_SWEPT_ALONG_SIGMA``); its note gives the sweep's length."""
    img, ox, oy = fit_image.around(x_px, y_px, radius_px)
    x, y = x_px - ox, y_px - oy
    sw = refine_swept_disc(img, x, y, radius_px, direction, radius_prior_sigma=params.radius_prior_sigma)
    fit = sw.disc
    if not (sw.ok and _MIN_SWEEP_RADII * radius_px <= sw.sweep_px <= _MAX_SWEEP_RADII * radius_px
            and sw.brighter_share >= _SWEPT_MIN_BRIGHTER and sw.sign_sectors <= 2
            and fit.rays_used >= _SWEPT_MIN_RAYS * fit.rays_total
            and abs(fit.radius_px / radius_px - 1) < params.radius_tolerance
            and math.hypot(fit.x_px - x, fit.y_px - y) < max_shift_px):
        return None
    # (the fit's RMS is already scaled to a sharp edge's noise: no allowance for the edge's width)
    if max_rms is not None and not fit.rms_px <= max_rms:
        return None
    # where the ends' ramps meet what is behind them (a fixture, the beam's shadow, the ball's own
    # shading) the centre along the motion moves by more than the residuals show: a model term
    # along the motion, _SWEPT_ALONG_SIGMA of the sweep
    nu = math.hypot(*direction)
    ux, uy = direction[0] / nu, direction[1] / nu
    b2 = (_SWEPT_ALONG_SIGMA * sw.sweep_px) ** 2
    c = fit.cov_px2 + b2 * np.array([[ux * ux, ux * uy], [ux * uy, uy * uy]])
    fit = replace(fit, x_px=fit.x_px + ox, y_px=fit.y_px + oy, cov_px2=c)
    return detection_from_fit(fit, Status.OK, fit.rays_used / fit.rays_total,
                              note=f"motion-blurred: swept {sw.sweep_px:.1f} px",
                              edge_bias_coeff=params.edge_bias_coeff)


def detection_from_fit(fit: DiscFit, status: Status, score: float, note: str = "",
                       edge_bias_coeff: float | None = None) -> Detection:
    """A Detection carrying a disc fit (``sigma_px`` is the larger axis; the sensor projects).

    The covariance is the fit's plus an isotropic model term ``b^2``, ``b = edge_bias_coeff *
    sigma_e^2 / r`` (``sigma_e`` the edge width, ``r`` the radius; default
    ``DetectorParams.edge_bias_coeff``): across an edge of width ``sigma_e`` the step model
    meets a lit sphere's shading, whose curvature scales with ``1 / r``, and the edge moves by
    about ``sigma_e^2 / r`` (rendered frames: ~0.03 px at 0.8 px, 0.3-0.6 px at 2.4 px, r 11 px),
    a bias the fit's residuals do not show.
    """
    k = DetectorParams.edge_bias_coeff if edge_bias_coeff is None else edge_bias_coeff
    es, rr = float(fit.edge_sigma_px), float(fit.radius_px)
    b = k * es * es / rr if math.isfinite(es) and rr > 0 else 0.0
    (c00, c01), (_, c11) = fit.cov_px2.tolist()     # (+ b^2 I in scalars: the same sums, no arrays)
    b2 = b * b
    c00, c01, c11 = c00 + b2, c01 + 0.0, c11 + b2
    return Detection(status, fit.x_px, fit.y_px, fit.radius_px,
                     sigma_px=float(math.sqrt(max(c00, c11))), score=float(min(1.0, score)),
                     note=note, cov_px2=(c00, c01, c11),
                     contrast=float(fit.contrast), edge_sigma_px=float(fit.edge_sigma_px))


def _candidates(up: np.ndarray, region: tuple[int, int, int, int], r_exp: float,
                settings: DetectionSettings, params: DetectorParams,
                min_circularity: float | None = None) -> list[tuple[Blob, float, float, float]]:
    """Blobs of the region's coarse copy passing the area and circularity gates, full-res coords."""
    x0, y0, x1, y1 = region
    s = max(1, int(r_exp / params.coarse_radius_px)) if r_exp > 0 else 1
    rc = r_exp / s
    area = math.pi * rc * rc if r_exp > 0 else 0.0
    sub, lev = coarse_levels(up, region, s, area, min_contrast=params.min_contrast)
    if lev.threshold >= 256:
        return []
    if r_exp > 0:
        lo = 0.4 * math.pi * ((1 - params.radius_tolerance) * rc) ** 2
        hi = 1.3 * math.pi * ((1 + params.radius_tolerance) * rc + 1) ** 2
    else:
        lo, hi = 12.0, math.pi * (0.25 * min(sub.shape)) ** 2
    out: list = []
    # several levels between background and ball: at the lowest the ball may merge with a
    # bright part of the beam touching it, at a higher one it stands alone
    for frac in params.threshold_levels:
        thr = int(lev.background + frac * lev.contrast)
        for b in blobs_above(sub, thr, lo, hi):
            streak = (params.min_streak_axis_ratio <= b.axis_ratio < params.streak_axis_ratio
                      and b.ellipse_fill >= params.min_streak_fill)
            if b.circularity < (settings.min_circularity if min_circularity is None else min_circularity) \
                    and not streak:
                continue
            x = x0 + (b.x_px + 0.5) * s - 0.5
            y = y0 + (b.y_px + 0.5) * s - 0.5
            r = b.radius_px * s
            if r_exp <= 0 and r < params.min_radius_px:
                continue
            dup = next((i for i, (b2, x2, y2, r2) in enumerate(out)
                        if math.hypot(x - x2, y - y2) < 0.5 * max(r, r2)), None)
            if dup is None:
                out.append((b, x, y, r))
            elif b.circularity > out[dup][0].circularity:
                out[dup] = (b, x, y, r)
    if r_exp > 0 and not any(abs(r / r_exp - 1.0) <= params.radius_tolerance for _, _, _, r in out):
        # no blob of the ball's size: the ball may touch something as dark or bright as itself
        # (a rod, the beam's edge) and merge with it at every threshold
        for b, xc, yc in _circle_votes(sub, rc):
            out.append((b, x0 + (xc + 0.5) * s - 0.5, y0 + (yc + 0.5) * s - 0.5, rc * s))
    return out


def _circle_votes(sub: np.ndarray, rc: float, max_blobs: int = 8) -> list[tuple[Blob, float, float]]:
    """Centres of circular outlines of radius ``rc`` by gradient voting (each strong edge pixel
    votes at ``rc`` along its gradient, both ways: a sphere's outline whose contrast changes
    sign around it still votes for its centre), as blobs for the scoring; a peak needs the votes
    of a third of a full outline."""
    if rc < 1.5 or min(sub.shape) < 3 * rc:
        return []
    f = sub.astype(np.float32)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3)
    mag = cv2.magnitude(gx, gy)
    thr = max(4.0 * 8.0, float(np.percentile(mag, 90)))   # (Sobel 3x3: 8x a grey level per pixel)
    ys, xs = np.nonzero(mag > thr)
    if len(xs) < 8:
        return []
    ux, uy = gx[ys, xs] / mag[ys, xs], gy[ys, xs] / mag[ys, xs]
    H, W = sub.shape
    acc = np.zeros((H, W), np.float32)
    for sgn in (1.0, -1.0):
        cx = np.rint(xs + sgn * rc * ux).astype(np.intp)
        cy = np.rint(ys + sgn * rc * uy).astype(np.intp)
        ok = (cx >= 0) & (cx < W) & (cy >= 0) & (cy < H)
        np.add.at(acc, (cy[ok], cx[ok]), 1.0)
    acc = cv2.GaussianBlur(acc, (0, 0), 1.0)
    need = 2.0 * math.pi * rc / 3.0 / (2.0 * math.pi * 1.0 ** 2) * 2.0   # (a third of the outline, blurred)
    k = max(3, int(2 * rc) | 1)
    peaks = (acc >= cv2.dilate(acc, np.ones((k, k), np.uint8))) & (acc > need * 0.15)
    py, px = np.nonzero(peaks)
    order = np.argsort(-acc[py, px])[:max_blobs]
    full = 2.0 * math.pi * rc / (2.0 * math.pi) * 2.0    # a full outline's blurred peak, roughly
    out = []
    for i in order:
        strength = min(1.0, float(acc[py[i], px[i]]) / full)
        b = Blob(float(px[i]), float(py[i]), math.pi * rc * rc, rc, 0.6 * strength,
                 (int(px[i] - rc), int(py[i] - rc), int(2 * rc), int(2 * rc)), (rc, rc), 0.0)
        out.append((b, float(px[i]), float(py[i])))
    return out


def _distance_to_segments(x: float, y: float, seg: np.ndarray) -> float:
    """Distance from (x, y) to a segment (2, 2), or to the nearest of K segments (K, 2, 2)."""
    if seg.ndim == 2:
        return _distance_to_segment(x, y, seg)
    return min(_distance_to_segment(x, y, sg) for sg in seg)


def _distance_to_segment(x: float, y: float, seg: np.ndarray) -> float:
    p0, p1 = seg[0], seg[1]
    d = p1 - p0
    t = float(np.clip(((x - p0[0]) * d[0] + (y - p0[1]) * d[1]) / max(d @ d, 1e-12), 0.0, 1.0))
    return math.hypot(x - p0[0] - t * d[0], y - p0[1] - t * d[1])
