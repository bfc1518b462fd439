"""Rig teach-in: where the beam is in the image, from points at known positions along it.

Inputs are pixel points with known positions from the beam's left end, the beam level:

* ``on="ball"``: the ball's centre (resting on the beam, ``ball_centre_height_m`` above the axis);
* ``on="axis"``: a point of the beam at the height of the pivot axis (e.g. its end points).

Two models, depending on what is known:

* **plane pose known** (pattern held on the beam's front face, ``plane_pose``): points are
  intersected with the ball-centre plane and a rigid beam line (direction, pivot) is fitted in
  metres; the result is the exact rig pose and its :class:`PlaneMap`. Two points suffice; their
  residuals then check the plane's scale.
* **no pose**: a map along the image line of the ball. Two points give a similarity
  (isotropic scale assumed: a metre across the beam is as many pixels as a metre along it);
  three or more give a 1-D projective map along the beam (perspective of a camera yawed
  relative to the beam), extended across it with the local scale at the pivot. Camera pitch
  about the beam's axis cannot be seen from points on one line and is assumed zero.

The fitting functions take pixel centres (pure, testable); ``ballbeam.calibrate_rig``
finds the ball in image files and calls them.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import cv2
import numpy as np

from calibration.beam_map import beam_points_px, image_to_plane
from calibration.camera_model import CameraModel
from calibration.plane_pose import ScenePlane, intersect
from calibration.rig import BeamGeometry, DetectionSettings, PlaneMap, Rig, VoltageMap
from calibration.validate import CalibrationError


@dataclass(frozen=True)
class TeachPoint:
    """A pixel whose position along the beam is known (beam level).

    Attributes
    ----------
    position_m : float
        Distance from the beam's left end, metres.
    x_px, y_px : float
        Distorted pixel coordinates.
    on : str
        ``"ball"`` (ball centre) or ``"axis"`` (a beam point at the pivot axis' height).
    label : str
        Where it came from (image file, ``--left``), for the report.
    """

    position_m: float
    x_px: float
    y_px: float
    on: str = "ball"
    label: str = ""


@dataclass(frozen=True)
class TeachInResult:
    """The fitted plane map and the evidence for it.

    ``residual_m``: mapped position minus known position, along the beam (metres);
    ``off_line_m``: mapped height minus expected height (ball: ball_centre_height_m, axis: 0);
    ``leave_one_out_m``: along-beam error of each point predicted by a fit without it (NaN when
    the others do not determine the model); ``up_sign``: which side of the beam's line was taken
    as up (:func:`image_up_sign`).
    """

    plane: PlaneMap
    model: str
    points: tuple[TeachPoint, ...]
    residual_m: tuple[float, ...]
    off_line_m: tuple[float, ...]
    leave_one_out_m: tuple[float, ...]
    pivot_px: tuple[float, float]
    left_end_px: tuple[float, float]
    right_end_px: tuple[float, float]
    assumptions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    plane_rms_px: float = float("nan")
    scale_error: float = float("nan")
    notes: tuple[str, ...] = ()
    geometry: tuple = ()     # calibration.rig_pose.MeasuredValue: what was measured, typed, assumed
    up_sign: int = 1

    @property
    def rms_residual_m(self) -> float:
        """RMS of ``residual_m`` over the teach-in points with a known position, metres."""
        r = np.asarray(self.residual_m, np.float64)
        r = r[np.isfinite(r)]
        return float(np.sqrt(np.mean(np.square(r)))) if len(r) else float("nan")


def _heights(points: Sequence[TeachPoint], beam: BeamGeometry) -> np.ndarray:
    for p in points:
        if p.on not in ("ball", "axis"):
            raise CalibrationError(f"teach-in point {p.label!r}: on={p.on!r}, expected 'ball' or 'axis'")
    return np.array([beam.ball_centre_height_m if p.on == "ball" else 0.0 for p in points])


def _check_positions(points: Sequence[TeachPoint], beam: BeamGeometry) -> np.ndarray:
    pos = np.array([p.position_m for p in points], np.float64)
    if len(points) < 2 or np.ptp(pos) < 0.05 * beam.length_m:
        raise CalibrationError(
            f"teach-in needs at least 2 points at positions at least {0.05 * beam.length_m:.3f} m apart; "
            f"got positions {pos.tolist()}")
    for p in points:
        if not -0.1 * beam.length_m <= p.position_m <= 1.1 * beam.length_m:
            raise CalibrationError(f"teach-in point {p.label!r}: position {p.position_m} m is off the "
                                   f"{beam.length_m} m beam")
    return pos


# --- plane pose known ------------------------------------------------------------------------
def _fit_in_plane(q: np.ndarray, pos: np.ndarray, hgt: np.ndarray, pivot: float):
    """Least squares q_i = O + (p_i - pivot) w + h_i J w; returns O, unit u, |w|."""
    n = len(q)
    A = np.zeros((2 * n, 4))
    b = q.reshape(-1)
    s = pos - pivot
    A[0::2, 0] = 1
    A[1::2, 1] = 1
    A[0::2, 2], A[0::2, 3] = s, -hgt      # x: O_x + s w_x - h w_y
    A[1::2, 2], A[1::2, 3] = hgt, s       # y: O_y + h w_x + s w_y
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    w = sol[2:]
    scale = float(np.hypot(*w))
    u = w / scale
    J_u = np.array([-u[1], u[0]])
    O = np.mean(q - s[:, None] * u - hgt[:, None] * J_u, axis=0)
    return O, u, scale


def _plane_map_from_line(camera: CameraModel, plane: ScenePlane, O: np.ndarray, u: np.ndarray,
                         up_sign: int = 1) -> PlaneMap:
    X = u[0] * np.asarray(plane.e1_cam) + u[1] * np.asarray(plane.e2_cam)
    Y = up_sign * np.cross(np.asarray(plane.normal_cam), X)
    # right-handed: Z towards the camera, or away from it for a rig seen from behind (up_sign -1)
    R = np.column_stack([X, Y, np.cross(X, Y)])
    t = plane.from_plane_coords(O[None, :])[0]
    rvec, _ = cv2.Rodrigues(R)
    return PlaneMap.from_pose(camera, rvec.ravel(), t, source="plane-pose+teach-in")


def _points_in_plane(camera: CameraModel, ball_plane: ScenePlane, face_plane: ScenePlane | None,
                     points: Sequence[TeachPoint]) -> np.ndarray:
    xy = np.array([[p.x_px, p.y_px] for p in points], np.float64)
    q = np.zeros((len(points), 2))
    for k, p in enumerate(points):
        # beam points are seen on its front face; the ball's centre lies in the ball plane
        pl = face_plane if (p.on == "axis" and face_plane is not None) else ball_plane
        P = intersect(camera, pl, xy[k:k + 1])
        q[k] = ball_plane.to_plane_coords(P)[0]   # orthogonal projection onto the ball plane
    return q


def _plane_variant(ball_plane: ScenePlane, face_offset_m: float | None, pivot_cam_m: np.ndarray,
                   axis_cam: np.ndarray, yaw_rad: float, k: float):
    """The ball plane turned by ``yaw_rad`` about ``axis_cam`` through ``pivot_cam_m`` (a point of
    the plane), then ``k`` times as far from the camera; the face plane ``face_offset_m`` before it."""
    R, _ = cv2.Rodrigues(np.asarray(axis_cam, np.float64).reshape(3) * yaw_rad)
    bp = ScenePlane(tuple(map(float, k * np.asarray(pivot_cam_m))),
                    tuple(map(float, R @ np.asarray(ball_plane.normal_cam))),
                    tuple(map(float, R @ np.asarray(ball_plane.e1_cam))),
                    tuple(map(float, R @ np.asarray(ball_plane.e2_cam))))
    fp = None if face_offset_m is None else bp.shifted(-face_offset_m)
    return bp, fp


def _line_residuals(q: np.ndarray, pos: np.ndarray, hgt: np.ndarray, pivot: float):
    """Rigid (unit-scale) beam line through in-plane points; (N, 2) residuals, metres."""
    O, u, scale = _fit_in_plane(q, pos, hgt, pivot)
    J_u = np.array([-u[1], u[0]])
    model = O + (pos - pivot)[:, None] * u + hgt[:, None] * J_u
    return O, u, scale, q - model


def _fit_plane_and_line(camera, points, pos, hgt, beam, ball_plane, face_plane, fit_distance, refine_yaw,
                        max_distance_change):
    """Beam line in the plane, with the plane's distance (and yaw) adjusted to the teach-in.

    Returns (ball plane, O, u, scale before adjustment, notes).
    """
    face_offset = None if face_plane is None else float(
        np.asarray(ball_plane.normal_cam) @ (np.asarray(face_plane.origin_cam_m) - np.asarray(ball_plane.origin_cam_m)))
    q = _points_in_plane(camera, ball_plane, face_plane, points)
    O, u, scale = _fit_in_plane(q, pos, hgt, beam.pivot_from_left_m)
    notes: list[str] = []
    if not fit_distance or abs(1 / scale - 1) > max_distance_change:
        return ball_plane, O, u, scale, notes
    P0 = ball_plane.from_plane_coords(O[None, :])[0]
    X = u[0] * np.asarray(ball_plane.e1_cam) + u[1] * np.asarray(ball_plane.e2_cam)
    axis = np.cross(np.asarray(ball_plane.normal_cam), X)      # in the plane, across the beam

    def planes(yaw, k):
        return _plane_variant(ball_plane, face_offset, P0, axis, yaw, k)

    def resid(params):
        bp, fp = planes(params[0], params[1])
        return _line_residuals(_points_in_plane(camera, bp, fp, points), pos, hgt, beam.pivot_from_left_m)[3].ravel()

    yaw, k = 0.0, 1.0 / scale
    if refine_yaw:
        from scipy.optimize import least_squares

        lim = np.deg2rad(5.0)
        sol = least_squares(resid, x0=[0.0, 1.0 / scale], bounds=([-lim, 1 - max_distance_change],
                                                                   [lim, 1 + max_distance_change]),
                            x_scale=[1e-3, 1e-3], xtol=1e-12, ftol=1e-12)
        yaw, k = float(sol.x[0]), float(sol.x[1])
    bp, fp = planes(yaw, k)
    O, u, _ = _fit_in_plane(_points_in_plane(camera, bp, fp, points), pos, hgt, beam.pivot_from_left_m)
    dist = abs(float(np.asarray(ball_plane.origin_cam_m) @ np.asarray(ball_plane.normal_cam)))
    notes.append(f"plane distance corrected by {(k - 1) * dist * 1e3:+.2f} mm from the teach-in distances")
    if refine_yaw:
        notes.append(f"plane turned by {np.degrees(yaw):+.3f} deg about the axis across the beam "
                     "(from the teach-in; the tilt about the beam's axis stays the pattern's)")
    return bp, O, u, scale, notes


def fit_with_plane(points: Sequence[TeachPoint], camera: CameraModel, beam: BeamGeometry,
                   ball_plane: ScenePlane, face_plane: ScenePlane | None = None,
                   plane_rms_px: float = float("nan"), fit_distance: bool = True,
                   refine_yaw: bool | None = None, max_distance_change: float = 0.02,
                   up_sign: int | None = None) -> TeachInResult:
    """Teach-in within a known ball-centre plane: rigid beam line, exact plane map.

    Parameters
    ----------
    points : TeachPoint sequence (>= 2 distinct positions)
    camera : CameraModel (calibrated)
    beam : BeamGeometry (pivot, ball-centre height)
    ball_plane : ScenePlane
        The plane of the ball's centre (``plane_pose.ball_plane_from_pattern``).
    face_plane : ScenePlane, optional
        The beam's front face (the pattern plane); ``"axis"`` points are intersected with it,
        then projected onto the ball plane.
    fit_distance : bool
        Correct the plane's distance from the camera so that the teach-in points are as far
        apart as their positions say. A single pattern view fixes the plane's orientation well
        but its distance only to ~0.1 % (which is 0.5 mm at the ends of a 1 m beam); known
        distances along the beam fix it better.
    refine_yaw : bool, optional
        Also turn the plane about the in-plane axis across the beam to fit the teach-in
        (default: with 3 or more distinct positions). The points along the beam see that
        rotation (as perspective along the beam) better than a small pattern does (a 0.1 deg
        error of a 20 cm plate is 0.3 mm at the beam's ends); the rotation about the beam's
        own axis, which they cannot see, stays the pattern's.
    max_distance_change : float
        Larger relative distance corrections are refused (warning, no correction): something
        else is wrong (offset, spacing, camera file).
    up_sign : {1, -1}, optional
        Which side of the beam's line is up (:func:`image_up_sign`): 1, the plane's normal
        (towards the camera) times the beam's direction; -1 the other (a rig seen from behind).
        Default: the side that is up in the image.
    """
    pos = _check_positions(points, beam)
    hgt = _heights(points, beam)
    n_distinct = len(np.unique(np.round(pos, 6)))
    if refine_yaw is None:
        refine_yaw = n_distinct >= 3

    def fit(idx):
        sub = [points[i] for i in idx]
        ok_yaw = refine_yaw and len(np.unique(np.round(pos[idx], 6))) >= 3
        # (the heights along the plane's rotated normal, J u: against it when up is -J u)
        return _fit_plane_and_line(camera, sub, pos[idx], up_sign * hgt[idx], beam, ball_plane, face_plane,
                                   fit_distance, ok_yaw, max_distance_change)

    everything = list(range(len(points)))
    if up_sign is None:
        up_sign = 1
        _, _, u, _, _ = fit(everything)
        X = u[0] * np.asarray(ball_plane.e1_cam) + u[1] * np.asarray(ball_plane.e2_cam)
        up_sign = image_up_sign(np.cross(np.asarray(ball_plane.normal_cam), X)[1])
    bp, O, u, scale, notes = fit(everything)
    warnings = []
    if bp is ball_plane and abs(scale - 1) > 0.005:
        warnings.append(f"the teach-in points are {scale:.4f} times as far apart in the plane as their "
                        "positions say: check --plane-offset, the pattern --spacing and the camera file")
    pm = _plane_map_from_line(camera, bp, O, u, up_sign)
    loo = []
    for i in everything:
        rest = [k for k in everything if k != i]
        if len(points) < 3 or np.ptp(pos[rest]) < 0.05 * beam.length_m:
            loo.append(float("nan"))
            continue
        bpi, Oi, ui, _, _ = fit(rest)
        r, _ = _residuals(camera, _plane_map_from_line(camera, bpi, Oi, ui, up_sign), beam, [points[i]], hgt[[i]])
        loo.append(float(r[0]))
    assumptions = ["beam level in the teach-in images",
                   "pattern flat on the beam's front face, the ball-centre plane parallel to it at --plane-offset"]
    if fit_distance:
        assumptions.append("the plane's distance is scaled to the teach-in distances")
    if refine_yaw:
        assumptions.append("the plane's rotation across the beam is refined from the teach-in points")
    res = _result(camera, pm, beam, points, hgt, "plane pose + rigid beam line", assumptions,
                  warnings, loo, plane_rms_px, scale)
    return replace(res, notes=tuple(notes), up_sign=up_sign)


# --- no pose: a map along the image line -----------------------------------------------------
def _tls_line(xy: np.ndarray, pos: np.ndarray):
    c0 = xy.mean(axis=0)
    _, _, vt = np.linalg.svd(xy - c0)
    e = vt[0]
    d = (xy - c0) @ e
    if np.dot(d - d.mean(), pos - pos.mean()) < 0:   # e points towards increasing position
        e = -e
    return c0, e


def _fit_1d(u: np.ndarray, pos: np.ndarray, projective: bool):
    """pos = (a u + b) / (c u + 1); c = 0 when not projective."""
    if projective:
        A = np.column_stack([u, np.ones_like(u), -u * pos])
        a, b, c = np.linalg.lstsq(A, pos, rcond=None)[0]
    else:
        a, b = np.linalg.lstsq(np.column_stack([u, np.ones_like(u)]), pos, rcond=None)[0]
        c = 0.0
    return float(a), float(b), float(c)


def _line_map(und: np.ndarray, pos: np.ndarray, hgt: np.ndarray, beam: BeamGeometry, projective: bool,
              up_sign: int | None = None):
    """Fit the image line and the 1-D map; returns the homography (undistorted px -> rig XY), the
    line's direction (towards increasing positions) and the up side taken (``up_sign``: 1, the
    direction turned by -90 deg in the image, up for a beam running left to right; -1 the
    other; None: :func:`image_up_sign`)."""
    shifted = und.copy()
    if up_sign is None:
        _, e = _tls_line(und, pos)
        up_sign = image_up_sign(-e[0])
    for _ in range(4):    # axis points are moved up onto the ball's line with the current scale
        c0, e = _tls_line(shifted, pos)
        n_up = up_sign * np.array([e[1], -e[0]])
        u = (shifted - c0) @ e
        a, b, c = _fit_1d(u, pos, projective)
        if not a - b * c > 0:       # positions not increasing along the line: refused below
            break
        px_per_m = (c * u + 1) ** 2 / (a - b * c)
        new = und + ((beam.ball_centre_height_m - hgt) * px_per_m)[:, None] * n_up[None, :]
        converged = np.allclose(new, shifted, atol=1e-6)
        shifted = new
        if converged or np.all(hgt == beam.ball_centre_height_m):
            break
    pv, h = beam.pivot_from_left_m, beam.ball_centre_height_m
    if a - pv * c == 0 or a - b * c <= 0:
        raise CalibrationError("teach-in: the positions do not increase along the beam's image")
    u_p = (pv - b) / (a - pv * c)
    k = (a - b * c) / (c * u_p + 1)
    H_uv = np.array([[a - pv * c, 0.0, b - pv], [h * c, k, h], [c, 0.0, 1.0]])
    T = np.array([[e[0], e[1], -c0 @ e], [n_up[0], n_up[1], -c0 @ n_up], [0.0, 0.0, 1.0]])
    H = H_uv @ T
    return H / H[2, 2], e, up_sign


def fit_without_plane(points: Sequence[TeachPoint], camera: CameraModel, beam: BeamGeometry,
                      projective: bool | None = None, up_sign: int | None = None) -> TeachInResult:
    """Teach-in without a plane pose: similarity (2 points) or 1-D projective map (>= 3).

    Parameters
    ----------
    points : TeachPoint sequence
    camera : CameraModel
        Used to undistort; a nominal camera without distortion when the lens is not calibrated.
    projective : bool, optional
        Default: True with 3 or more distinct positions.
    up_sign : {1, -1}, optional
        Which side of the ball's line is up (:func:`_line_map`); default the side up in the image.
    """
    pos = _check_positions(points, beam)
    hgt = _heights(points, beam)
    n_distinct = len(np.unique(np.round(pos, 6)))
    if projective is None:
        projective = n_distinct >= 3
    if projective and n_distinct < 3:
        raise CalibrationError("a projective map along the beam needs 3 distinct positions")
    und = camera.undistort_px(np.array([[p.x_px, p.y_px] for p in points], np.float64))

    H, e, up_sign = _line_map(und, pos, hgt, beam, projective, up_sign)
    pm = PlaneMap(tuple(tuple(float(v) for v in row) for row in H),
                  source="teach-in projective" if projective else "teach-in similarity")
    need = 4 if projective else 3
    loo = []
    for i in range(len(points)):
        rest = [k for k in range(len(points)) if k != i]
        if len(points) < need or len(np.unique(np.round(pos[rest], 6))) < need - 1:
            loo.append(float("nan"))
            continue
        Hi, _, _ = _line_map(und[rest], pos[rest], hgt[rest], beam, projective, up_sign)
        pmi = PlaneMap(tuple(tuple(float(v) for v in row) for row in Hi))
        r, _ = _residuals(camera, pmi, beam, [points[i]], hgt[[i]])
        loo.append(float(r[0]))
    if projective:
        model = f"1-D projective map along the beam ({len(points)} points)"
        assumptions = ("beam level in the teach-in images",
                       "no camera pitch about the beam's axis (not observable from one line)",
                       "scale across the beam equals the scale along it at the pivot")
    else:
        model = f"similarity along the beam ({len(points)} points)"
        assumptions = ("beam level in the teach-in images",
                       "isotropic scale: a metre across the beam is as many pixels as along it",
                       "camera square to the beam (no perspective along it)")
    warnings = []
    if len(points) == (3 if projective else 2):
        warnings.append("no redundant teach-in points: the residuals are zero by construction; "
                        "add a point to check the fit")
    if e[0] < 0 and up_sign == 1:
        warnings.append("positions increase towards the left of the image and the ball's side of the beam "
                        "is down there: is the camera upside down, or are --left and --right swapped?")
    return replace(_result(camera, pm, beam, points, hgt, model, assumptions, warnings, loo), up_sign=up_sign)


# --- common ----------------------------------------------------------------------------------
def _residuals(camera: CameraModel, pm: PlaneMap, beam: BeamGeometry, points, hgt):
    rig = Rig(camera=camera, plane=pm, beam=beam)
    XY = image_to_plane(rig, np.array([[p.x_px, p.y_px] for p in points], np.float64))
    pos = np.array([p.position_m for p in points])
    return XY[:, 0] + beam.pivot_from_left_m - pos, XY[:, 1] - np.asarray(hgt)


def _result(camera, pm, beam, points, hgt, model, assumptions, warnings, loo,
            plane_rms_px=float("nan"), scale=float("nan")) -> TeachInResult:
    along, off = _residuals(camera, pm, beam, points, hgt)
    ends = beam_points_px(Rig(camera=camera, plane=pm, beam=beam))   # left end, pivot, right end
    warnings = list(warnings)
    for p, r in zip(points, along):
        if abs(r) > 0.002:
            warnings.append(f"teach-in point {p.label or p.position_m}: residual {r * 1e3:+.1f} mm "
                            "(misplaced ball, wrong position, or a tilted beam?)")
    return TeachInResult(
        plane=pm, model=model, points=tuple(points),
        residual_m=tuple(map(float, along)), off_line_m=tuple(map(float, off)),
        leave_one_out_m=tuple(map(float, loo)),
        left_end_px=tuple(map(float, ends[0])), pivot_px=tuple(map(float, ends[1])),
        right_end_px=tuple(map(float, ends[2])), assumptions=tuple(assumptions),
        warnings=tuple(warnings), plane_rms_px=plane_rms_px, scale_error=scale - 1,
    )


def fit_teach_in(points: Sequence[TeachPoint], camera: CameraModel, beam: BeamGeometry,
                 ball_plane: ScenePlane | None = None, face_plane: ScenePlane | None = None,
                 plane_rms_px: float = float("nan"), projective: bool | None = None,
                 up_sign: int | None = None) -> TeachInResult:
    """Teach-in with whichever model the inputs support (see the module docstring); ``up_sign``:
    which side of the beam's line is up (:func:`image_up_sign`, the default)."""
    if ball_plane is not None:
        return fit_with_plane(points, camera, beam, ball_plane, face_plane, plane_rms_px, up_sign=up_sign)
    return fit_without_plane(points, camera, beam, projective, up_sign)


#: a beam's up side is taken as the side up in the image when the normal that would be up by
#: the right-hand rule (the beam's direction turned -90 deg in the image) points down by more
#: than this (its image y component, of a unit vector; the beam within ~75 deg of level in the
#: image): then the rig is seen from behind, or mirrored, not upside down
UP_FROM_IMAGE_MIN = 0.25


def image_up_sign(normal_y: float) -> int:
    """1, or -1 when the right-hand normal's image y component ``normal_y`` (y down) says it points
    down (``UP_FROM_IMAGE_MIN``): the up side of the beam's line as the image shows it, for a
    camera the right way up. A camera upside down is told by the beam's edges below the ball
    (``ballbeam.calibrate_rig``), which then gives the side explicitly."""
    return -1 if normal_y > UP_FROM_IMAGE_MIN else 1


def nominal_camera(width_px: int, height_px: int) -> CameraModel:
    """A camera without distortion for an uncalibrated lens (K only fixes the undistortion's frame)."""
    f = float(max(width_px, height_px))
    return CameraModel(width_px, height_px, f, f, (width_px - 1) / 2, (height_px - 1) / 2,
                       (0.0, 0.0, 0.0, 0.0, 0.0), "uncalibrated")


def build_rig(result: TeachInResult, camera: CameraModel, beam: BeamGeometry,
              voltage: VoltageMap = VoltageMap(), detection: DetectionSettings = DetectionSettings(),
              camera_file: str = "", provenance: dict | None = None) -> Rig:
    """The rig from a teach-in result."""
    return Rig(camera=camera, plane=result.plane, beam=beam, voltage=voltage, detection=detection,
               provenance=dict(provenance or {}), camera_file=camera_file)
