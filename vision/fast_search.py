"""The blob search of :func:`vision.detector.find_ball` on a grey frame with the compiled kernels,
with less Python around the kernels: the same steps, kernels, arguments and gates as the general
path (``detector._select``, ``_refine_all``, ``_candidates``, ``blobs.blobs_above``,
``_refine_candidate``, ``_attempt``, ``_quality``, ``detection_from_fit``), so the same Detection
field by field; what it leaves out is their Python (a frozen ``Blob`` per component, a ``Levels``
and a ``DiscFit`` per step, numba's dispatcher typing each kernel's 4-23 arguments, a numpy
``arange`` per size check): ~0.045 ms a VGA frame (``benchmarks/bench_vision_speed.py``'s line
with and without it).

The rare branches call the general path's own functions: a thin component (the reference's
contour measures, ``blobs.find_blobs``), no blob of the ball's size (``detector._circle_votes``),
a motion streak (``detector._refine_streak``), the distance to the beam's image. Whenever its
preconditions do not hold (a colour frame, the numpy reference in force, an image the kernels'
entries cannot take), :func:`search_fast` returns None and the general path runs. Not for
finding candidates for a caller that chooses among them (``detector.find_candidates``), or
anything the general path does not do.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from vision import subpixel as _sp
from vision.blobs import Blob, find_blobs
from vision.kernels import TRACK_KERNELS, active_kernels, compiled_calls
from vision.threshold import binarize
from vision.types import Detection, Status


def _general():
    """vision.detector (imported here, not at the top: it imports this module)."""
    from vision import detector
    return detector


_NAN = math.nan
_PI = math.pi
#: a failed fit (subpixel._FAIL's fields): x, y, r, cov xx, xy, yy, rays used, rays, contrast,
#: rms, edge sigma, free radius
_FAIL = (_NAN, _NAN, _NAN, _NAN, _NAN, _NAN, 0, 0, 0.0, _NAN, _NAN, _NAN)


def search_fast(up: np.ndarray, fit_image, region: tuple[int, int, int, int], r_exp: float, settings, params,
                predicted_xy, gate: float, beam_segment, beam_margin_px, radius_at, shape_at) -> Detection | None:
    """``detector._select(up, fit_image, region, ..., relaxed=False)`` for a grey frame, or None
    (the general path then runs; nothing was computed).

    Parameters
    ----------
    up : (H, W) uint8 array
        The ball-up grey image (``fit_image``'s too).
    fit_image : vision.appearance.FitImage
        Of a grey frame (``fit_image.colour`` False).
    region, r_exp, settings, params, predicted_xy, gate, beam_segment, beam_margin_px, radius_at, shape_at
        As ``find_ball`` hands them to ``detector._select``.
    """
    kern = active_kernels()
    if (kern is None or fit_image.colour or up.dtype != np.uint8 or up.ndim != 2
            or not up.flags.c_contiguous):
        return None
    calls = _calls(kern)
    ctx = (calls, kern.OK, up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment,
           beam_margin_px, radius_at, shape_at)
    return _select(ctx, False)


def _select(ctx, relaxed: bool) -> Detection:
    """detector._select."""
    params = ctx[7]
    refined, scored = _refine_all(ctx, relaxed)
    if not refined:
        if not relaxed and params.relaxed_circularity < 1.0:
            det = _select(ctx, True)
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
    if len(refined) > 1 and ctx[8] is None:
        q2, fit2 = refined[1]
        far = math.hypot(fit2[0] - fit[0], fit2[1] - fit[1]) > fit[2]
        if far and q2 >= params.ambiguity_ratio * q:
            status, note = Status.AMBIGUOUS, (f"two balls: ({fit[0]:.1f}, {fit[1]:.1f}) and "
                                              f"({fit2[0]:.1f}, {fit2[1]:.1f})")
    return _detection(fit, status, q, note, params.edge_bias_coeff)


def _detection(fit: tuple, status: Status, score: float, note: str, k: float) -> Detection:
    """detector.detection_from_fit of a fit tuple."""
    x, y, r, cxx, cxy, cyy, _, _, con, _, es, _ = fit
    es, rr = float(es), float(r)
    b = k * es * es / rr if math.isfinite(es) and rr > 0 else 0.0
    b2 = b * b
    c00, c01, c11 = cxx + b2, cxy + 0.0, cyy + b2
    return Detection(status, x, y, r, sigma_px=float(math.sqrt(max(c00, c11))), score=float(min(1.0, score)),
                     note=note, cov_px2=(c00, c01, c11), contrast=float(con), edge_sigma_px=float(es))


def _refine_all(ctx, relaxed: bool) -> tuple[list, list]:
    """detector._refine_all (grey: no colour gate) with the fits as tuples."""
    calls, ok, up, fit_image, region, r_exp, settings, params, predicted_xy, gate, beam_segment, beam_margin_px, \
        radius_at, shape_at = ctx
    min_circ = settings.min_circularity * (params.relaxed_circularity if relaxed else 1.0)
    cands = _candidates(calls, up, region, r_exp, settings, params, min_circ)
    margin = beam_margin_px if beam_margin_px else settings.search_margin_px
    scored = []
    candidate_score = _general().candidate_score
    for b, x, y, r in cands:
        sc = candidate_score(b[4], b[8], b[9], x, y, r, r_exp, min_circ, radius_at, beam_segment, margin,
                             predicted_xy, gate)
        if sc is not None:
            scored.append((sc[0], x, y, sc[1], sc[2], b, sc[3]))
    scored.sort(key=lambda t: -t[0])

    refined = []
    H, W = up.shape
    tol = params.radius_tolerance
    for score, x, y, r, r_here, b, round_enough in scored[:params.max_candidates]:
        if r_here > 0 and abs(r / r_here - 1.0) > tol:
            continue
        q = None
        if round_enough:
            q, fit = _refine_candidate(calls, ok, up, x, y, r, r_here, score, params, shape_at, relaxed,
                                       b[8] >= params.streak_axis_ratio)
            if q is not None and b[8] >= params.round_axis_ratio and fit[6] < params.round_min_rays * fit[7]:
                q = None
        if q is None and b[8] < params.streak_axis_ratio:
            rs = r * math.sqrt(b[8]) if round_enough else r
            q, f = _general()._refine_streak(fit_image, _blob(b), x, y, rs, r_here, score, params, r)
            (cxx, cxy), (_, cyy) = f.cov_px2.tolist()
            fit = (f.x_px, f.y_px, f.radius_px, cxx, cxy, cyy, f.rays_used, f.rays_total, f.contrast, f.rms_px,
                   f.edge_sigma_px, f.radius_free_px)
        if q is not None and not (0.0 <= fit[0] <= W - 1 and 0.0 <= fit[1] <= H - 1):
            continue
        if q is not None:
            refined.append((q, fit))
    return refined, scored


def _blob(b: tuple) -> Blob:
    """The Blob of a candidate tuple (for the general path's streak fit)."""
    return Blob(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7])


def _blob_tuple(cx, cy, area, radius, circ, bbox, axes, angle) -> tuple:
    """A Blob's fields and its two derived measures as a tuple: (x, y, area, radius, circularity,
    bbox, axes, angle, axis_ratio, ellipse_fill) (Blob's properties' arithmetic)."""
    a, b = axes
    ratio = b / a if a > 0 else 1.0
    ae = _PI * a * b
    fill = min(area, ae) / max(area, ae) if ae > 0 else 0.0
    return (cx, cy, area, radius, circ, bbox, axes, angle, ratio, fill)


def _blobs_above(calls, sub: np.ndarray, threshold: int, lo: float, hi: float) -> list:
    """blobs.blobs_above(sub, threshold, lo, hi) (its compiled path) as blob tuples."""
    areas, stats, meas = calls[1](sub, threshold, lo, hi)
    k = len(areas)
    if k == 0:
        return []
    al, ml = areas.tolist(), meas.tolist()
    for i in range(k):
        if ml[i][9] > 0 and al[i] > 2:
            return [_blob_tuple(b.x_px, b.y_px, b.area_px, b.radius_px, b.circularity, b.bbox, b.axes_px,
                                b.angle_rad) for b in find_blobs(binarize(sub, threshold), lo, hi, 64)]
    if k == 1:
        order = [0]
    elif len(set(al)) == k:
        order = sorted(range(k), key=al.__getitem__, reverse=True)[:64]   # (distinct: any sort's order)
    else:
        order = np.argsort(-areas)[:64].tolist()                        # (ties: blobs_above's order)
    sl = stats.tolist()
    out = []
    for i in order:
        cx, cy, area, circ, a, b, angle = ml[i][:7]
        # (_blob_tuple inline)
        ratio = b / a if a > 0 else 1.0
        ae = _PI * a * b
        fill = min(area, ae) / max(area, ae) if ae > 0 else 0.0
        out.append((cx, cy, area, math.sqrt(area / _PI), circ, tuple(sl[i]), (a, b), angle, ratio, fill))
    return out


def _candidates(calls, up: np.ndarray, region, r_exp: float, settings, params, min_circularity: float) -> list:
    """detector._candidates with blob tuples."""
    x0, y0, x1, y1 = region
    s = max(1, int(r_exp / params.coarse_radius_px)) if r_exp > 0 else 1
    rc = r_exp / s
    area = _PI * rc * rc if r_exp > 0 else 0.0
    if not ((x1 - x0) >= s and (y1 - y0) >= s):
        sub, lev = _general().coarse_levels(up, region, s, area, min_contrast=params.min_contrast)
        thr, bg, ball = lev.threshold, lev.background, lev.ball
    else:
        sub, thr, bg, ball = calls[0](up, int(x0), int(y0), int(x1), int(y1), s, float(area), 0.3,
                                      float(params.min_contrast))
        thr = int(thr)
    if thr >= 256:
        return []
    contrast = ball - bg
    if r_exp > 0:
        lo = 0.4 * _PI * ((1 - params.radius_tolerance) * rc) ** 2
        hi = 1.3 * _PI * ((1 + params.radius_tolerance) * rc + 1) ** 2
    else:
        lo, hi = 12.0, _PI * (0.25 * min(sub.shape)) ** 2
    out: list = []
    smin, smax, sfill = params.min_streak_axis_ratio, params.streak_axis_ratio, params.min_streak_fill
    for frac in params.threshold_levels:
        t = int(bg + frac * contrast)
        for b in _blobs_above(calls, sub, t, float(lo), float(hi)):
            streak = smin <= b[8] < smax and b[9] >= sfill
            if b[4] < min_circularity and not streak:
                continue
            x = x0 + (b[0] + 0.5) * s - 0.5
            y = y0 + (b[1] + 0.5) * s - 0.5
            r = b[3] * s
            if r_exp <= 0 and r < params.min_radius_px:
                continue
            dup = -1
            for i, (_, x2, y2, r2) in enumerate(out):
                if math.hypot(x - x2, y - y2) < 0.5 * max(r, r2):
                    dup = i
                    break
            if dup < 0:
                out.append((b, x, y, r))
            elif b[4] > out[dup][0][4]:
                out[dup] = (b, x, y, r)
    if r_exp > 0 and not any(abs(r / r_exp - 1.0) <= params.radius_tolerance for _, _, _, r in out):
        for b, xc, yc in _general()._circle_votes(sub, rc):
            out.append((_blob_tuple(b.x_px, b.y_px, b.area_px, b.radius_px, b.circularity, b.bbox, b.axes_px,
                                    b.angle_rad),
                        x0 + (xc + 0.5) * s - 0.5, y0 + (yc + 0.5) * s - 0.5, rc * s))
    return out


def _refine_candidate(calls, ok, up, x, y, r, r_here, score, params, shape_at, relaxed, round_blob=False) -> tuple:
    """detector._refine_candidate (grey: the fit image is ``up`` itself, at the origin)."""
    q, fit = _attempt(calls, ok, up, x, y, r, r_here, score, params, shape_at, relaxed, x, y, r)
    again = round_blob and _general()._unsettled(r_here, r, fit[2])
    if q is not None and q >= params.min_score and not again:
        return q, fit
    if not math.isfinite(fit[0]) or math.hypot(fit[0] - x, fit[1] - y) <= params.refit_shift_px:
        return q, fit
    q2, fit2 = _attempt(calls, ok, up, x, y, r, r_here, score, params, shape_at, relaxed, fit[0], fit[1], fit[2],
                        by_fit=again)
    if q2 is not None and (q is None or q2 > q):
        return q2, fit2
    return q, fit


def _attempt(calls, ok, up, x, y, r, r_here, score, params, shape_at, relaxed, x0, y0, r0, by_fit=False) -> tuple:
    """detector._attempt: subpixel.refine_disc's compiled path with _attempt's arguments (3
    iterations, 0.5 px steps, its default contrast and ray floors, the width chosen), then
    _quality."""
    fit = _refine_disc(calls, ok, up, x0, y0, r0, params.refine_half_width_px, max(3.0, 0.45 * max(r, r_here)),
                       r_here or None, params.radius_prior_sigma, shape_at(x0, y0) if shape_at is not None else None)
    return _quality(calls, up, fit, x, y, r, r_here, score, params, relaxed, by_fit), fit


def _refine_disc(calls, ok, up, x_px, y_px, radius_px, half_width_px, first_extra_px, radius_prior_px,
                 radius_prior_sigma, shape_px2) -> tuple:
    """subpixel._refine_disc_compiled with iterations 3, step 0.5, min_contrast 4, min_ray_fraction
    0.3, the edge width chosen: the fit as a tuple."""
    x, y, r = float(x_px), float(y_px), max(float(radius_px), 1.5)
    has_prior = radius_prior_px is not None and radius_prior_px > 0
    if has_prior:
        r = float(radius_prior_px)
    n = int(min(96, max(16, round(2 * _PI * r))))
    c, s, _ = _sp._circle_cached(n)
    sa = sb = sd = 0.0
    if shape_px2 is not None:
        (sa, sb), (_, sd) = np.asarray(shape_px2, dtype=np.float64).tolist()
        if not has_prior and not radius_px:
            r = _sp._rays(n, np.asarray(shape_px2, dtype=np.float64).tobytes())[4]
    if not _sp._BASES_CACHE:
        _sp._BASES_CACHE.append(TRACK_KERNELS.load().new_bases_cache())
    out = calls[2](up, x, y, r, c, s, sa, sb, sd, shape_px2 is not None, float(half_width_px), float(first_extra_px),
                   3, 0.5, 4.0, 0.3, float(radius_prior_px) if has_prior else 0.0, float(radius_prior_sigma), _NAN,
                   _sp._ALL_SIGMAS, len(_sp._SIGMAS), _sp._WIDE_FRAC, _sp._BASES_CACHE[0])
    if out[0] != ok:
        return _FAIL
    _, x, y, r, cxx, cxy, cyy, used, con, rms, sig_e, r_free = out
    return (x, y, r, cxx, cxy, cyy, used, n, con, rms, sig_e, r_free)


def _quality(calls, up, fit, x, y, r, r_here, score, params, relaxed, by_fit=False) -> float | None:
    """detector._quality of a fit tuple (``subpixel.profile_radius``'s compiled path inline)."""
    fx, fy, rf = fit[0], fit[1], fit[2]
    if not math.isfinite(fx):
        return None
    tol = params.radius_tolerance
    if r_here > 0 and abs(rf / r_here - 1.0) > tol:
        return None
    if math.hypot(fx - x, fy - y) > max(3.0, 0.6 * max(r, r_here, rf if by_fit else 0.0)):
        return None
    H, W = up.shape
    used, n = fit[6], fit[7]
    cut = fx - rf < 0 or fy - rf < 0 or fx + rf > W - 1 or fy + rf > H - 1
    if (relaxed or cut) and used < params.relaxed_min_rays * n:
        return None
    q = score * min(1.0, used / (0.6 * n))
    if r_here > 0:
        rad = _profile_radii(0.5 * r_here, 1.5 * r_here)
        if len(rad) < 5:
            return None
        cp, sp = _sp._profile_directions(32)
        rp = calls[3](up, fx, fy, rad, cp, sp, 0.5)
        if not math.isfinite(rp) or abs(rp / r_here - 1.0) > tol / 2:
            return None
        es = fit[10] if math.isfinite(fit[10]) else 0.0
        q *= math.exp(-0.5 * ((rp / r_here - 1.0) / max(0.1, 0.7 * es / r_here)) ** 2)
        q /= math.exp(-0.5 * ((r / r_here - 1.0) / 0.25) ** 2)
    return q


@lru_cache(maxsize=256)
def _profile_radii(r_lo: float, r_hi: float) -> np.ndarray:
    """subpixel.profile_radius's radii at 0.5 px steps (cached: the kernel only reads them)."""
    return np.arange(max(float(r_lo), 0.5), float(r_hi) + 1e-9, 0.5)


_KERNEL_NAMES = ("coarse_levels", "label_blobs", "refine_disc", "profile_radius")
_CALLS: dict = {}


def _calls(kern) -> tuple:
    """The search's kernels (``_KERNEL_NAMES``) as it calls them (``vision.kernels.compiled_calls``)."""
    return compiled_calls(kern, _KERNEL_NAMES, _CALLS)
