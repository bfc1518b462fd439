"""A tracked frame's common case in one pass: the beam's angle near the last one, the ball where
it was predicted. The same compiled kernels with the same arguments and the same gates as
:class:`vision.sensor.BallSensor`'s general path (``measure_beam_angle`` with a prior, then
``refine_at`` at the prediction, then ``measurement_from_detection``), so the same numbers to the
bit; what it leaves out is their Python around the kernels (a frozen dataclass per step and a
copy of each with ``replace``, the fit image object, the dispatch on the kernel choice), about
half of a tracked frame's time outside the kernels.

Whenever the general path would take another branch (the angle moved more than a frame's worth
or was measured on too few rows, the fit at the prediction fails a gate, a colour frame, the
numpy reference in force, no prediction), :func:`track_fast` returns None before it has changed
anything, and the general path measures the frame from the start. Not for: finding a lost ball
(``vision.detector``), or anything the general path does not do.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from vision import beam_angle as _ba
from vision import subpixel as _sp
from vision.kernels import active_kernels, camera_arrays, compiled_calls, read_only
from vision.threshold import ball_up
from vision.types import ANGLE_FROM_IMAGE, Detection, Measurement, Status


def track_fast(sensor, img: np.ndarray, grey: np.ndarray, t_s: float, encoder_angle_rad: float | None,
               pred: np.ndarray) -> tuple[Detection, Measurement] | None:
    """``sensor``'s measurement of this frame and its track's update, or None (nothing changed).

    Parameters
    ----------
    sensor : vision.sensor.BallSensor
        Tracking (``pred`` its prediction), its kernels active.
    img, grey : (H, W) uint8 arrays
        The frame as the ball is searched in (grey: the same array) and in grey.
    t_s : float
    encoder_angle_rad : float or None
    pred : (2,) array
        The predicted centre, pixels.
    """
    kern = active_kernels()
    tr, P, rig = sensor._track, sensor.params, sensor.rig
    r0 = sensor.radius_px
    if (kern is None or img is not grey or img.ndim != 2 or tr.coast != 0
            or not math.hypot(float(tr.v[0]), float(tr.v[1])) < 0.75 * r0):
        return None
    px, py = float(pred[0]), float(pred[1])
    # --- the angle (BallSensor._angle, measure_beam_angle with a prior) -----------------------
    src = rig.detection.beam_angle_source
    angle_found = None
    if src == "level":
        angle, sig_a, source = 0.0, 0.0, "level"
    elif src == "encoder" and encoder_angle_rad is not None and math.isfinite(encoder_angle_rad):
        angle, sig_a, source = float(encoder_angle_rad), 0.0, "encoder"
    else:
        prior = tr.angle if tr.angle is not None else encoder_angle_rad
        if prior is None or not math.isfinite(prior):
            return None
        angle_found = _angle_near(kern, grey, rig, float(prior), px, py, 2.0 * r0 + 4,
                                  tr.edge_offset, P.beam)
        if angle_found is None:
            return None
        angle, sig_a, _, _ = angle_found
        source = ANGLE_FROM_IMAGE
    # --- the ball at the prediction (BallSensor._find's first try, detector.refine_at) ---------
    r_exp, shape = sensor.expected_terms_at(px, py)
    d = P.detector
    up = np.ascontiguousarray(ball_up(img, rig.detection.polarity))
    fit = _disc_at(kern, up, px, py, r_exp, shape, tr.edge_sigma, 0.5 * tr.contrast, d)
    if fit is None:
        return None
    x, y, r, cxx, cxy, cyy, used, n, con, sig_e = fit
    if math.hypot(x - px, y - py) > 2.0 * r0:
        return None           # (the general path's "jumped" check; a fit moves < 2.5 px)
    # --- the measurement (vision.measure.measurement_from_detection, detection_from_fit) ------
    packed = camera_arrays(rig)
    if packed is None:
        return None
    k = d.edge_bias_coeff
    b = k * sig_e * sig_e / r if math.isfinite(sig_e) and r > 0 else 0.0
    b2 = b * b
    c00, c01, c11 = cxx + b2, cxy + 0.0, cyy + b2
    a = angle if math.isfinite(angle) else 0.0
    p, v, out, sigma_m, sig_px = _calls(kern)[3](x, y, r, c00, c01, c11, a, float(sig_a), float(P.sigma_inflation),
                                              packed.camera, packed.pose, packed.H, packed.beam)
    status = Status.OUT_OF_RANGE if out else Status.OK
    det = Detection(Status.OK, x, y, r, sig_px, angle, float(min(1.0, used / n)),
                    "" if status is Status.OK else "ball centre beyond the beam's ends", (c00, c01, c11),
                    float(con), float(sig_e))
    meas = Measurement(t_s, p, v, sigma_m, status, angle, sig_a, source)
    # --- the track (BallSensor._angle's and _update's bookkeeping) ---------------------------
    if angle_found is not None:
        tr.angle, tr.angle_sigma, tr.edge_offset = angle_found[0], angle_found[1], angle_found[3]
        tr.last_angle, tr.angle_age = angle_found[0], 0
    tr.edge_sigma = sig_e
    # 0.5 v + 0.5 (xy - xy_old) element by element in floats: numpy's operations on the two
    # elements, without four array operations
    (v0, v1), (xo, yo) = tr.v.tolist(), tr.xy.tolist()
    tr.v = np.array([0.5 * v0 + 0.5 * (x - xo), 0.5 * v1 + 0.5 * (y - yo)])
    tr.xy, tr.radius, tr.coast = np.array([x, y]), r, 0
    if math.isfinite(con):
        tr.contrast = float(con)
    return det, meas


def _angle_near(kern, grey, rig, prior: float, ex_x: float, ex_y: float, ex_r: float, edge_offset,
                params) -> tuple[float, float, int, float] | None:
    """measure_beam_angle(grey, rig, prior, exclude_xy, ...) when it returns after its first fit
    near the prior: (angle, sigma, rows, edge offset); None for every other branch."""
    window = _ba._EDGE_WINDOW_PX
    if edge_offset is None and math.isfinite(rig.detection.beam_edge_offset_px):
        edge_offset, window = rig.detection.beam_edge_offset_px, _ba._CALIBRATED_EDGE_WINDOW_PX
    consts = _beam_constants(rig, params)
    if consts is None:
        return None
    pts_tab, nrm_tab, grid0, t, tm, cam, min_rows, min_step, min_snr, min_row_snr, geo, positions = consts
    # the geometry table's two rows beam_fit interpolates at the prior, computed if not yet
    # (beam_angle._fill_rows; the kernel's own index arithmetic)
    u1 = (prior - grid0) / _ba._GEOM_STEP_RAD
    if math.isfinite(u1):
        i1, done = math.floor(u1), geo[4]
        if 0 <= i1 < len(done) - 1 and not (done[i1] and done[i1 + 1]):
            _ba._fill_rows(geo, positions, prior)
    out = _calls(kern)[0](np.ascontiguousarray(grey), pts_tab, nrm_tab, grid0, _ba._GEOM_STEP_RAD, prior, t, tm,
                        ex_x, ex_y, float(ex_r), math.nan if edge_offset is None else float(edge_offset),
                        float(window), min_rows, min_step, min_snr, min_row_snr, cam.camera, cam.H, _ba.EDGE_FLOOR_PX)
    if out[0] != kern.OK:
        return None
    ang, sig, rows, off = out[1], out[2], out[3], out[4]
    # _measure's second fit (the angle moved by 0.02 rad or more) and _good's count of the rows
    # the ball hides: the general path's
    if not (math.isfinite(ang) and abs(ang - prior) < 0.02 and sig <= params.max_sigma_rad
            and rows >= params.min_row_fraction * params.stations and abs(ang - prior) <= params.max_step_rad):
        return None
    return ang, sig, rows, off


_KERNEL_NAMES = ("beam_fit", "refine_disc", "profile_radius", "measure")
_CALLS: dict = {}


def _calls(kern) -> tuple:
    """The fast path's kernels (``_KERNEL_NAMES``) as it calls them (``vision.kernels.compiled_calls``)."""
    return compiled_calls(kern, _KERNEL_NAMES, _CALLS)


#: the beam fit's arguments that depend only on the rig and the beam parameters, per (rig, params)
_BEAM_CONSTANTS: dict = {}


def _beam_constants(rig, params):
    """``_angle_near``'s per-rig constants for ``beam_fit`` (cached; the rig and the parameters
    are frozen): the geometry table (points, normals, its first angle; its rows computed as
    needed: the table's cache entry and the stations), the profile offsets, the packed camera,
    the gates as the kernel's types; None where ``_angle_near`` gives up
    (too few profile samples, a camera the kernels do not model)."""
    key = (id(rig), id(params))
    hit = _BEAM_CONSTANTS.get(key)
    if hit is not None and hit[0] is rig and hit[1] is params:
        return hit[2]
    positions, t, tm = _ba._stations(rig.beam.length_m, params.stations, params.span,
                                     float(params.band_px or rig.detection.search_margin_px))
    cam = camera_arrays(rig)
    consts = None
    if len(t) >= _ba._MIN_PROFILE_SAMPLES and cam is not None:
        geo = _ba._geometry_entry(rig, positions)
        _, grid, pts_tab, nrm_tab, _ = geo
        consts = (pts_tab, nrm_tab, float(grid[0]), read_only(t), read_only(tm), cam, int(params.min_rows),
                  float(params.min_step), float(params.min_snr), float(params.min_row_snr), geo, positions)
    if len(_BEAM_CONSTANTS) > 8:
        _BEAM_CONSTANTS.clear()
    _BEAM_CONSTANTS[key] = (rig, params, consts)
    return consts


@lru_cache(maxsize=256)
def _profile_radii(r_exp: float) -> np.ndarray:
    """The size check's radii for an expected radius (cached: ``r_exp`` takes the few values of
    the silhouette table's cells along the beam; the kernel only reads them)."""
    return np.arange(max(0.5 * r_exp, 0.5), 1.5 * r_exp + 1e-9, 0.5)


def _disc_at(kern, up, px: float, py: float, r_exp: float, shape, edge_sigma, min_contrast: float, d):
    """detector.refine_at(FitImage, px, py, r_exp, shape_px2=S, edge_sigma_px=edge_sigma,
    min_contrast=min_contrast) on a grey frame, ``shape`` the terms (S[0, 0], S[0, 1], S[1, 1]) of
    the conic S or None (``SilhouetteTable.expected_terms_at``): (x, y, r, cov_xx, cov_xy, cov_yy, rays used,
    rays, contrast, edge sigma) or None where refine_at returns None (refine_disc's arguments as
    refine_at passes them: 2 iterations, 0.5 px steps, its default contrast and ray floors)."""
    if not r_exp > 0:
        return None
    r = float(r_exp)             # (refine_disc starts at its radius prior, r_exp)
    n = int(min(96, max(16, round(2 * math.pi * r))))
    c, s, _ = _sp._circle_cached(n)
    sa = sb = sd = 0.0
    if shape is not None:
        sa, sb, sd = shape
    if not _sp._BASES_CACHE:
        _sp._BASES_CACHE.append(kern.new_bases_cache())
    out = _calls(kern)[1](up, px, py, r, c, s, sa, sb, sd, shape is not None, float(d.refine_half_width_px), 2.0, 2,
                           0.5, 4.0, 0.3, r, float(d.radius_prior_sigma),
                           math.nan if edge_sigma is None else float(edge_sigma), _sp._ALL_SIGMAS, len(_sp._SIGMAS),
                           _sp._WIDE_FRAC, _sp._BASES_CACHE[0])
    if out[0] != kern.OK:
        return None
    _, x, y, rf, cxx, cxy, cyy, used, con, _, sig_e, _ = out
    if not (math.isfinite(x) and abs(rf / r_exp - 1) < d.radius_tolerance and used >= 0.5 * n and math.hypot(x - px, y - py) < 2.5
            and con >= min_contrast):
        return None
    rad = _profile_radii(r_exp)
    if len(rad) < 5:
        return None
    cp, sp = _sp._profile_directions(32)
    rp = _calls(kern)[2](up, x, y, rad, cp, sp, 0.5)
    if not abs(rp / r_exp - 1) < 0.5 * d.radius_tolerance:
        return None
    return x, y, rf, cxx, cxy, cyy, used, n, con, sig_e
