"""Rig calibration from image files: find the ball in teach-in images (with the vision's
detector), the pattern on the beam's face, and fit (:mod:`calibration.teach_in`); the library
call behind ``ballbeam calibrate beam``.

A composition of the floors below: the fits are pure functions of pixel points
(``calibration.teach_in``), finding the ball is ``vision.detector``.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from ballbeam.teach_in_balls import find_near, find_teach_in_balls, refit
from calibration.beam_map import beam_points_px, beam_segment_px, image_to_plane, plane_to_image, position_to_plane
from calibration.camera_model import CameraModel
from calibration.intrinsics import read_grey
from calibration.patterns import PatternSpec, detect_pattern
from calibration.plane_pose import ScenePlane, ball_plane_from_pattern, pattern_plane, pattern_pose
from calibration.provenance import make_provenance
from calibration.report import teach_in_report_dict
from calibration.rig import BeamGeometry, DetectionSettings, Rig, VoltageMap, search_margin_for
from calibration.rig_file import load_camera
from calibration.silhouette import SilhouetteTable, ball_centre_to_plane, expected_radius_px
from calibration.rig_pose import (
    ANGLE_SIGMA_RAD,
    CENTRE_SIGMA_PX,
    MIN_TILT_RAD,
    PITCH_PRIOR_SIGMA_RAD,
    MeasuredValue,
    PosePoint,
    ball_radius_from_images,
    fit_pivot_height_on_plane,
    fit_rig_pose,
    measured_or_typed,
    sphere_radius_m,
    tilt_position_error_m,
)
from calibration.teach_in import TeachInResult, TeachPoint, build_rig, fit_teach_in, nominal_camera
from calibration.validate import CalibrationError, CalibrationUsageError
from vision.appearance import to_grey
from vision.beam_angle import BeamAngleParams, beam_edges, measure_beam_angle
from vision.denoise import along_line_sigma_px, noise_sigma, smoothed, smoothed_along
from vision.detector import find_ball_on_line
from vision.types import Detection, Status
from vision.measure import measurement_from_detection
from vision.sensor import SensorParams
from vision.sources import to_colour


def read_image(path: str | Path) -> np.ndarray:
    """A teach-in or reference image as it is: BGR for a colour file, grey for a grey one (8-bit),
    the EXIF orientation applied (:func:`vision.sources.to_colour`)."""
    img = cv2.imread(str(path), cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR)
    if img is None:
        raise CalibrationUsageError(f"image {path}: cannot be decoded")
    return to_colour(img)


#: a tilted teach-in image's beam angle less certain than this is not used for the pose fit: with
#: the ball 50 mm above the pivot axis, 3 mrad moves its modelled centre by 0.15 mm, about the
#: centres' own error at a typical scale
MAX_TILT_SIGMA_RAD = 0.003

#: a sweep image whose ball lies this far off the rigid beam the other tilted images fit (and
#: this many times their median residual) is left out of the fit with the pattern's plane: its
#: angle was measured on another edge. The tilted images' balls fit within about 1 mm (the POV
#: set: 0.0-1.1 mm after the fit; an image with a wrong edge, green_clutter_colour's sweep_05:
#: 8.8 mm)
SWEEP_OUTLIER_M, SWEEP_OUTLIER_RATIO = 0.003, 3.0

#: rounds of the sweep: the images whose beam edge or ball the first round did not find are
#: looked at again on the rig fitted with those it found (at most this many rounds in all).
#: POV rig yellow_far with the board: one tilted teach-in image left the pivot assumed at the
#: beam's middle, 0.1 m off, and 3 of its 6 sweep images were lost to it
SWEEP_ROUNDS = 3

#: teach-in images this noisy (grey levels) are searched smoothed (:func:`_noisy`) by
#: TEACH_IN_BLUR_PX. The ball's size is not known yet, and a blur for a large ball lets a small
#: one's shadow win. ``python benchmarks/bench_robustness.py --noisy-calibration 8`` (every image
#: of each POV rig with noise 8 added, calibrated, the noisy frames tracked) with 1 px:
#: black_glossy, ivory_groove, orange_rods, red_large 16/16 at 0.41-0.87 mm, yellow_far 15/16 at
#: 1.51 (its 7 px ball), the other five refused (teach-in balls out of order); at noise 4, 7 of
#: 10 calibrate (3 without smoothing). With the run-time sensor's 0.25 px per level (2.1 px at
#: noise 8; scratch runs) yellow_far took the ball's shadow (3/16, 4 wrong) and steel_rods a block
#: (5/16, 3 wrong)
DENOISE_MIN_NOISE = SensorParams.denoise_min_noise
TEACH_IN_BLUR_PX = 1.0

#: a typed radius whose outline the teach-in images show within this fraction is taken as seen
#: (the apparent radius is measured to 1-3 % on the POV set's non-metal balls: 22.6 / 22.5 mm,
#: 20.2 / 20.0, 19.0 / 19.0, 24.7 / 25.0); beyond it the detector is told the outline it sees
SILHOUETTE_SCALE_TOL = 0.05


def level_subset(points: Sequence[TeachPoint], camera: CameraModel, beam: BeamGeometry,
                 projective: bool | None) -> list[int]:
    """Indices of the ball points that lie on one line (the level ones): the point farthest from
    the line of the others is dropped while it is more than ``max(2 mm, 0.5 % of the length)``
    off it and three or more remain (a tilted image's ball leaves the level line by centimetres).
    When the balls' image positions are out of order against their typed positions (the line's
    fit refuses), once, the largest set in order is kept (:func:`_in_order`)."""
    idx = [i for i, q in enumerate(points) if q.on == "ball"]
    tol = max(0.002, 0.005 * beam.length_m)
    reordered = False
    while len(idx) > 2:
        try:
            # (a projective map through three points fits them exactly: it cannot tell which is off)
            res = fit_teach_in([points[i] for i in idx], camera, beam, projective=projective if len(idx) >= 4 else False)
        except CalibrationError:
            # the positions do not increase along the balls' line: a ball found in the wrong
            # place (another round thing, under heavy noise); once, the largest set in order
            keep = [] if reordered else _in_order([points[i] for i in idx], camera)
            reordered = True
            if not 2 <= len(keep) < len(idx):
                break
            idx = [idx[k] for k in keep]
            continue
        off = np.abs(np.asarray(res.off_line_m))
        worst = int(np.argmax(off))
        if off[worst] <= tol:
            break
        idx.pop(worst)
    return idx


def consistent_balls(points: Sequence[TeachPoint], camera: CameraModel, beam: BeamGeometry,
                     projective: bool | None) -> int:
    """How many of the teach-in balls agree with one rig: the level ones on one line
    (:func:`level_subset`), and the others where a beam tilted by up to ``TILTED_BAND_RAD`` about
    a pivot on it can put a ball (off the line by at most that angle times the farther end's
    distance from the middle, within the beam's length along it). The tilted images count: a
    thing that moves along another line with the ball (its reflection in a polished table, its
    shadow) can line up in as many level images as the ball does where a detection failed."""
    # a thing in the same place (within SAME_PLACE_PX) in images whose balls are typed apart is
    # a fixture, not the ball: none of them counts
    xy = np.array([[q.x_px, q.y_px] for q in points])
    pos = np.array([q.position_m for q in points])
    fixed = {i for i in range(len(points)) for j in range(len(points))
             if i != j and math.hypot(*(xy[i] - xy[j])) <= SAME_PLACE_PX
             and abs(pos[i] - pos[j]) >= 0.02 * beam.length_m}
    points = [q for i, q in enumerate(points) if i not in fixed]
    if len(points) < 2:
        return len(points)
    idx = level_subset(points, camera, beam, projective)
    rest = [i for i in range(len(points)) if i not in idx]
    if len(idx) < 2 or not rest:
        return len(idx)
    try:
        res = fit_teach_in([points[i] for i in idx], camera, beam,
                           projective=projective if len(idx) >= 4 else False)
    except CalibrationError:
        return len(idx)
    rig = Rig(camera=camera, plane=res.plane, beam=beam)
    XY = image_to_plane(rig, np.array([[points[i].x_px, points[i].y_px] for i in rest]))
    L = beam.length_m
    band = TILTED_BAND_RAD * 0.5 * L
    near = (np.abs(XY[:, 1] - beam.ball_centre_height_m) <= band) \
        & (XY[:, 0] + beam.pivot_from_left_m >= -0.05 * L) & (XY[:, 0] + beam.pivot_from_left_m <= 1.05 * L)
    return len(idx) + int(np.count_nonzero(near))


#: the steepest tilt a teach-in image is counted at by :func:`consistent_balls`, rad
TILTED_BAND_RAD = 0.2
#: two teach-in balls this close in the image, typed 2 % of the length or more apart, are one
#: fixture (:func:`consistent_balls`), px
SAME_PLACE_PX = 2.0


def _in_order(points: Sequence[TeachPoint], camera: CameraModel) -> list[int]:
    """Indices of the largest set of ``points`` whose image positions along their line
    (undistorted, the line's total least squares direction) increase with their typed positions
    (the longest such subsequence; the first of equally long ones)."""
    xy = camera.undistort_px(np.array([[q.x_px, q.y_px] for q in points], np.float64))
    pos = np.array([q.position_m for q in points])
    c = xy - xy.mean(axis=0)
    e = np.linalg.svd(c)[2][0]
    u = c @ e
    if np.dot(u - u.mean(), pos - pos.mean()) < 0:
        u = -u
    order = sorted(range(len(points)), key=lambda k: (pos[k], u[k]))
    best: list[list[int]] = []          # best[k]: the longest run in order ending at order[k]
    for k, i in enumerate(order):
        prev = [best[j] for j in range(k) if u[order[j]] < u[i] and pos[order[j]] < pos[i]]
        best.append(max(prev, key=len, default=[]) + [i])
    return sorted(max(best, key=len, default=[]))


def _enough_level(level: list[int], points, why: str) -> None:
    """Refuse, naming the images, when fewer than two level teach-in images are left."""
    if len(level) >= 2:
        return
    have = ", ".join(Path(points[i].label).name for i in level) or "none"
    raise CalibrationError(f"teach-in: {len(level)} level image(s) left ({have}): {why}; the ball-centre "
                           "line needs two or more with the beam level (three or more, spread over the "
                           "beam, check each other), besides the tilted ones")


#: the first look at a teach-in image's beam angle, where none is found within the calibrated
#: edge's usual window (``BeamAngleParams.calibrated_window_px``, 3 px), looks this far from its
#: offset: the level images' line turns about the pivot the rig assumes until the tilted images
#: have measured it, and a steep tilt then moves the edge's offset by more (POV-Ray's
#: green_clutter_colour, its teach_05 at 0.141 rad: 5.3 px); what it finds is taken only as
#: certain as a tilted image's angle must be (``MAX_TILT_SIGMA_RAD``: further from the offset
#: other straight edges may lie, a shadow's, the beam's other face). Measured together with the
#: teach-in fits' restart (``vision.detector.UNSETTLED_RADIUS_CHANGE``; ``bench_pov.py``, the
#: sixteenth session's closing note): from the images green_clutter_colour 0.844 -> 0.749 mm
#: (its height measured again: with the teach-in changes alone it was lost, 1.35 mm), yellow_far 0.735 ->
#: 0.544, oblique_wide_colour 0.789 -> 0.399
FIRST_EDGE_WINDOW_PX = 9.0


def _angles(greys: list[np.ndarray], rig: Rig, dets: list, priors: list[float] | None = None
            ) -> list[tuple[float, float]]:
    """The beam's angle (and sigma) in each teach-in image, measured with ``rig`` (the ball's own
    outline kept out of the edge fit); NaN where the beam was not found. With ``priors`` (the
    angles measured before, with another rig), an angle is measured near its prior and kept
    there: a refined rig moves the angles by a few mrad, not more (a jump means another edge)."""
    out = []
    for k, (img, d) in enumerate(zip(greys, dets)):
        prior = None if priors is None else priors[k]
        m = measure_beam_angle(img, rig, prior, exclude_xy=(d.x_px, d.y_px), exclude_radius_px=2.0 * d.radius_px + 4)
        if prior is None and not m.ok:
            wide = measure_beam_angle(img, rig, None, exclude_xy=(d.x_px, d.y_px), exclude_radius_px=2.0 * d.radius_px + 4,
                                      params=BeamAngleParams(calibrated_window_px=FIRST_EDGE_WINDOW_PX))
            if wide.ok and wide.sigma_rad <= MAX_TILT_SIGMA_RAD:
                m = wide    # (a wider window's edge only if it is a tilted image's good edge)
        if prior is not None and math.isfinite(prior) and not (m.ok and abs(m.angle_rad - prior) <= 0.02):
            out.append((prior, math.nan))
            continue
        out.append((m.angle_rad, m.sigma_rad) if m.ok else (math.nan, math.nan))
    return out


#: the note of a sweep image whose beam is level (counted: every sweep image level is warned about)
_LEVEL_SWEEP = "the beam is level there"
#: the notes of a teach-in image whose angle is not used (matched when it is used after all)
_CONTRADICTS = "the beam angle measured there"
_UNMEASURED = ": the beam's angle could not be measured there: not used"
_UNCERTAIN = "the beam angle there"


def _sweep_ball(path, rig: Rig, noise: float = 0.0):
    """(image, detection, angle) of a sweep image: the beam's angle measured, the ball found
    along the ball-centre line at it; or a note saying why the image is not used. ``noise``: the
    teach-in images' (:func:`_noisy`), the sweep's smoothed as they are."""
    img = read_image(path)
    grey = to_grey(img)
    if noise >= DENOISE_MIN_NOISE:
        img = smoothed(img, TEACH_IN_BLUR_PX)
        grey = _along_beam(grey, rig, noise)
    m = measure_beam_angle(grey, rig, None)
    name = Path(path).name
    if not m.ok:
        return f"sweep image {name}: no beam edge found: not used"
    if abs(m.angle_rad) < MIN_TILT_RAD:
        return f"sweep image {name}: {_LEVEL_SWEEP} ({m.angle_rad:+.3f} rad): not used"
    table = SilhouetteTable(rig, expected_radius_px(rig))
    d = find_ball_on_line(img if rig.detection.ball_colour_bgr is not None else grey, rig.detection,
                          beam_segment_px(rig, m.angle_rad), table.radius_at, shape_at=table.shape_at)
    if d.status is not Status.OK:
        return f"sweep image {name}: ball not found on the beam: not used"
    return img, d, m.angle_rad


def _teach_in_radius_at(rig: Rig, dets: list):
    """The radius the teach-in balls are refitted with, ``(x_px, y_px) -> px``: the rig's
    silhouette when it has a pose; without one (the level images' line alone: no depth) an
    affine function of the image point fitted to the balls' own radii (a sphere's apparent
    radius is ``f R / Z`` and on a plane ``1 / Z`` is affine in the image point), where the rig
    would give one radius everywhere. POV rig blue_backlit_colour (camera yawed 17 deg): its
    balls 13.3-15.7 px, all refitted at 14.3, the nearest 1.4 px off its centre."""
    found = [d for d in dets if d is not None and math.isfinite(d.radius_px)]
    if rig.plane.rvec_cam_rig is not None or len(found) < 3:
        return SilhouetteTable(rig, expected_radius_px(rig)).radius_at
    x = np.array([d.x_px for d in found])
    y = np.array([d.y_px for d in found])
    r = np.array([d.radius_px for d in found])
    xm, ym = float(x.mean()), float(y.mean())
    # (balls along one line: the radius along it only)
    cols = [np.ones_like(x), x - xm] + ([y - ym] if np.std(y) >= 0.1 * np.std(x) else [])
    A = np.column_stack(cols)
    keep = np.ones(len(r), bool)
    for _ in range(2):      # one ball fitted on something else does not tilt the line
        coef = np.linalg.lstsq(A[keep], r[keep], rcond=None)[0]
        res = r - A @ coef
        mad = 1.4826 * float(np.median(np.abs(res[keep]))) + 0.05
        new = np.abs(res) <= 3.0 * mad
        if new.sum() < 3 or (new == keep).all():
            break
        keep = new
    c = [float(v) for v in coef] + [0.0] * (3 - len(coef))
    lo, hi = 0.5 * float(r.min()), 2.0 * float(r.max())
    return lambda xx, yy: min(hi, max(lo, c[0] + c[1] * (xx - xm) + c[2] * (yy - ym)))


def _readmitted(notes: list[str], name: str) -> list[str]:
    """The notes without those that said image ``name``'s angle was not used (it is now): measured
    on an edge that contradicts the ball, too uncertain, or not measured."""
    out = []
    for n in notes:
        if n.startswith((f"{name}: {_CONTRADICTS}", f"{name}: {_UNCERTAIN}")):
            continue
        head, sep, tail = n.partition(_UNMEASURED)
        if sep and not tail:
            names = [x for x in head.split(", ") if x != name]
            if not names:
                continue
            n = ", ".join(names) + sep
        out.append(n)
    return out


def _noisy(images: list[tuple[str, np.ndarray]]) -> tuple[list[tuple[str, np.ndarray]], float, str | None]:
    """The teach-in images as the ball is searched in them, their noise (grey levels, the median
    over the images of :func:`vision.denoise.noise_sigma`) and a note: a noisy camera's (at least
    ``DENOISE_MIN_NOISE``, the sensor's threshold) smoothed by ``TEACH_IN_BLUR_PX`` (the run-time
    sensor's second look, :meth:`vision.sensor.BallSensor._second_look`, smooths only where its
    first look fails, and for the ball's known size; here every image is searched once, by the
    teach-in's own rules)."""
    if not images:
        return images, 0.0, None
    noise = float(np.median([noise_sigma(im) for _, im in images]))
    if noise < DENOISE_MIN_NOISE:
        return images, noise, None
    blur = TEACH_IN_BLUR_PX
    note = (f"teach-in images noisy ({noise:.1f} grey levels): the ball found on them smoothed by {blur:.1f} px, "
            "the beam's angle on them smoothed along the beam")
    return [(name, smoothed(im, blur)) for name, im in images], noise, note


def _along_beam(grey: np.ndarray, rig: Rig, noise: float) -> np.ndarray:
    """A noisy image's grey smoothed along the level beam's image (vision.denoise.smoothed_along)."""
    (xa, ya), (xb, yb) = beam_segment_px(rig, 0.0, 0.0)
    return smoothed_along(grey, (float(xb - xa), float(yb - ya)), along_line_sigma_px(noise))


def _ball_at(image: np.ndarray, rig: Rig, position_m: float, angle_rad: float, radius_px: float):
    """The ball searched where ``rig`` puts a ball at ``position_m`` with the beam at ``angle_rad``
    (``find_near``): (its detection or None, that place in pixels)."""
    xy = plane_to_image(rig, position_to_plane(rig, np.array([position_m]), angle_rad))[0]
    return find_near(image, rig.detection, float(xy[0]), float(xy[1]), radius_px), xy


def _find_on_tilted(images, greys, dets, points, rig: Rig, strict: bool = True) -> tuple[list, list[str]]:
    """The ball where ``rig`` puts it at the beam's measured angle, in the images where it was
    not found; a CalibrationError names an image where it is still not found (``strict``; else
    None stays)."""
    r = float(np.median([d.radius_px for d in dets if d is not None]))
    out, notes = list(dets), []
    for i, d in enumerate(dets):
        if d is not None:
            continue
        m = measure_beam_angle(greys[i], rig, None)
        if not m.ok:
            if not strict:
                continue
            raise CalibrationError(f"teach-in image {points[i].label}: ball not found, and no beam edge to "
                                   "tell where it should be")
        found, xy = _ball_at(images[i][1], rig, points[i].position_m, m.angle_rad, r)
        if found is None:
            if not strict:
                continue
            raise CalibrationError(f"teach-in image {points[i].label}: ball not found (not where the level teach-in "
                                   f"puts it at the measured angle {m.angle_rad:+.3f} rad, ({xy[0]:.0f}, {xy[1]:.0f}) px)")
        out[i] = found
        notes.append(f"{Path(points[i].label).name}: ball found where the level teach-in puts it at "
                     f"{m.angle_rad:+.3f} rad")
    return out, notes


def _refound(image: np.ndarray, rig: Rig, dets: list, point: TeachPoint, angle_rad: float, sigma_rad: float,
             typed) -> Detection | None:
    """The ball where ``rig`` puts it at ``point``'s position and the beam's measured angle, when
    that angle is a good edge's (``sigma_rad`` within ``REFIND_MAX_SIGMA_RAD``) and the ball found
    there implies it (the test :func:`teach_in_from_images` applies to every teach-in ball); else
    None."""
    if not sigma_rad <= REFIND_MAX_SIGMA_RAD:
        return None
    r = float(np.median([d.radius_px for d in dets if d is not None]))
    found, _ = _ball_at(image, rig, point.position_m, angle_rad, r)
    if found is None:
        return None
    implied, _ = _implied_angle(rig, found, point.position_m, typed)
    return found if math.isfinite(implied) and abs(angle_rad - implied) <= max(0.03, 0.5 * abs(implied)) else None


#: a beam angle this certain tells where to look again for a ball that contradicts it
#: (:func:`_refound`): 10 mrad moves a ball 0.5 m from the pivot by 5 mm, a few pixels, which the
#: search near the spot (``find_near``) covers; the pose fit takes only angles within
#: MAX_TILT_SIGMA_RAD. (POV-Ray green_clutter's images as JPEG quality 50: a tilted teach-in
#: image's angle, measured around a poster's hexagon taken for the ball, had 3.1 mrad.)
REFIND_MAX_SIGMA_RAD = 0.01


def beam_edge_offset(greys: list[np.ndarray], rig: Rig, dets: list, level: list[int]) -> float:
    """The beam's own edge in the level teach-in images: among the straight edges below the
    resting ball (within four of its radii of the ball-centre line), the offset the images agree
    on (within 1.5 px) with the largest summed strength (of a tie, ``EDGE_TIE``, the one
    nearest the ball), present in at least half of them; median offset over those (px,
    negative: below, in pixels at the pivot's scale, :func:`vision.beam_angle.plane_scale_px`);
    NaN when none is.

    The summed strength picks a rod's or a face's outline over a weaker line nearer the ball (a
    specular highlight along a rod, which does not turn with the beam); an edge only some images
    show (a shadow, clutter behind) loses to one they all show. The beam's top and bottom edges
    both turn with it: either serves."""
    candidates = _edge_candidates(greys, rig, dets, level, -1)
    if not candidates:
        return math.nan
    top = max(score for score, _ in candidates)
    # edges within EDGE_TIE of the strongest are a tie: the one nearest the ball (the face it
    # rests on; the bottom edge meets the stand, the table or a shadow at steep angles)
    return max(o for score, o in candidates if score >= EDGE_TIE * top)


def _edge_candidates(greys: list[np.ndarray], rig: Rig, dets: list, level: list[int], side: int
                     ) -> list[tuple[float, float]]:
    """The straight edges on one side of the level ball-centre line (``side`` -1: below, 1: above,
    between 0.3 and 4 of the ball's radii from it) that at least half the level images show at one
    offset (within 1.5 px): (summed strength, median offset px) per offset."""
    per_image = []
    for i, d in zip(level, dets):
        edges = beam_edges(greys[i], rig, 0.0, exclude_xy=(d.x_px, d.y_px), exclude_radius_px=2.0 * d.radius_px + 4)
        near = [(o, abs(s)) for o, s in edges if 0.3 * d.radius_px < side * o <= 4.0 * d.radius_px]
        if near:
            per_image.append(near)
    candidates = []
    for o0 in sorted({o for near in per_image for o, _ in near}):
        members = [max((e for e in near if abs(e[0] - o0) <= 1.5), key=lambda e: e[1], default=None)
                   for near in per_image]
        members = [m for m in members if m is not None]
        if members and 2 * len(members) >= len(per_image):
            candidates.append((sum(s for _, s in members), float(np.median([o for o, _ in members]))))
    return candidates


def beam_is_above(greys: list[np.ndarray], rig: Rig, dets: list, level: list[int]) -> tuple[bool, float, float]:
    """Whether the beam's edges lie on the up side of the ball-centre line as ``rig`` takes it
    (a camera upside down, whose image's up is the rig's down: the teach-in's first map takes
    the image's up, :func:`calibration.teach_in.image_up_sign`), and the two sides' strongest
    summed edge strengths (below, above). Above only when its edges are ``BEAM_SIDE_RATIO``
    times as strong as below's: the ball rests on the beam, whose face or rods run along the
    ball's line just below it in every level image; above it only the wall and what hangs there."""
    below, above = (max((sc for sc, _ in _edge_candidates(greys, rig, dets, level, side)), default=0.0)
                    for side in (-1, 1))
    return above > BEAM_SIDE_RATIO * below and above > 0, below, above


#: the beam is taken to be on the image's up side of the ball (the camera upside down) when the
#: edges there are this many times as strong as those on the other (:func:`beam_is_above`).
#: POV-Ray's thirteen rigs as rendered (a scratch log of the two sides' strengths, fifteenth
#: session): the up side 0 on eight, at most 0.9 of the down side's (green_clutter_colour's
#: posters, 52 against 57; green_clutter 0.7, 53 against 76); four copies upside down
#: (benchmarks/transformed_rigs.py: ivory_groove and red_large rot180, ivory_groove and
#: orange_rods_colour vflip): the down side 0, the up side 128-215
BEAM_SIDE_RATIO = 3.0


#: summed strengths of two beam edges closer than this ratio are a tie (:func:`beam_edge_offset`).
#: POV-Ray's level teach-in images (a scratch log of the candidates, fourteenth session): the
#: top and bottom edges of green_clutter's beam 78.5 and 79.5, yellow_far's 29.0 and 29.0,
#: orange_rods' 269.0 and 267.8 summed grey levels per pixel, within 1-2 % of each other and
#: swapped by a 1 % change to the profiles; green_clutter's bottom edge then lost three frames
#: beyond -0.12 rad (the stand's block at its end). The next-nearest ratios, which stay
#: decided by strength: ivory_groove 0.86, oblique_wide_colour 0.79, steel_rods 0.74
EDGE_TIE = 0.9


#: how far the ball centre's height and the pivot may be from the values the calibration starts
#: from when they are not typed, m (before the tilted images measure them: a ball on a beam
#: sits 1-5 cm above its pivot axis; the pivot is where the user says, about the middle)
_HEIGHT_GUESS_SIGMA_M = 0.02
_PIVOT_GUESS_SIGMA_FRAC = 0.02


def _implied_angle(rig: Rig, det, position_m: float, typed: frozenset = frozenset()) -> tuple[float, float]:
    """The beam angle that puts a ball resting ``position_m`` from the left end where ``det`` is
    (through the rig's plane, its pivot and height: a rough figure before they are measured),
    and its uncertainty from the height's and the pivot's (those typed count as known): near
    the pivot the ball hardly moves as the beam turns, and the angle says little (teach_05 of
    the POV green_clutter rigs, 29 mm from the pivot: 0.046 implied for 0.141 measured and true)."""
    X, Y = image_to_plane(rig, np.array([[det.x_px, det.y_px]]))[0]
    x = position_m - rig.beam.pivot_from_left_m
    h = rig.beam.ball_centre_height_m
    if math.hypot(x, h) < 0.05 * rig.beam.length_m:
        return math.nan, math.nan
    a = math.atan2(h, x) - math.atan2(Y, X)
    s_h = 0.0 if "ball_centre_height_m" in typed else _HEIGHT_GUESS_SIGMA_M
    s_p = 0.0 if "pivot_from_left_m" in typed else _PIVOT_GUESS_SIGMA_FRAC * rig.beam.length_m
    sigma = math.hypot(x * s_h, h * s_p) / (x * x + h * h)
    return (a + math.pi) % (2 * math.pi) - math.pi, sigma


def _pose_residuals(rig: Rig, dets: list, angles: list[float], positions: list[float]) -> list[float]:
    """Each teach-in ball mapped through ``rig`` at its image's angle: position minus the known one."""
    out = []
    for d, a, s in zip(dets, angles, positions):
        _, m = measurement_from_detection(rig, d, a, 0.0)
        out.append(m.position_m - s)
    return out


def teach_in_from_images(ball_at: Sequence[tuple[float, str | Path]], camera: CameraModel,
                         beam: BeamGeometry, *, ends_px: tuple | None = None,
                         ball_plane: ScenePlane | None = None, face_plane: ScenePlane | None = None,
                         plane_rms_px: float = float("nan"), settings: DetectionSettings = DetectionSettings(),
                         projective: bool | None = None, polarity: str = "auto", colour="auto",
                         camera_calibrated: bool = False, typed: frozenset = frozenset(),
                         sweep: Sequence[str | Path] = ()
                         ) -> tuple[TeachInResult, DetectionSettings, list[str], BeamGeometry, tuple]:
    """Read teach-in images, find the ball in each, and fit.

    The level images fix the ball's line (:func:`calibration.teach_in.fit_teach_in`); the beam's
    angle is then measured in every image, and the tilted ones (with a calibrated camera) fix the
    pose, the pivot and the ball centre's height (:func:`calibration.rig_pose.fit_rig_pose`).

    Parameters
    ----------
    ball_at : sequence of (position_m, image path)
        The beam level or tilted (the angle is measured).
    ends_px : ((x, y), (x, y)), optional
        The beam's left and right end at the axis' height, pixels, on a reference image.
    polarity, colour
        The ball's appearance (:func:`ballbeam.teach_in_balls.find_teach_in_balls`).
    camera_calibrated : bool
        The camera's intrinsics come from a calibration (needed for the pose fit).
    typed : set of str
        Which of ``pivot_from_left_m``, ``ball_centre_height_m``, ``ball_radius_m`` the user
        gave: held in the fits, compared with the measured value.
    sweep : sequence of image paths
        The beam tilted, the ball resting somewhere on it (its position unknown, fitted): more
        evidence for the pivot and the height (e.g. frames of a recording of the beam moving).

    Returns
    -------
    result : TeachInResult
    settings : DetectionSettings (learned appearance)
    notes : list of str
    beam : BeamGeometry (measured values where not typed)
    geometry : tuple of MeasuredValue (for the report)
    """
    raw = [(str(p), read_image(p)) for _, p in ball_at]
    images, noise, noise_note = _noisy(raw)
    if images and settings.search_margin_px == DetectionSettings.search_margin_px:
        # (the default margin is VGA's: larger images see the same rig larger)
        h0, w0 = images[0][1].shape[:2]
        settings = replace(settings, search_margin_px=round(search_margin_for(w0, h0), 1))
    points: list[TeachPoint] = []
    notes: list[str] = []
    dets: list = []
    geometry: list[MeasuredValue] = []
    if images:
        def on_one_line(chosen) -> int:
            pts = [TeachPoint(float(pos), d.x_px, d.y_px, "ball", name) for (pos, _), (name, _), d
                   in zip(ball_at, images, chosen) if d is not None]
            try:
                return consistent_balls(pts, camera, beam, projective) if len(pts) >= 2 else len(pts)
            except CalibrationError:
                return 0

        balls = find_teach_in_balls(images, settings, polarity=polarity, colour=colour,
                                    beam_segment=None if ends_px is None else np.asarray(ends_px, np.float64),
                                    consistent=on_one_line)
        dets, settings, notes = list(balls.detections), balls.settings, list(balls.notes)
        if noise_note:
            notes.insert(0, noise_note)
        points += [TeachPoint(float(pos), d.x_px, d.y_px, "ball", name) if d is not None
                   else TeachPoint(float(pos), math.nan, math.nan, "ball", name)
                   for (pos, _), (name, _), d in zip(ball_at, images, dets)]
    axis = []
    if ends_px is not None:
        (lx, ly), (rx, ry) = ends_px
        axis = [TeachPoint(0.0, float(lx), float(ly), "axis", "--left"),
                TeachPoint(beam.length_m, float(rx), float(ry), "axis", "--right")]
    found = [i for i, d in enumerate(dets) if d is not None]
    level = [found[k] for k in level_subset([points[i] for i in found], camera, beam, projective)] if found else []
    res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                       projective)
    if not dets:
        return res, settings, notes, beam, ()
    rig_l = build_rig(res, camera, beam, detection=settings)
    greys = ([_along_beam(to_grey(im), rig_l, noise) for _, im in raw] if noise >= DENOISE_MIN_NOISE
             else [to_grey(im) for _, im in images])
    flip, below, above = beam_is_above(greys, rig_l, [dets[i] for i in level], level)
    if flip:
        res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=-res.up_sign)
        rig_l = build_rig(res, camera, beam, detection=settings)
        notes.append(f"the beam's edges lie above the ball as the image shows it ({above:.0f} against {below:.0f} "
                     "below): the camera is upside down; the beam's side taken as down")
    if res.up_sign == -1:
        notes.append("the view is mirrored (seen with the ball above the beam, the beam's left end, position 0, is to "
                     "the right of its right end): the rig seen from behind, or a mirrored image (a webcam's mirror "
                     "setting); positions and angles are the beam's own, from its left end, its right end down "
                     "positive")
    edge = beam_edge_offset(greys, rig_l, [dets[i] for i in level], level)
    if math.isfinite(edge):
        settings = replace(settings, beam_edge_offset_px=round(edge, 2))
        notes.append(f"the beam's edge: {abs(edge):.1f} px below the ball-centre line (the beam angle is "
                     "measured on it, not on a shadow)")
    if len(found) < len(dets):
        # not found at first (a tilted beam moves much of the image): where the level rig
        # expects it, at the angle the beam's edges show
        dets, more = _find_on_tilted(images, greys, dets, points, build_rig(res, camera, beam, detection=settings),
                                     strict=False)
        notes += more
        lost = [i for i, d in enumerate(dets) if d is None]
        if lost:
            # an image where the ball is still not found is left out, and said so; the others
            # calibrate (the level fit above did not use it)
            for i in lost:
                notes.append(f"teach-in image {Path(points[i].label).name}: ball not found (not where the level "
                             f"teach-in puts it at the beam's measured angle either): not used")
            keep = [i for i in range(len(dets)) if dets[i] is not None]
            level = [keep.index(i) for i in level]
            images, greys, dets, points = ([v[i] for i in keep] for v in (images, greys, dets, points))
        points = [replace(q, x_px=d.x_px, y_px=d.y_px) for q, d in zip(points, dets)]
    if "ball_radius_m" not in typed:
        # the ball's size from the level images before the refits use it (a default size the
        # ball does not have would bias every centre: the fit's radius prior is tight)
        rho = [g for g in _level_geometry(res, camera, beam, dets, level, typed) if g.key == "ball_radius_m"][0]
        if math.isfinite(rho.value):
            beam = replace(beam, ball_radius_m=rho.value)
    else:
        # a typed radius is the ball's; the outline the images show may be smaller (a mirror-
        # like ball whose rim reflects the wall behind it): the detector is told the outline
        # it will find (silhouette_scale), the geometry keeps the typed radius
        # (measured as without a typed radius: the first fits' outline, refitted with it as
        # the prior; the first fits alone read small balls small by the edges' blur)
        probe = replace(beam, ball_radius_m=_seen_radius_m(res, camera, beam, dets, level)[0])
        rig_p = build_rig(res, camera, probe, detection=settings)
        seen, s_seen = _seen_radius_m(res, camera, probe, refit(
            [im for _, im in images], settings, dets, _teach_in_radius_at(rig_p, dets)), level)
        k = seen / beam.ball_radius_m
        tol = max(SILHOUETTE_SCALE_TOL, 3.0 * s_seen / beam.ball_radius_m if math.isfinite(s_seen) else 0.0)
        if math.isfinite(k) and 0.5 <= k <= 1.5 and abs(k - 1.0) > tol:
            settings = replace(settings, silhouette_scale=round(k, 4))
            notes.append(f"the ball's outline in the teach-in images is {k:.3f} of the typed radius's "
                         f"({seen * 1e3:.2f} against {beam.ball_radius_m * 1e3:.2f} mm; a mirror-like ball's "
                         "rim reflects the background): the detector expects the outline it sees "
                         "(detection.silhouette_scale), the geometry uses the typed radius")
    rig0 = build_rig(res, camera, beam, detection=settings)
    # the balls fitted again with the radius this rig expects (as the run-time sensor will), and
    # the level fit redone on them
    dets = refit([im for _, im in images], settings, dets, _teach_in_radius_at(rig0, dets))
    points = [replace(q, x_px=d.x_px, y_px=d.y_px) for q, d in zip(points, dets)]
    res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                       projective, up_sign=res.up_sign)
    rig0 = build_rig(res, camera, beam, detection=settings)
    angles = _angles(greys, rig0, dets)
    # a ball at a known position tells roughly how far the beam is tilted: an edge that says
    # otherwise (another straight edge in view: a poster, a shelf) is looked for again near it
    for i, (a, sa) in enumerate(angles):
        implied, s_implied = _implied_angle(rig0, dets[i], points[i].position_m, typed)
        near = max(0.03, 0.5 * abs(implied))
        if math.isfinite(implied) and not (math.isfinite(a) and abs(a - implied) <= near):
            m = measure_beam_angle(greys[i], rig0, implied, exclude_xy=(dets[i].x_px, dets[i].y_px),
                                   exclude_radius_px=2.0 * dets[i].radius_px + 4)
            # an edge near the implied angle replaces the one measured only if it is a good edge
            # too (sigma within what a tilted image's angle may have): near any angle a poster's
            # pattern or the stand offers some edge
            good = m.ok and (m.sigma_rad <= MAX_TILT_SIGMA_RAD or not sa <= MAX_TILT_SIGMA_RAD)
            if good and abs(m.angle_rad - implied) <= near:
                angles[i] = (m.angle_rad, m.sigma_rad)
            elif math.isfinite(a) and abs(a - implied) <= max(near, 3.0 * s_implied):
                pass        # the implied angle too uncertain to overrule the edge measured
            elif math.isfinite(a) and i not in level and (again := _refound(images[i][1], rig0, dets, points[i],
                                                                            a, sa, typed)) is not None:
                # the edge a good one, and the ball where the line puts it at that angle: what
                # was taken for the ball first was something else (a poster's round shape, in
                # the same place in two images)
                notes.append(f"{Path(points[i].label).name}: the ball first taken there, ({dets[i].x_px:.0f}, "
                             f"{dets[i].y_px:.0f}) px, contradicted the beam's edge ({a:+.3f} rad); found again "
                             "where the level teach-in puts it at that angle")
                dets[i] = again
                points[i] = replace(points[i], x_px=again.x_px, y_px=again.y_px)
                m = measure_beam_angle(greys[i], rig0, a, exclude_xy=(again.x_px, again.y_px),
                                       exclude_radius_px=2.0 * again.radius_px + 4)
                if m.ok:     # (measured again without the rows the wrong ball hid)
                    angles[i] = (m.angle_rad, m.sigma_rad)
            elif math.isfinite(a) and i not in level:
                # off the level line, and no edge agrees with where the ball is: the one
                # measured is another straight edge, and an angle taken from it would bend the
                # pose fit; not used (on the line, the ball's known position may be the wrong
                # one: the residuals say so)
                notes.append(f"{Path(points[i].label).name}: {_CONTRADICTS} ({a:+.3f} rad) "
                             f"contradicts the ball's position (about {implied:+.3f} rad), and no beam edge "
                             "agrees with it: not used")
                angles[i] = (math.nan, math.nan)
    for i, (a, sa) in enumerate(angles):
        if math.isfinite(a) and abs(a) >= MIN_TILT_RAD and not sa <= MAX_TILT_SIGMA_RAD:
            # the pose fit takes the angles as exact: an edge this uncertain (short, or mostly
            # behind the ball) would move the fitted height by more than the centres tell
            notes.append(f"{Path(points[i].label).name}: {_UNCERTAIN} ({a:+.3f} rad) is uncertain to "
                         f"{sa * 1e3:.1f} mrad (more than {MAX_TILT_SIGMA_RAD * 1e3:.0f}): not used")
            angles[i] = (math.nan, math.nan)
    unmeasured = [i for i, (a, _) in enumerate(angles) if not math.isfinite(a)]
    if unmeasured:
        # no beam edge found: the image cannot tell whether the beam was level
        names = ", ".join(Path(points[i].label).name for i in unmeasured)
        notes.append(f"{names}{_UNMEASURED}")
        level = [i for i in level if i not in unmeasured]
        _enough_level(level, points, f"the beam's angle could not be measured in {names}")
        res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=res.up_sign)
        rig0 = build_rig(res, camera, beam, detection=settings)
    tilted = [i for i, (a, _) in enumerate(angles) if math.isfinite(a) and abs(a) >= MIN_TILT_RAD]
    if any(i in tilted for i in level):     # (a tilted image that happened to fit the line)
        level = [i for i in level if i not in tilted]
        _enough_level(level, points, "the others are tilted (" + ", ".join(
            Path(points[i].label).name for i in tilted) + ")")
        res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=res.up_sign)
    dropped = [i for i in range(len(points)) if i not in level and i not in tilted and i not in unmeasured]
    if dropped:
        # a level image whose ball is off the level line: something else was taken for the ball
        # there; look again where the line puts it
        again = [None if i in dropped else d for i, d in enumerate(dets)]
        dets2, more = _find_on_tilted(images, greys, again, points, rig0, strict=False)
        for i in dropped:
            if dets2[i] is not None:
                dets[i] = dets2[i]
                points[i] = replace(points[i], x_px=dets[i].x_px, y_px=dets[i].y_px)
                level.append(i)
                notes.append(f"{Path(points[i].label).name}: the ball first taken there was off the level line; "
                             "found again where the line puts it")
        level.sort()
        dropped = [i for i in dropped if i not in level]
        if len(level) >= 2:
            res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane,
                               plane_rms_px, projective, up_sign=res.up_sign)
            rig0 = build_rig(res, camera, beam, detection=settings)
    if dropped and len(level) >= 3:
        # the others agree on the line: this image's ball was not found where it must be (the
        # ball in front of something that hides its outline); left out, said so
        for i in dropped:
            notes.append(f"teach-in image {Path(points[i].label).name}: the ball found there is off the level "
                         f"beam's line (measured angle {angles[i][0]:+.3f} rad) and not found on it: not used")
            angles[i] = (math.nan, math.nan)
        dropped = []
    if dropped:
        raise CalibrationError("teach-in image(s) " + ", ".join(points[i].label for i in dropped)
                               + ": the ball is off the level beam's line, but the beam is not tilted there "
                               "(measured angle " + ", ".join(f"{angles[i][0]:+.3f}" for i in dropped)
                               + " rad): misplaced ball, or a wrong --ball-at position?")
    first = None     # the pose fit of the teach-in images alone, when they have tilted ones
    if sweep and camera_calibrated:
        rig_sw = rig0
        if tilted and ball_plane is None:   # the sweep's balls searched with the pivot and height the tilted images give
            first = _fit_pose(points, dets, greys, angles, level, tilted, camera, beam, settings, res, typed)
            rig_sw = build_rig(first[0], camera, first[1], detection=settings)
        elif tilted:
            on_plane = _fit_on_plane(points, dets, greys, angles, level, tilted, axis, camera, beam, settings,
                                     res, typed, ball_plane, face_plane, plane_rms_px, projective)
            rig_sw = build_rig(on_plane[0], camera, on_plane[1], detection=settings)
        n0, n_level = len(points), 0
        pending, failed = list(sweep), []
        for _ in range(SWEEP_ROUNDS):
            failed, added = [], 0
            for path in pending:
                found_sw = _sweep_ball(path, rig_sw, noise)
                if isinstance(found_sw, str):
                    failed.append((path, found_sw))
                    continue
                img_sw, d_sw, a_sw = found_sw
                images.append((str(path), img_sw))
                greys.append(to_grey(img_sw))
                dets.append(d_sw)
                points.append(TeachPoint(math.nan, d_sw.x_px, d_sw.y_px, "ball", str(path)))
                angles.append((a_sw, math.nan))
                tilted.append(len(points) - 1)
                added += 1
            pending = [path for path, why in failed if _LEVEL_SWEEP not in why]
            # (with the pattern's plane only: without it, the plane's tilt about the beam's axis,
            # which the images hardly measure, moved with such an image: POV yellow_far's teach_06
            # -5.7 -> -11.9 deg, 0.81 -> 0.85 mm and a ball on a frame without one)
            lost = [i for i in unmeasured if i not in level and i not in tilted] if ball_plane is not None else []
            if not ((pending or lost) and added):
                break
            # the rig fitted with the sweep images found: the others looked at again on it (a
            # pivot the teach-in images hardly measured, 0.1 m off, turns the line searched at a
            # steep angle away from the beam's edge and the ball)
            if ball_plane is None:
                again = _fit_pose(points, dets, greys, angles, level, tilted, camera, beam, settings, res, typed)
            else:
                again = _fit_on_plane(points, dets, greys, angles, level, tilted, axis, camera, beam, settings,
                                      res, typed, ball_plane, face_plane, plane_rms_px, projective)
            rig_sw = build_rig(again[0], camera, again[1], detection=settings)
            # and the teach-in images whose angle was not believed (measured on another edge
            # where the rig then put the ball): measured again on this rig, used if the edge
            # found agrees with the ball's known position
            for i in lost:
                m = measure_beam_angle(greys[i], rig_sw, None, exclude_xy=(dets[i].x_px, dets[i].y_px),
                                       exclude_radius_px=2.0 * dets[i].radius_px + 4)
                implied, s_implied = _implied_angle(rig_sw, dets[i], points[i].position_m, typed)
                if (m.ok and m.sigma_rad <= MAX_TILT_SIGMA_RAD and abs(m.angle_rad) >= MIN_TILT_RAD
                        and abs(m.angle_rad - implied) <= max(0.01, 3.0 * s_implied)):
                    angles[i] = (m.angle_rad, m.sigma_rad)
                    tilted.append(i)
                    notes[:] = _readmitted(notes, Path(points[i].label).name)
                    notes.append(f"{Path(points[i].label).name}: its beam angle measured again on the rig the "
                                 f"sweep images refined, {m.angle_rad:+.3f} rad (the ball's position implies "
                                 f"{implied:+.3f}): used")
        for path, why in failed:
            notes.append(why)
            n_level += _LEVEL_SWEEP in why
        notes.append(f"{len(points) - n0} of {len(sweep)} sweep images used (the ball's position there fitted)")
        if len(sweep) >= 3 and n_level == len(sweep):
            # (POV-Ray steel_rods with noise 8 in every image: a level edge taken for the beam's)
            notes.append(f"warning: the beam measured level in all {len(sweep)} sweep images: the edge taken "
                         "for the beam's may be another one (track a sweep image with --overlay: the "
                         "ball-centre line is drawn at the angle measured), or the recording did not tilt "
                         "the beam")
    if tilted and ball_plane is None and camera_calibrated:
        fitted = _fit_pose(points, dets, greys, angles, level, tilted, camera, beam, settings, res, typed)
        if first is not None and len(fitted[3]) == len(first[3]):
            # the sweep images (their balls' positions unknown, their angles from the edges
            # alone) are kept when they make the fit more certain; when they make it less
            # certain, they disagree with the teach-in images (an angle measured on another
            # edge): the teach-in images' fit stands
            worse = [(g.key, g.sigma, f.sigma) for g, f in zip(fitted[3], first[3])
                     if g.how == "measured" and g.key != "ball_radius_m" and math.isfinite(f.sigma)
                     and not g.sigma <= 1.5 * f.sigma]
            if worse:
                notes.append("sweep images not used: with them " + ", ".join(
                    f"{k} is less certain ({1e3 * a:.1f} mm against {1e3 * b:.1f} mm)" for k, a, b in worse)
                    + "; they disagree with the teach-in images")
                fitted = first
        res, beam, more, geometry = fitted
        notes += more
    elif tilted and camera_calibrated:
        res, beam, more, geometry = _fit_on_plane(points, dets, greys, angles, level, tilted, axis, camera, beam,
                                                  settings, res, typed, ball_plane, face_plane, plane_rms_px,
                                                  projective)
        notes += more
    elif tilted:
        why = "the pose fit needs a calibrated camera (--camera)"
        notes.append(f"{len(tilted)} tilted teach-in image(s) not used for the pivot and the ball centre's "
                     f"height: {why}; the level images alone were fitted")
        res = fit_teach_in([points[i] for i in level] + axis, camera, beam, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=res.up_sign)
    if not geometry:
        geometry = _level_geometry(res, camera, beam, dets, level, typed)
        beam = replace(beam, **{g.key: g.value for g in geometry if g.how == "measured" and g.key == "ball_radius_m"})
    thickness = beam_thickness(greys, build_rig(res, camera, beam, detection=settings), dets, level)
    if thickness is not None:
        geometry = list(geometry) + [thickness]
    return res, settings, notes, beam, tuple(geometry)


def beam_thickness(greys: list[np.ndarray], rig: Rig, dets: list, level: list[int]) -> MeasuredValue | None:
    """The beam's front face, top edge to bottom edge, in the level teach-in images (for the
    report: the sensor does not use it): the calibrated beam edge and the strongest edge of the
    opposite sign below it within six ball radii, at the ball-centre plane's scale there."""
    edge = rig.detection.beam_edge_offset_px
    if not math.isfinite(edge):
        return None
    hs = []
    for i in level:
        d = dets[i]
        edges = beam_edges(greys[i], rig, 0.0, exclude_xy=(d.x_px, d.y_px), exclude_radius_px=2.0 * d.radius_px + 4)
        top = [(o, s) for o, s in edges if abs(o - edge) <= 2.0]
        if not top:
            continue
        sgn = math.copysign(1.0, top[0][1])
        below = [(o, s) for o, s in edges if o < edge - 2.0 and o > edge - 6.0 * d.radius_px and s * sgn < 0]
        if not below:
            continue
        o_bot = max(below, key=lambda t: abs(t[1]))[0]
        # pixels across the beam -> metres, at the pivot (the offsets' scale there: both with
        # unit and with scaled profiles, vision.beam_angle.plane_scale_px): the plane's up normal
        px = plane_to_image(rig, np.array([[0.0, 0.0], [0.0, 0.01]]))
        m_per_px = 0.01 / max(float(np.hypot(*(px[1] - px[0]))), 1e-9)
        hs.append((top[0][0] - o_bot) * m_per_px)
    if not hs:
        return None
    return MeasuredValue("beam_thickness_m", float(np.median(hs)),
                         float(np.std(hs) / math.sqrt(len(hs))) if len(hs) > 1 else math.nan, "measured", math.nan,
                         "the front face, top edge to bottom edge, at the ball-centre plane's scale (report only)")


def _seen_radius_m(res: TeachInResult, camera: CameraModel, beam: BeamGeometry, dets: list, level: list[int]
                   ) -> tuple[float, float]:
    """The ball's radius as the level images show it (median over the images) and the median's
    standard error (NaN from one image).

    Its outline's width through the line map, which holds where the camera looks square at the
    beam. Seen obliquely the plane stretches the width (by 1 / cos 35 seen from 35 degrees to
    the side: POV-Ray's oblique_wide_colour with its board on the beam, 22.5 mm for 19.0, and
    the detector's radius prior then refused every ball), so with the plane's pose known (a
    pattern on the beam, ``--plane``) the radius from each ball's apparent size and its distance
    from the camera, as :func:`calibration.rig_pose.ball_radius_from_images` does, is taken
    where the two differ by more than ``POSE_RADIUS_MIN_CHANGE``."""
    rig = Rig(camera=camera, plane=res.plane, beam=beam)
    rho = []
    for i in level:
        d = dets[i]
        XY = image_to_plane(rig, np.array([[d.x_px - d.radius_px, d.y_px], [d.x_px + d.radius_px, d.y_px]]))
        rho.append(0.5 * float(np.hypot(*(XY[1] - XY[0]))))
    if res.plane.has_pose:
        posed = _radius_from_pose(res.plane, camera, [dets[i] for i in level])
        if len(posed) == len(rho) and abs(np.median(posed) / np.median(rho) - 1.0) > POSE_RADIUS_MIN_CHANGE:
            rho = posed
    sr = float(np.std(rho) / math.sqrt(len(rho))) if len(rho) > 1 else math.nan
    return float(np.median(rho)), sr


#: the radius from the pose replaces the outline's width through the plane where the two differ
#: by more than this (:func:`_seen_radius_m`): within it the width's bias from the view's
#: obliquity (1 / cos of the angle to the plane's normal: 1.5 % at 10 degrees) is below the
#: images' own scatter, and taken everywhere it moved two of the POV-Ray rigs' calibrations
#: with the board (green_clutter 0.26 -> 0.62 mm, steel_rods taking its pivot block once;
#: green_clutter_colour 1.10 -> 0.62 the other way: bench_pov.py --mode plane, a scratch run
#: with the threshold at 0, fourteenth session)
POSE_RADIUS_MIN_CHANGE = 0.05


def _radius_from_pose(plane, camera: CameraModel, dets: list) -> list[float]:
    """Each ball's radius (m) from its apparent radius and its distance from the camera, its
    centre on the plane of the ball's centre (z = 0 of the plane's pose)."""
    R, _ = cv2.Rodrigues(np.asarray(plane.rvec_cam_rig, np.float64))
    centre = -R.T @ np.asarray(plane.t_cam_rig_m, np.float64)
    out = []
    for d in dets:
        u = camera.undistort_px(np.array([[d.x_px, d.y_px]]))[0]
        ray = R.T @ np.array([(u[0] - camera.cx_px) / camera.fx_px, (u[1] - camera.cy_px) / camera.fy_px, 1.0])
        if abs(ray[2]) < 1e-12:
            continue
        distance = abs(centre[2] / ray[2]) * float(np.linalg.norm(ray))
        out.append(sphere_radius_m(camera, d.x_px, d.y_px, d.radius_px, distance))
    return out


def _level_geometry(res: TeachInResult, camera: CameraModel, beam: BeamGeometry, dets: list, level: list[int],
                    typed: frozenset) -> list[MeasuredValue]:
    """What the level images tell and what is assumed: the ball's radius from its apparent size
    through the line map; the pivot and the height as typed or default."""
    r, sr = _seen_radius_m(res, camera, beam, dets, level)
    out = [measured_or_typed("ball_radius_m", r, sr, beam, typed, 0.0)]
    for key, effect in (("pivot_from_left_m", 0.1 * 0.1 / 2), ("ball_centre_height_m", 0.1)):
        how = "typed" if key in typed else "assumed"
        out.append(MeasuredValue(key, float(getattr(beam, key)), math.nan, how, math.nan,
                                 "not measured: give teach-in images with the beam tilted (and --camera) to "
                                 "measure it" + ("" if key in typed else "; the default is the BW500's")))
    return out


def _poorly_measured(key: str, value_m: float, sigma_m: float, beam: BeamGeometry) -> str | None:
    """Why a fitted pivot or height is held at its assumption (the report's note), or None.

    A value the tilted images measure worse than its assumption would be known (sigma over 5%
    of the length, at least 10 mm, for the pivot; over 10 mm for the height), or outside the
    rig's physical range, is not taken."""
    if key == "pivot_from_left_m":
        max_sigma, lo, hi, option = max(0.01, 0.05 * beam.length_m), 0.0, beam.length_m, "--pivot"
        where = "with the ball near the ends"
    else:
        max_sigma, lo, hi, option = 0.010, 0.0, 0.5, "--ball-height"
        # (at the ends alone the height trades off with the camera's tilt: docs/CALIBRATION.md)
        where = "one each way, with the ball near the middle as well as at the ends"
    if math.isfinite(value_m) and lo <= value_m <= hi and sigma_m <= max_sigma:
        return None
    return (f"the tilted images did not measure it ({value_m * 1e3:.1f} +/- {sigma_m * 1e3:.1f} mm; needs sigma "
            f"<= {max_sigma * 1e3:.0f} mm within {lo * 1e3:.0f}..{hi * 1e3:.0f} mm): assumed "
            f"{getattr(beam, key) * 1e3:.1f} mm; type it ({option}) or add images tilted further, {where}")


def _fit_on_plane(points, dets, greys, angles, level, tilted, axis, camera, beam, settings, res0, typed,
                  ball_plane, face_plane, plane_rms_px, projective):
    """With the plane from the pattern (``--plane``): the pivot and the height from the tilted
    images (:func:`fit_pivot_height_on_plane`), the level line fitted again with them, the
    angles measured again on the new rig; returns (result, beam, notes, geometry)."""
    fit_p, fit_h = "pivot_from_left_m" not in typed, "ball_centre_height_m" not in typed
    notes = []
    tilted = list(tilted)
    while True:
        res, b, p, h, sp, sh, r = _pivot_height_on_plane(points, dets, greys, angles, level, tilted, axis, camera,
                                                         beam, settings, res0, fit_p, fit_h, ball_plane,
                                                         face_plane, plane_rms_px, projective)
        k = _sweep_outlier(points, tilted, r)
        if k is None:
            break
        notes.append(f"sweep image {Path(points[tilted[k]].label).name}: its ball "
                     f"{1e3 * float(np.hypot(*r[k])):.1f} mm off the rigid beam the other tilted images fit "
                     "(its angle measured on another edge?): not used")
        del tilted[k]
    geometry = [g for g in _level_geometry(res, camera, b, dets, level, typed) if g.key == "ball_radius_m"]
    for key, fitted, v, sg, effect in (("pivot_from_left_m", fit_p, p, sp, sp * (1 - math.cos(0.1))),
                                       ("ball_centre_height_m", fit_h, h, sh, sh * math.sin(0.1))):
        why = _poorly_measured(key, v, sg, beam) if fitted else None
        if why is not None:
            geometry.append(MeasuredValue(key, float(getattr(beam, key)), math.nan, "assumed", math.nan, why))
        else:
            geometry.append(measured_or_typed(key, v, sg, beam, typed, effect))
    b = replace(beam, **{g.key: g.value for g in geometry})
    if (b.pivot_from_left_m, b.ball_centre_height_m) != (p, h):
        res = fit_teach_in([points[i] for i in level] + axis, camera, b, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=res0.up_sign)
    rms = float(np.sqrt(np.mean(r ** 2))) if r.size else math.nan
    notes.append(f"the pivot and the ball centre's height from {len(tilted)} tilted image(s) with the pattern's "
                 f"plane held: RMS {rms * 1e3:.3f} mm off the rigid beam")
    res = replace(res, model=f"{res.model}; pivot and ball-centre height from {len(tilted)} tilted images")
    return res, b, notes, geometry


def _sweep_outlier(points, tilted: list[int], resid_m: np.ndarray) -> int | None:
    """The index (into ``tilted``) of a sweep image whose ball is far off the rigid beam the
    others fit, or None: its residual over ``SWEEP_OUTLIER_M`` and ``SWEEP_OUTLIER_RATIO`` times
    the tilted images' median (a sweep image's position is fitted, so a wrong angle, one
    measured on another edge, shows only as its ball off the beam), three tilted images left."""
    if len(tilted) < 4 or resid_m.shape[0] != len(tilted):
        return None
    norm = np.hypot(resid_m[:, 0], resid_m[:, 1])
    sweep = [k for k, i in enumerate(tilted) if not math.isfinite(points[i].position_m)]
    if not sweep:
        return None
    k = max(sweep, key=lambda q: norm[q])
    if norm[k] > SWEEP_OUTLIER_M and norm[k] > SWEEP_OUTLIER_RATIO * float(np.median(norm)):
        return k
    return None


def _pivot_height_on_plane(points, dets, greys, angles, level, tilted, axis, camera, beam, settings, res0,
                           fit_p: bool, fit_h: bool, ball_plane, face_plane, plane_rms_px, projective):
    """:func:`fit_pivot_height_on_plane` with the angles re-measured on the fitted rig, three
    rounds: (result, beam, pivot, height, their sigmas, residuals (N, 2))."""
    b, res = beam, res0
    ang = {i: angles[i][0] for i in tilted}
    for _ in range(3):
        rig = build_rig(res, camera, b, detection=settings)
        c = np.array([ball_centre_to_plane(rig, np.array([[dets[i].x_px, dets[i].y_px]]), dets[i].radius_px)[0]
                      for i in tilted])
        # a pixel at the ball, in metres: the ball's radius over its apparent one
        m_per_px = np.array([b.ball_radius_m / max(dets[i].radius_px, 1.0) for i in tilted])
        sig_a = np.array([max(ANGLE_SIGMA_RAD, angles[i][1] if math.isfinite(angles[i][1]) else 0.0)
                          for i in tilted])
        p, h, sp, sh, r = fit_pivot_height_on_plane(c, np.array([ang[i] for i in tilted]),
                                                    np.array([points[i].position_m for i in tilted]), b,
                                                    fit_p, fit_h, centre_sigma_m=CENTRE_SIGMA_PX * m_per_px,
                                                    angle_sigma_rad=sig_a)
        b = replace(b, pivot_from_left_m=p, ball_centre_height_m=h)
        res = fit_teach_in([points[i] for i in level] + axis, camera, b, ball_plane, face_plane, plane_rms_px,
                           projective, up_sign=res0.up_sign)
        rig = build_rig(res, camera, b, detection=settings)
        for i, (a, _) in zip(tilted, _angles([greys[i] for i in tilted], rig, [dets[i] for i in tilted],
                                             [ang[i] for i in tilted])):
            if math.isfinite(a):
                ang[i] = a
    return res, b, p, h, sp, sh, r


def _tilt_note(fit, camera, beam) -> str:
    """The report's line on where the fitted pose puts the camera: its distance from the pivot
    axis, how far above or below the beam's level and to the side it looks from, how well the
    images measured the plane's tilt about the beam's axis (calibration.rig_pose) and what a tilt
    of that sigma does to positions (``rig_pose.tilt_position_error_m``: at the beam's ends, at
    +/-0.1 rad)."""
    R = cv2.Rodrigues(np.asarray(fit.rvec_cam_rig, float))[0]
    C = -R.T @ np.asarray(fit.t_cam_rig_m, float)          # the camera centre in the rig frame
    # (behind the plane, Z < 0: the rig seen from behind, teach_in.image_up_sign)
    elev = math.degrees(math.atan2(C[1], abs(C[2])))
    side = math.degrees(math.atan2(C[0], abs(C[2])))
    s = math.degrees(fit.sigma_tilt_rad)
    how = ("measured" if fit.sigma_tilt_rad < 0.5 * PITCH_PRIOR_SIGMA_RAD
           else "hardly measured: the prior's sigma; tilted images with the ball at the beam's ends (against "
                "the end stop) or a pattern flat on the beam's face (--plane) measure it")
    e = tilt_position_error_m(camera, fit.rvec_cam_rig, fit.t_cam_rig_m, beam, fit.sigma_tilt_rad)
    effect = (f"; a tilt of that sigma moves positions at the beam's ends by up to {e * 1e3:.2f} mm at "
              "+/-0.1 rad" if math.isfinite(e) else "")
    return (f"camera {float(np.linalg.norm(C)):.2f} m from the pivot axis{', behind the beam' if C[2] < 0 else ''}, "
            f"{abs(elev):.1f} deg "
            f"{'above' if elev >= 0 else 'below'} the beam's level (+/- {s:.1f} deg, {how}), "
            f"{abs(side):.1f} deg to its {'right' if side >= 0 else 'left'}"
            f"{' (as the beam sees it: towards its right end)' if C[2] < 0 and abs(side) >= 0.05 else ''}{effect}")


def _fit_pose(points, dets, greys, angles, level, tilted, camera, beam, settings, res0, typed):
    """The pose fit with the tilted images, the angles re-measured with the fitted rig."""
    use = sorted(level + tilted)
    ang = {i: (0.0 if i in level else angles[i][0]) for i in use}
    notes: list[str] = []
    plane = res0.plane
    fit_p, fit_h = "pivot_from_left_m" not in typed, "ball_centre_height_m" not in typed
    held: dict[str, str] = {}
    for attempt in range(2):
        b, plane = beam, res0.plane
        for _ in range(3):
            pts = [PosePoint(points[i].position_m, dets[i].x_px, dets[i].y_px, ang[i], dets[i].radius_px,
                             points[i].label) for i in use]
            fit = fit_rig_pose(pts, camera, b, plane, fit_pivot=fit_p, fit_height=fit_h,
                               angle_sigma_rad=ANGLE_SIGMA_RAD, centre_sigma_px=CENTRE_SIGMA_PX)
            b = replace(b, pivot_from_left_m=fit.pivot_from_left_m, ball_centre_height_m=fit.ball_centre_height_m)
            plane = fit.plane(camera)
            rig = Rig(camera=camera, plane=plane, beam=b, detection=settings)
            new = _angles([greys[i] for i in use], rig, [dets[i] for i in use], [ang[i] for i in use])
            for i, (a, _) in zip(use, new):
                if i in tilted and math.isfinite(a):
                    ang[i] = a
            # a sweep image (its ball's position unknown) whose angle, re-measured with the
            # fitted rig, is under the tilt a position fit needs: left out (else the fit refuses)
            flat = [i for i in use if i in tilted and not math.isfinite(points[i].position_m)
                    and abs(ang[i]) < MIN_TILT_RAD]
            if flat:
                use = [i for i in use if i not in flat]
                notes += [f"sweep image {Path(points[i].label).name}: the beam nearly level there with the fitted "
                          f"rig ({ang[i]:+.3f} rad): not used" for i in flat]
        if attempt:
            break
        # a value the tilted images measure worse than the assumption would be known (few or
        # barely tilted images, a far camera), or outside the rig's physical range, is not
        # taken: the assumed one is held and the fit redone with it
        for key, fitted, v, sg in (("pivot_from_left_m", fit_p, fit.pivot_from_left_m, fit.sigma_pivot_m),
                                   ("ball_centre_height_m", fit_h, fit.ball_centre_height_m, fit.sigma_height_m)):
            why = _poorly_measured(key, v, sg, beam) if fitted else None
            if why is not None:
                held[key] = why
        if not held:
            break
        fit_p = fit_p and "pivot_from_left_m" not in held
        fit_h = fit_h and "ball_centre_height_m" not in held
        ang = {i: (0.0 if i in level else angles[i][0]) for i in use}
    rho, srho = ball_radius_from_images(camera, fit, pts, b)
    geometry = [
        measured_or_typed("ball_radius_m", rho, srho, beam, typed, 0.0),
        measured_or_typed("pivot_from_left_m", fit.pivot_from_left_m, fit.sigma_pivot_m, beam, typed,
                          fit.sigma_pivot_m * (1 - math.cos(0.1))),
        measured_or_typed("ball_centre_height_m", fit.ball_centre_height_m, fit.sigma_height_m, beam, typed,
                          fit.sigma_height_m * math.sin(0.1)),
    ]
    geometry = [MeasuredValue(g.key, float(getattr(beam, g.key)), math.nan, "assumed", math.nan, held[g.key])
                if g.key in held else g for g in geometry]
    b = replace(b, **{g.key: g.value for g in geometry})
    rig = Rig(camera=camera, plane=plane, beam=b, detection=settings)
    resid = _pose_residuals(rig, [dets[i] for i in use], [ang[i] for i in use], [points[i].position_m for i in use])
    off = [float(image_to_plane(rig, np.array([[dets[i].x_px, dets[i].y_px]]))[0, 1] - b.ball_centre_height_m)
           if i in level else math.nan for i in use]
    loo = []
    for k, i in enumerate(use):
        rest = [j for j in use if j != i]
        if len([j for j in rest if j in level]) < 2 or not any(j in tilted for j in rest):
            loo.append(math.nan)
            continue
        pts_k = [q for q, j in zip(pts, use) if j != i]
        try:
            fk = fit_rig_pose(pts_k, camera, b, plane, fit_pivot=fit_p, fit_height=fit_h,
                              angle_sigma_rad=ANGLE_SIGMA_RAD, centre_sigma_px=CENTRE_SIGMA_PX)
        except CalibrationError:
            loo.append(math.nan)
            continue
        bk = replace(b, pivot_from_left_m=fk.pivot_from_left_m, ball_centre_height_m=fk.ball_centre_height_m)
        rk = Rig(camera=camera, plane=fk.plane(camera), beam=bk)
        loo.append(_pose_residuals(rk, [dets[i]], [ang[i]], [points[i].position_m])[0])
    tps = tuple(replace(points[i], label=f"{points[i].label} (tilted {ang[i]:+.3f} rad)" if i in tilted else points[i].label)
                for i in use)
    ends = beam_points_px(rig)
    warnings = [f"teach-in point {q.label}: residual {r * 1e3:+.1f} mm (misplaced ball, or a wrong position?)"
                for q, r in zip(tps, resid) if abs(r) > 0.002]
    warnings += [g.note for g in geometry if g.how == "typed" and "disagrees" in g.note]
    res = TeachInResult(
        plane=plane, model=f"camera pose, pivot and ball-centre height from {len(level)} level and "
        f"{len(tilted)} tilted teach-in images", points=tps, residual_m=tuple(map(float, resid)),
        off_line_m=tuple(map(float, off)), leave_one_out_m=tuple(map(float, loo)),
        pivot_px=tuple(map(float, ends[1])), left_end_px=tuple(map(float, ends[0])),
        right_end_px=tuple(map(float, ends[2])),
        assumptions=("the calibrated camera's intrinsics", "the beam straight and rigid, turning about a fixed axis",
                     "the beam's angle in each image from its edges (vision.beam_angle)"),
        warnings=tuple(warnings), notes=(f"pose fit: RMS {fit.rms_px:.3f} px over {len(use)} ball centres",
                                         _tilt_note(fit, camera, b)))
    return res, b, notes, geometry


def calibrate_beam(*, beam: BeamGeometry, ball_at: Sequence[tuple[float, str | Path]] = (),
                   ends_px: tuple | None = None, reference_image: str | Path | None = None,
                   camera_file: str | Path | None = None, plane_image: str | Path | None = None,
                   plane_offset_m: float = 0.0, pattern: PatternSpec | None = None, voltage: VoltageMap = VoltageMap(),
                   settings: DetectionSettings = DetectionSettings(), projective: bool | None = None,
                   embed_camera: bool = False, rig_dir: str | Path | None = None,
                   command: str | None = None, polarity: str = "auto", colour="auto",
                   typed: frozenset = frozenset({"pivot_from_left_m", "ball_centre_height_m", "ball_radius_m"}),
                   sweep: Sequence[str | Path] = ()) -> tuple[Rig, TeachInResult, list[str]]:
    """The whole rig calibration behind ``ballbeam calibrate beam``.

    Parameters
    ----------
    beam : BeamGeometry
    ball_at : (position_m, image path) pairs, the beam level
    ends_px : ((x, y), (x, y)), optional, the beam's ends at the axis' height
    reference_image : path, optional
        Gives the image size when no teach-in image and no camera file is given.
    camera_file : path, optional
        Calibrated lens (``ballbeam calibrate camera``); needed with ``plane_image``.
    plane_image, plane_offset_m, pattern : the pattern view on the beam's front face
    embed_camera : bool
        Copy the camera into the rig file instead of referencing ``camera_file``.
    rig_dir : path, optional
        Folder of the rig file to be written (the camera reference is made relative to it).
    polarity, colour
        The ball's appearance: "auto" (learned from the teach-in images) or told.
    typed : set of str
        Which of ``beam``'s pivot, ball-centre height and ball radius the user gave (held;
        compared with the measured values); the others are measured where the images allow and
        reported as assumed where they do not.

    Returns
    -------
    rig : Rig (with provenance and the report in it)
    result : TeachInResult
    notes : list of str

    Raises
    ------
    FileNotFoundError
        A named file does not exist.
    CalibrationError
        The inputs do not determine the rig.
    """
    if camera_file is not None:
        camera = load_camera(camera_file)
    else:
        first = ball_at[0][1] if ball_at else reference_image
        if first is None:
            raise CalibrationUsageError("without --camera, give a teach-in image or --reference to know the image size")
        h, w = read_grey(first).shape
        camera = nominal_camera(w, h)
    ball_plane = face_plane = None
    plane_rms = float("nan")
    notes: list[str] = []
    if plane_image is not None:
        if camera_file is None:
            raise CalibrationUsageError("--plane needs --camera (the plane pose needs the lens intrinsics)")
        if pattern is None:
            raise CalibrationUsageError("--plane needs the pattern (--pattern, --size, --spacing)")
        img = read_grey(plane_image)
        if img.shape != (camera.height_px, camera.width_px):
            raise CalibrationUsageError(f"plane image {plane_image}: {img.shape[1]}x{img.shape[0]} px, but the camera "
                                   f"file is for {camera.width_px}x{camera.height_px}")
        pose = pattern_pose(camera, detect_pattern(img, pattern))
        ball_plane = ball_plane_from_pattern(pose, plane_offset_m)
        face_plane = pattern_plane(pose)
        plane_rms = pose.rms_px
        dist = float(np.linalg.norm(pose.t_cam_pattern_m))
        notes.append(f"plane pattern found ({pose.n_points} points, RMS {pose.rms_px:.3f} px), "
                     f"{dist:.3f} m from the camera")
    if ball_at:
        for _, p in ball_at:
            if not Path(p).is_file():
                raise FileNotFoundError(f"teach-in image {p} "
                                        + ("is not a file" if Path(p).exists() else "does not exist"))
        source = "the camera file" if camera_file is not None else f"the first teach-in image {ball_at[0][1]}"
        for _, p in ball_at:
            shape = read_grey(p).shape
            if shape != (camera.height_px, camera.width_px):
                raise CalibrationUsageError(f"teach-in image {p}: {shape[1]}x{shape[0]} px, but {source} is "
                                       f"{camera.width_px}x{camera.height_px}")
    res, settings, more, beam, geometry = teach_in_from_images(
        ball_at, camera, beam, ends_px=ends_px, ball_plane=ball_plane, face_plane=face_plane,
        plane_rms_px=plane_rms, settings=settings, projective=projective, polarity=polarity, colour=colour,
        camera_calibrated=camera_file is not None, typed=typed, sweep=sweep)
    notes += more
    cam_ref = ""
    if camera_file is not None and not embed_camera:
        cp = Path(camera_file).resolve()
        try:
            cam_ref = str(cp.relative_to(Path(rig_dir or ".").resolve()))
        except ValueError:
            cam_ref = str(cp)
    prov = make_provenance(command)
    res = replace(res, geometry=tuple(geometry))
    prov["report"] = teach_in_report_dict(res)
    prov["report"]["notes"] = list(notes)
    rig = build_rig(res, camera, beam, voltage, settings, cam_ref, prov)
    return rig, res, notes
