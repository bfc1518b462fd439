"""The rig's pose, its pivot and the ball centre's height, fitted to teach-in points at known
positions with the beam level and tilted.

A ball resting at ``s`` metres from the left end of a beam at angle ``a`` has its centre at

    X = (s - p) cos a + h sin a,    Y = -(s - p) sin a + h cos a,    Z = 0

in the rig frame (origin on the pivot axis, ``p`` the pivot's distance from the left end, ``h``
the centre's height above the axis). With the beam level the centres lie on one line: they fix
the line's image but neither where on it the pivot is nor how high above the axis the line runs,
nor the plane's tilt about the line. A tilted image fixes them: the centre's height changes by
``-(s - p) sin a`` (the pivot along the beam, to first order in ``a``) and its distance along
the beam by ``h sin a`` (the height, to first order). The conditioning is ``1 / sin a``: a
0.1 mm error in a centre at ``a = 0.1 rad`` is about 1 mm in ``h``; several tilted images at the
largest angles the rig allows average that down. The residuals are in pixels. The measured
angles are fitted too, each held to its measurement by ``ANGLE_SIGMA_RAD``, the centres weighed
by ``CENTRE_SIGMA_PX``: the covariance of ``p`` and ``h`` comes from these a priori errors,
scaled up by the residuals when they say more (with the angles taken as exact and the residuals
alone, a fit with few tilted images and hardly any redundancy reports what its tiny residuals
say, not what the angles' errors allow; `tests/calibration/test_fit_on_plane.py` checks the
sigmas against the errors they claim).

When the plane is known (a pattern flat on the beam, ``--plane``), the plane's tilt about the
beam's axis, which ball centres cannot see, is the pattern's, and
:func:`fit_pivot_height_on_plane` fits only ``p`` and ``h`` (and the sweep images' positions and
the angles) to the centres in that plane.

Pure functions of pixel points; the angles come from the beam's edges in each image (measured by
the vision: ``ballbeam.calibrate_rig``). Not for the lens (``intrinsics``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np
from scipy.optimize import least_squares

from calibration.camera_model import CameraModel
from calibration.rig import BeamGeometry, PlaneMap
from calibration.validate import CalibrationError

#: an image counts as tilted above this angle (rad): below it, it adds nothing to p and h
MIN_TILT_RAD = 0.02
#: one sigma of the prior on the plane's tilt about the beam's axis, away from the level line's
#: start (fit_rig_pose), rad (about 6 deg). Ball centres see this tilt only through perspective,
#: weakly, and small changes of the images move what they say; the prior keeps a fit with
#: little to go on near the start and lets one with several tilted images move it. It was 0.002
#: rad (one pixel of residual per 0.01 rad at the centres' 0.2 px sigma), which held every
#: start: a camera 12 deg below the beam (POV-Ray blue_backlit_colour) then fitted the ball
#: centre's height 18 mm off with a sigma of 2.2 mm and its positions 2.3 mm rms. Chosen with
#: ``python benchmarks/bench_pov.py --mode images --tilt-prior RAD`` (and ``--rig red_large
#: --size 2560x1920``): over 0.002, 0.01, 0.04, 0.07, 0.1 and 0.2 the sum of the rigs' position
#: RMS 9.54, 9.26, 8.06, 7.34, 7.10, 6.80 mm, the worst 2.33, 2.24, 1.41, 1.02, 1.01, 1.08 mm (11
#: cases: the rigs without chrome_channel and white_sidelit, whose balls are lost or whose one
#: tilted image says nothing, and red_large at 2x). 0.2 is not taken: the test's copy of
#: red_large at 2x (JPEG 95 instead of 92) then fitted the camera 18 deg above the beam for 5,
#: "measured to 2.3 deg", and tracked at 1.06 mm (0.42 mm with 0.1; a scratch run of the test's
#: steps, test_a_rig_photographed_at_twice_the_resolution_calibrates_and_tracks, whose bound
#: of 0.6 mm fails with 0.2).
PITCH_PRIOR_SIGMA_RAD = 0.1


@dataclass(frozen=True)
class MeasuredValue:
    """One number of the rig's geometry, how it was obtained, and what its uncertainty costs.

    Attributes
    ----------
    key : str
        The ``beam.*`` key of the rig file.
    value, sigma : float
        Metres (sigma NaN when unknown or not measured).
    how : {"measured", "typed", "assumed"}
        From the images; given by the user (held); a default nothing measured.
    error_at_0p1_rad_m : float
        The position error (m) its sigma causes with the beam at 0.1 rad (NaN when unknown).
    note : str
        For the report: what was compared, what is assumed.
    """

    key: str
    value: float
    sigma: float
    how: str
    error_at_0p1_rad_m: float
    note: str = ""


def measured_or_typed(key: str, measured: float, sigma: float, beam: BeamGeometry, typed, effect_m: float
                      ) -> MeasuredValue:
    """The measured value, or the typed one when the user gave it (with a note saying whether
    they agree: within 3 sigma and 1 mm)."""
    if key not in typed:
        return MeasuredValue(key, float(measured), float(sigma), "measured", float(effect_m), "from the teach-in images")
    v = float(getattr(beam, key))
    if not math.isfinite(measured):
        return MeasuredValue(key, v, math.nan, "typed", math.nan, "typed; not measured")
    tol = max(0.001, 3 * sigma) if math.isfinite(sigma) else 0.001
    agree = abs(v - measured) <= tol
    note = (f"typed {v * 1e3:.2f} mm, measured {measured * 1e3:.2f} +/- {sigma * 1e3:.2f} mm: "
            + ("they agree" if agree else f"beam.{key}: the typed value disagrees with the images; check it"))
    return MeasuredValue(key, v, math.nan, "typed", math.nan, note)


@dataclass(frozen=True)
class PosePoint:
    """A ball centre in one teach-in image.

    Attributes
    ----------
    position_m : float
        Distance from the beam's left end; NaN: unknown (a sweep image, the ball resting somewhere
        on a tilted beam: it is fitted, and the image still tells the pivot and the height).
    x_px, y_px : float
        The silhouette's centre, distorted pixels.
    angle_rad : float
        The beam's angle in this image (0: level).
    radius_px : float
        The ball's apparent radius (NaN: unknown).
    label : str
    """

    position_m: float
    x_px: float
    y_px: float
    angle_rad: float = 0.0
    radius_px: float = math.nan
    label: str = ""


@dataclass(frozen=True)
class RigPoseFit:
    """The fitted pose, pivot and ball-centre height.

    Attributes
    ----------
    rvec_cam_rig, t_cam_rig_m : (3,) tuples
        OpenCV pose of the rig frame in the camera (p_cam = R p_rig + t).
    pivot_from_left_m, ball_centre_height_m : float
    sigma_pivot_m, sigma_height_m : float
        One-sigma uncertainties (NaN when not fitted).
    residual_px : tuple of (float, float)
        Per point, image residual (x, y), pixels.
    rms_px : float
    fitted : tuple of str
        Which of "pivot", "height" were fitted (the others held).
    sigma_tilt_rad : float
        One sigma of the plane's tilt about the beam's axis (about the prior's,
        ``PITCH_PRIOR_SIGMA_RAD``, when the images say nothing about it).
    """

    rvec_cam_rig: tuple[float, float, float]
    t_cam_rig_m: tuple[float, float, float]
    pivot_from_left_m: float
    ball_centre_height_m: float
    sigma_pivot_m: float
    sigma_height_m: float
    residual_px: tuple
    rms_px: float
    fitted: tuple[str, ...]
    sigma_tilt_rad: float = math.nan

    def plane(self, camera: CameraModel, source: str = "teach-in pose") -> PlaneMap:
        """The plane map of this pose."""
        return PlaneMap.from_pose(camera, np.asarray(self.rvec_cam_rig), np.asarray(self.t_cam_rig_m), source)


def ball_centre_rig(s_m: np.ndarray, a_rad: np.ndarray, p_m: float, h_m: float) -> np.ndarray:
    """(N, 3) rig-frame ball centres for positions ``s`` and angles ``a`` (module docstring)."""
    x = np.asarray(s_m, np.float64) - p_m
    a = np.asarray(a_rad, np.float64)
    return np.column_stack([x * np.cos(a) + h_m * np.sin(a), -x * np.sin(a) + h_m * np.cos(a), np.zeros(len(x))])


def _sphere_centre_normalised(camera: CameraModel, points: Sequence[PosePoint], ball_radius_m: float,
                              t_norm_m: float) -> np.ndarray:
    """The detected silhouette centres moved onto the projections of the spheres' centres, in
    normalised coordinates (the perspective shift, :mod:`calibration.silhouette`, with the ball
    ``t_norm_m`` away: a 1 % error of that distance changes it by 1e-6)."""
    und = camera.undistort_px(np.array([[q.x_px, q.y_px] for q in points], np.float64))
    u = np.column_stack([(und[:, 0] - camera.cx_px) / camera.fx_px, (und[:, 1] - camera.cy_px) / camera.fy_px])
    k = 1.0 - (ball_radius_m / t_norm_m) ** 2 * (1.0 + (u * u).sum(axis=1))
    return u * k[:, None]


def initial_pose(camera: CameraModel, plane: PlaneMap, beam: BeamGeometry) -> tuple[np.ndarray, np.ndarray]:
    """A pose consistent with a plane map (e.g. the level teach-in's line map): ``solvePnP`` on
    a grid of plane points sent through the map's inverse."""
    if plane.has_pose:
        return np.asarray(plane.rvec_cam_rig, np.float64), np.asarray(plane.t_cam_rig_m, np.float64)
    L = beam.length_m
    X, Y = np.meshgrid(np.linspace(-0.5 * L, 0.5 * L, 7), np.linspace(-0.1 * L, 0.1 * L, 5))
    obj = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    h = np.column_stack([obj[:, :2], np.ones(len(obj))]) @ plane.image_from_plane.T
    img = h[:, :2] / h[:, 2:3]
    ok, rvec, tvec = cv2.solvePnP(obj, img, camera.matrix, None, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise CalibrationError("teach-in: no camera pose agrees with the level teach-in line")
    return rvec.ravel(), tvec.ravel()


def fit_rig_pose(points: Sequence[PosePoint], camera: CameraModel, beam: BeamGeometry, plane: PlaneMap,
                 *, fit_pivot: bool | None = None, fit_height: bool | None = None,
                 angle_sigma_rad: float | None = None, centre_sigma_px: float = 1.0) -> RigPoseFit:
    """Pose, pivot and ball-centre height from teach-in points (module docstring).

    Parameters
    ----------
    points : PosePoint sequence
        At least two level points at distinct positions, and tilted ones (``|a| >= MIN_TILT_RAD``)
        for the pivot and the height.
    camera : CameraModel
        Calibrated intrinsics (``ballbeam calibrate camera``).
    beam : BeamGeometry
        Length, and the starting (or held) pivot, height and ball radius.
    plane : PlaneMap
        A first map of the level beam (the line map of the level points), for the start.
    fit_pivot, fit_height : bool, optional
        Default: fitted when there are tilted points.
    angle_sigma_rad : float, optional
        The tilted points' measured angles' a priori error: they are fitted too, each held to
        its measurement by this (an angle error moves a ball far from the pivot by its distance
        times the error, and an exact angle would put that on the pivot and the height). None:
        the angles taken as exact.
    centre_sigma_px : float
        The ball centres' a priori error, pixels. With ``angle_sigma_rad`` the sigmas come from
        these errors (scaled up by the residuals when they are larger); without, from the
        residuals alone.

    Raises
    ------
    CalibrationError
        Too few points, or a fit that does not converge.
    """
    pts = list(points)
    s = np.array([q.position_m for q in pts])
    a = np.array([q.angle_rad for q in pts])
    unknown = ~np.isfinite(s)
    if np.any(unknown & (np.abs(a) < MIN_TILT_RAD)):
        raise CalibrationError("a sweep image (the ball's position unknown) needs the beam tilted")
    tilted = np.abs(a) >= MIN_TILT_RAD
    level = ~tilted
    if np.count_nonzero(level) < 2 or np.ptp(s[level]) < 0.05 * beam.length_m:
        raise CalibrationError("the pose fit needs at least two level teach-in images with the ball "
                               f"{0.05 * beam.length_m:.3f} m or more apart")
    if fit_pivot is None:
        fit_pivot = bool(tilted.any())
    if fit_height is None:
        fit_height = bool(tilted.any())
    if (fit_pivot or fit_height) and not tilted.any():
        raise CalibrationError("the pivot and the ball centre's height need a teach-in image with the beam "
                               f"tilted (|angle| >= {MIN_TILT_RAD} rad)")
    rvec0, tvec0 = initial_pose(camera, plane, beam)
    R0, _ = cv2.Rodrigues(rvec0)
    dist0 = float(np.linalg.norm(tvec0))
    u_obs = _sphere_centre_normalised(camera, pts, beam.ball_radius_m, dist0)
    f = math.sqrt(camera.fx_px * camera.fy_px)
    p0, h0 = beam.pivot_from_left_m, beam.ball_centre_height_m

    # the rotation is the start's times a small one in the rig frame (w: about X, the beam's
    # axis; Y; Z): the tilt about the beam's axis is hardly observable from ball centres whose
    # angles are measured in the same plane (a plane seen more obliquely reads every angle
    # larger, and the centres agree to first order; perspective tells them apart), so it
    # starts at the start's (the level line's map: the scale across the beam that along it),
    # held to it by a prior of PITCH_PRIOR_SIGMA_RAD
    n_fixed = 6 + int(fit_pivot) + int(fit_height)
    iu = np.flatnonzero(unknown)
    # the tilted points' angles as parameters, held to their measurements
    ia = np.flatnonzero(tilted) if angle_sigma_rad is not None else np.zeros(0, int)
    sc = float(centre_sigma_px) if angle_sigma_rad is not None else 1.0

    def unpack(v):
        i = 6
        p = v[i] if fit_pivot else p0
        i += fit_pivot
        h = v[i] if fit_height else h0
        dR, _ = cv2.Rodrigues(v[:3])
        return R0 @ dR, v[3:6], p, h

    def positions(v):
        if not len(iu):
            return s
        out = s.copy()
        out[iu] = v[n_fixed:n_fixed + len(iu)]
        return out

    def angles(v):
        if not len(ia):
            return a
        out = a.copy()
        out[ia] = v[n_fixed + len(iu):]
        return out

    def centre_resid(v):
        R, tvec, p, h = unpack(v)
        P = ball_centre_rig(positions(v), angles(v), p, h)
        Pc = P @ R.T + tvec
        u = Pc[:, :2] / Pc[:, 2:3]
        return f * (u - u_obs)

    def resid(v):
        # (the prior in the residuals' units: sigmas, or pixels of centre_sigma_px each)
        out = [(centre_resid(v) / sc).ravel(), [v[0] / PITCH_PRIOR_SIGMA_RAD * (centre_sigma_px / sc)]]
        if len(ia):
            out.append((v[n_fixed + len(iu):] - a[ia]) / float(angle_sigma_rad))
        return np.concatenate(out)

    # a sweep image's ball starts where the start's map puts it along the beam
    s_start = []
    for i in iu:
        und = camera.undistort_px(np.array([[pts[i].x_px, pts[i].y_px]]))[0]
        h_ = np.array([und[0], und[1], 1.0]) @ plane.H.T
        X, Y = h_[0] / h_[2], h_[1] / h_[2]
        s_start.append(p0 + X * math.cos(a[i]) - Y * math.sin(a[i]))
    x0 = np.concatenate([np.zeros(3), tvec0, [p0] if fit_pivot else [], [h0] if fit_height else [], s_start,
                         a[ia]])
    n_eq = resid(x0).size
    if n_eq < len(x0):
        raise CalibrationError(f"the teach-in pose fit has {len(pts)} ball centres for {len(x0)} unknowns "
                               "(pose, pivot, height, sweep positions, angles): give more teach-in images")
    sol = least_squares(resid, x0, method="lm", xtol=1e-14, ftol=1e-14, max_nfev=2000)
    if not sol.success and sol.status <= 0:
        raise CalibrationError(f"the teach-in pose fit did not converge ({sol.message})")
    R, tvec, p, h = unpack(sol.x)
    rvec = cv2.Rodrigues(R)[0].ravel()
    r = centre_resid(sol.x)
    dof = max(r.size + len(ia) - len(x0), 1)
    s2 = float(sol.fun @ sol.fun) / dof
    if angle_sigma_rad is not None:
        s2 = max(1.0, s2)     # the a priori errors, or the residuals when they say more
    sig_p = sig_h = sig_w = math.nan
    try:
        J = sol.jac
        cov = np.linalg.inv(J.T @ J) * s2
        sig_w = math.sqrt(max(cov[0, 0], 0.0))
        if fit_pivot:
            sig_p = math.sqrt(max(cov[6, 6], 0.0))
        if fit_height:
            k = 6 + fit_pivot
            sig_h = math.sqrt(max(cov[k, k], 0.0))
    except np.linalg.LinAlgError:
        pass
    return RigPoseFit(tuple(map(float, rvec)), tuple(map(float, tvec)), float(p), float(h), sig_p, sig_h,
                      tuple((float(x), float(y)) for x, y in r), float(np.sqrt(np.mean(r ** 2))),
                      tuple(n for n, on in (("pivot", fit_pivot), ("height", fit_height)) if on), sig_w)


def tilt_position_error_m(camera: CameraModel, rvec_cam_rig, t_cam_rig_m, beam: BeamGeometry,
                          tilt_rad: float, angle_rad: float = 0.1) -> float:
    """How far a tilt of the ball-centre plane about the ball-centre line moves a position: the
    largest change of the position read through the fitted pose, the ball at either end of the
    beam and the beam at +-``angle_rad``, when the true plane is the fitted one turned by
    +-``tilt_rad`` about the level line of the ball's centre (the line the level images fix, so
    they cannot tell the two apart; the tilted images only through perspective).

    Parameters
    ----------
    camera : CameraModel
        Its matrix (the map works in ideal pixels: the lens cancels out).
    rvec_cam_rig, t_cam_rig_m : array_like
        The fitted pose.
    beam : BeamGeometry
    tilt_rad : float
        The tilt, e.g. the fit's one sigma (``RigPoseFit.sigma_tilt_rad``).
    angle_rad : float

    Returns
    -------
    float
        Metres (NaN when ``tilt_rad`` is not finite).
    """
    if not math.isfinite(tilt_rad):
        return math.nan
    R, _ = cv2.Rodrigues(np.asarray(rvec_cam_rig, float).reshape(3, 1))
    t = np.asarray(t_cam_rig_m, float).reshape(3)
    K = camera.matrix
    plane_from_image = np.linalg.inv(K @ np.column_stack([R[:, 0], R[:, 1], t]))
    p, h, L, rb = beam.pivot_from_left_m, beam.ball_centre_height_m, beam.length_m, beam.ball_radius_m
    worst = 0.0
    for s in (rb, L - rb):
        x = s - p
        for a in (-angle_rad, angle_rad):
            X, Y = x * math.cos(a) + h * math.sin(a), -x * math.sin(a) + h * math.cos(a)
            for d in (-tilt_rad, tilt_rad):
                P = np.array([X, h + (Y - h) * math.cos(d), (Y - h) * math.sin(d)])
                q = K @ (R @ P + t)
                m = plane_from_image @ q
                Xr, Yr = m[0] / m[2], m[1] / m[2]
                worst = max(worst, abs((Xr * math.cos(a) - Yr * math.sin(a)) - x))
    return worst


def sphere_radius_m(camera: CameraModel, x_px: float, y_px: float, radius_px: float, distance_m: float) -> float:
    """A sphere's radius (m) from its outline's apparent radius (``radius_px`` at ``(x_px,
    y_px)``, distorted pixels) and its centre's distance from the camera: a sphere of radius
    ``rho`` at distance ``D`` appears with the semi-minor axis ``f rho / sqrt(D^2 - rho^2)``,
    so ``rho = r D / sqrt(f^2 + r^2)``, ``r`` in undistorted pixels (the lens scales the
    apparent size locally)."""
    J = camera.distortion_jacobian(camera.undistort_px(np.array([[x_px, y_px]])))[0]
    r = radius_px / math.sqrt(abs(float(np.linalg.det(J))))
    f = math.sqrt(camera.fx_px * camera.fy_px)
    return r * distance_m / math.sqrt(f * f + r * r)


def ball_radius_from_images(camera: CameraModel, fit: RigPoseFit, points: Sequence[PosePoint],
                            beam: BeamGeometry) -> tuple[float, float]:
    """The ball's radius (m) and its spread (one sigma of the mean) from the apparent radii of
    the teach-in images and the fitted pose: a sphere of radius ``rho`` at distance ``D``
    appears with the semi-minor axis ``f rho / sqrt(D^2 - rho^2)``, so ``rho = r D / sqrt(f^2 +
    r^2)``."""
    R, _ = cv2.Rodrigues(np.asarray(fit.rvec_cam_rig))
    t = np.asarray(fit.t_cam_rig_m)
    est = []
    for q in points:
        if not (math.isfinite(q.radius_px) and math.isfinite(q.position_m)):
            continue
        P = ball_centre_rig(np.array([q.position_m]), np.array([q.angle_rad]), fit.pivot_from_left_m,
                            fit.ball_centre_height_m)[0]
        est.append(sphere_radius_m(camera, q.x_px, q.y_px, q.radius_px, float(np.linalg.norm(R @ P + t))))
    if not est:
        return math.nan, math.nan
    e = np.asarray(est)
    return float(np.median(e)), float(np.std(e) / math.sqrt(len(e))) if len(e) > 1 else math.nan


#: a priori errors of the pose fits (fit_rig_pose with angle_sigma_rad, and the fit on a known
#: plane, fit_pivot_height_on_plane): a ball centre's, in pixels (the detector's
#: centres on another renderer's balls, shaded, with highlights: 0.1-0.5 px off the true
#: silhouette's, tests/data/pov), and a beam angle's, rad (the edge seen on the beam's face, not
#: in the ball's plane: 0.5-1.5 mrad off there); each image's own sigmas when larger
CENTRE_SIGMA_PX = 0.2
ANGLE_SIGMA_RAD = 1.0e-3


def fit_pivot_height_on_plane(centres_m: np.ndarray, angles_rad: np.ndarray, positions_m: np.ndarray,
                              beam: BeamGeometry, fit_pivot: bool = True, fit_height: bool = True, *,
                              centre_sigma_m: float | np.ndarray = 1e-4,
                              angle_sigma_rad: float | np.ndarray = ANGLE_SIGMA_RAD
                              ) -> tuple[float, float, float, float, np.ndarray]:
    """The pivot and the ball centre's height from tilted images when the plane is known.

    ``centres_m`` (N, 2) are the balls' centres in the plane of a rig built with ``beam``'s
    pivot ``p0`` and height ``h0`` (its origin where those put the pivot axis, X along the
    level line, Y up); the level images put every level ball at ``(s - p0, h0)`` whatever the
    true pivot ``p`` and height ``h``: the true axis is at ``(p - p0, h0 - h)`` and a ball at
    ``s`` on the beam tilted by ``a`` at ``(p - p0, h0 - h) + R(a) (s - p, h)``. A NaN position
    (a sweep image) is fitted. The measured angles are fitted too, each held to its measurement
    by ``angle_sigma_rad`` (an angle error moves a ball far from the pivot by its distance times
    the error: with the centres alone the fit would take the angles as exact); the centres
    weigh by ``centre_sigma_m``.

    Returns
    -------
    pivot_m, height_m, sigma_pivot_m, sigma_height_m, residuals_m (N, 2)
        Sigmas from the a priori errors (scaled up by the residuals when they are larger);
        NaN without redundancy.
    """
    c = np.asarray(centres_m, np.float64).reshape(-1, 2)
    a_meas = np.asarray(angles_rad, np.float64).ravel()
    s = np.asarray(positions_m, np.float64).ravel()
    n = len(a_meas)
    sc = np.broadcast_to(np.asarray(centre_sigma_m, np.float64), (n,))
    sa = np.broadcast_to(np.asarray(angle_sigma_rad, np.float64), (n,))
    p0, h0 = beam.pivot_from_left_m, beam.ball_centre_height_m
    iu = np.flatnonzero(~np.isfinite(s))
    k0 = int(fit_pivot) + int(fit_height)

    def unpack(v):
        p = v[0] if fit_pivot else p0
        h = v[int(fit_pivot)] if fit_height else h0
        ss = s.copy()
        ss[iu] = v[k0:k0 + len(iu)]
        return p, h, ss, v[k0 + len(iu):]

    def centre_resid(v):
        p, h, ss, a = unpack(v)
        x = ss - p
        mx = (p - p0) + x * np.cos(a) + h * np.sin(a)
        my = (h0 - h) - x * np.sin(a) + h * np.cos(a)
        return np.column_stack([c[:, 0] - mx, c[:, 1] - my])

    def resid(v):
        return np.concatenate([(centre_resid(v) / sc[:, None]).ravel(), (unpack(v)[3] - a_meas) / sa])

    s_start = p0 + (c[iu, 0] - h0 * np.sin(a_meas[iu])) / np.cos(a_meas[iu])
    x0 = np.concatenate([[p0] if fit_pivot else [], [h0] if fit_height else [], s_start, a_meas])
    sol = least_squares(resid, x0, method="lm" if 3 * n >= len(x0) else "trf", xtol=1e-14, ftol=1e-14)
    p, h, _, _ = unpack(sol.x)
    dof = 3 * n - len(x0)
    sig_p = sig_h = math.nan
    if dof > 0 and k0:
        try:
            scale = max(1.0, float(sol.fun @ sol.fun) / dof)
            cov = np.linalg.inv(sol.jac.T @ sol.jac) * scale
            if fit_pivot:
                sig_p = math.sqrt(max(cov[0, 0], 0.0))
            if fit_height:
                sig_h = math.sqrt(max(cov[int(fit_pivot), int(fit_pivot)], 0.0))
        except np.linalg.LinAlgError:
            pass
    return float(p), float(h), sig_p, sig_h, centre_resid(sol.x)
