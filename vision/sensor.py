"""The ball sensor: frames in, positions from the left end (metres) and volts out.

:func:`measurement_from_detection` is the pure core (a pixel centre and a beam angle through a
:class:`calibration.rig.Rig`); :class:`BallSensor` is the thin stateful tracker around
:func:`vision.detector.find_ball` and :func:`vision.beam_angle.measure_beam_angle` that the
closed loop and ``ballbeam track`` call once per frame.

Tracking: after a good frame the next search is gated around the predicted position (constant
velocity in pixels); the first try is a direct sub-pixel refinement at the prediction (a few
hundred pixels read), then a gated blob search, then, when the ball is lost, a search of the
whole band around the beam's image. A reflection or a second round object elsewhere in the
band cannot capture the track while the ball is where it is predicted.

Position: the sphere's silhouette centre is corrected to the projection of its centre
(perspective makes them differ by up to a few hundredths of a pixel), undistorted, mapped into
the plane of the ball's centre by ``plane.plane_from_image``, and projected on the beam axis at
this frame's angle (``calibration.beam_map.plane_to_position``). ``sigma_m`` propagates the
centre's covariance through the local Jacobian of that map, plus the angle's share. With no
angle at all (none measured, no encoder, none recent) the ball's height above the pivot gives
the position and the angle (:mod:`vision.angle_free`; ``no_angle`` only near the pivot).

Known limits (measured on rendered frames, see ``benchmarks/bench_vision_accuracy.py``): a
ball hidden by more than ~15 % (a finger, a cable) or smeared by motion over more than about
its radius is reported ``no_ball`` rather than measured; under strong blur (sigma 2 px) with
low contrast errors reach ~1 px (the soft edge of a shaded sphere biases the centre), and
at ~3 px of blur one to three frames in ten are missed and a few errors reach ~4 mm. A lit sphere's shading biases
the edge by a few hundredths of a pixel, smoothly along the beam: a teach-in calibration with
the ball at known positions absorbs it, a calibration from the pose alone does not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from calibration.beam_map import plane_to_image, plane_to_position, position_to_plane, position_to_voltage
from calibration.rig import Rig
from vision.angle_free import beam_fan_px, measurement_without_angle
from vision.centre_map import ideal_to_plane, rotation as _rotation, silhouette_shift_px
from vision.beam_angle import BeamAngle, BeamAngleParams, measure_beam_angle
from vision.detector import DetectorParams, detection_from_fit, find_ball
from vision.subpixel import profile_radius, refine_disc
from vision.threshold import ball_up
from vision.types import Detection, Frame, Measurement, Status


@dataclass(frozen=True)
class SensorParams:
    """Tuning of the tracker (defaults live here).

    Attributes
    ----------
    detector, beam : DetectorParams, BeamAngleParams
    max_coast_frames : int
        Frames without a detection after which the track is lost (full search, no prediction).
    gate_px : float
        Gate radius around the prediction; 0 = ``1.5 * radius + 6`` (grows while coasting).
    sigma_inflation : float
        Factor on the fit's standard deviation. The fit's own figure (from its residuals, which
        include model misfit such as shading) is already ~2x the scatter measured on rendered
        frames at noise 3 (see benchmarks/bench_vision_accuracy.py, column ``sig mm``), so 1.
    overshoot_m : float
        The band searched extends this far beyond the ends (so that ``out_of_range`` is seen).
    max_angle_age_frames : int
        When the beam angle cannot be measured, the last measured one serves for this many
        frames (its sigma growing by ``angle_drift_rad`` a frame); then the position and the
        angle come from the ball's height (:mod:`vision.angle_free`).
    angle_drift_rad : float
        Assumed drift of the beam angle per frame without a measurement.
    reject_repeated_frames : bool
        A frame identical to the previous one is ``bad_frame`` (a grabber that drops a frame
        delivers the last buffer again; a real sensor's noise never repeats). Turn off for
        noise-free synthetic frames of a still scene.
    max_sigma_without_angle_m : float
        Without any beam angle, a position from the ball's height less certain than this (within
        a few cm of the pivot) is not given: status ``no_angle``.
    """

    detector: DetectorParams = DetectorParams()
    beam: BeamAngleParams = BeamAngleParams()
    max_coast_frames: int = 3
    gate_px: float = 0.0
    sigma_inflation: float = 1.0
    overshoot_m: float = 0.05
    max_angle_age_frames: int = 3
    angle_drift_rad: float = 0.01
    reject_repeated_frames: bool = True
    max_sigma_without_angle_m: float = 0.005


def expected_radius_px(rig: Rig, position_m: float | None = None, beam_angle_rad: float = 0.0) -> float:
    """Apparent ball radius: ``detection.ball_radius_px`` or, when 0, from the geometry."""
    if rig.detection.ball_radius_px > 0:
        return rig.detection.ball_radius_px
    p = rig.beam.pivot_from_left_m if position_m is None else position_m
    XY = position_to_plane(rig, np.array([p]), beam_angle_rad)
    rho = rig.beam.ball_radius_m
    pts = plane_to_image(rig, np.vstack([XY - [[rho, 0]], XY + [[rho, 0]], XY - [[0, rho]], XY + [[0, rho]]]))
    return 0.25 * (np.linalg.norm(pts[1] - pts[0]) + np.linalg.norm(pts[3] - pts[2]))


def sphere_radius_px(rig: Rig, x_px: float, y_px: float) -> float:
    """Apparent radius of the ball whose silhouette is centred near (x, y), from the rig's pose.

    ``f * rho / sqrt(D^2 - rho^2)`` (the silhouette's minor semi-axis; D: camera to ball centre,
    the centre taken where the pixel's ray meets the plane of the ball's centre), times the
    lens's local scale. Without a pose: :func:`expected_radius_px` at that point.
    """
    cam, pl = rig.camera, rig.plane
    und = cam.undistort_px(np.array([[x_px, y_px]]))[0]
    if pl.rvec_cam_rig is None or pl.t_cam_rig_m is None:
        XY = _ideal_to_plane(pl.H, und[None, :])
        p = plane_to_position(rig, XY, 0.0)[0]
        return float(expected_radius_px(replace(rig, detection=replace(rig.detection, ball_radius_px=0.0)), p))
    R = _rotation(tuple(pl.rvec_cam_rig))
    t = np.asarray(pl.t_cam_rig_m, dtype=np.float64)
    d = np.array([(und[0] - cam.cx_px) / cam.fx_px, (und[1] - cam.cy_px) / cam.fy_px, 1.0])
    d /= np.linalg.norm(d)
    C = -R.T @ t
    dr = R.T @ d
    D = -C[2] / dr[2] if abs(dr[2]) > 1e-12 else math.nan
    rho = rig.beam.ball_radius_m
    if not math.isfinite(D) or D <= rho:
        return float(expected_radius_px(rig))
    r_ideal = math.sqrt(cam.fx_px * cam.fy_px) * rho / math.sqrt(D * D - rho * rho)
    if not np.any(cam.dist_coeffs):
        return r_ideal
    e = 2.0
    q = cam.distort_px(np.array([und + [e, 0], und - [e, 0], und + [0, e], und - [0, e]]))
    J = np.column_stack([(q[0] - q[1]) / (2 * e), (q[2] - q[3]) / (2 * e)])
    return r_ideal * math.sqrt(abs(float(np.linalg.det(J))))


def silhouette_px2(rig: Rig, x_px: float, y_px: float) -> np.ndarray | None:
    """The ball's expected silhouette near (x, y) as a conic ``S`` (2, 2), pixels^2, or None.

    The silhouette of a sphere (angular radius ``beta``, ``sin beta = rho / D``) seen at an angle
    ``theta`` off the optical axis is an ellipse with semi-axes, in normalised coordinates,
    ``a = sin(beta) cos(beta) / (cos^2 theta - sin^2 beta)`` (radial) and
    ``b = sin(beta) / sqrt(cos^2 theta - sin^2 beta)`` (tangential); the lens's local Jacobian
    maps it into distorted pixels. ``S = M M^T`` with ``M`` the map from the unit circle. Needs
    the rig's pose (None without it).
    """
    cam, pl = rig.camera, rig.plane
    if pl.rvec_cam_rig is None or pl.t_cam_rig_m is None:
        return None
    und = cam.undistort_px(np.array([[x_px, y_px]]))[0]
    R = _rotation(tuple(pl.rvec_cam_rig))
    t = np.asarray(pl.t_cam_rig_m, dtype=np.float64)
    un = np.array([(und[0] - cam.cx_px) / cam.fx_px, (und[1] - cam.cy_px) / cam.fy_px])
    d = np.array([un[0], un[1], 1.0])
    d /= np.linalg.norm(d)
    C = -R.T @ t
    dr = R.T @ d
    D = -C[2] / dr[2] if abs(dr[2]) > 1e-12 else math.nan
    rho = rig.beam.ball_radius_m
    if not math.isfinite(D) or D <= rho:
        return None
    sb = rho / D
    cb = math.sqrt(1 - sb * sb)
    c2 = 1.0 / (1.0 + float(un @ un))          # cos^2 theta
    den = c2 - sb * sb
    if den <= 0:
        return None
    a, b = sb * cb / den, sb / math.sqrt(den)
    nrm = float(np.hypot(*un))
    ur = un / nrm if nrm > 1e-12 else np.array([1.0, 0.0])
    ut = np.array([-ur[1], ur[0]])
    M = np.column_stack([a * ur, b * ut])       # normalised coordinates
    M = np.diag([cam.fx_px, cam.fy_px]) @ M     # ideal pixels
    if np.any(cam.dist_coeffs):
        e = 2.0
        q = cam.distort_px(np.array([und + [e, 0], und - [e, 0], und + [0, e], und - [0, e]]))
        J = np.column_stack([(q[0] - q[1]) / (2 * e), (q[2] - q[3]) / (2 * e)])
        M = J @ M
    return M @ M.T


def silhouette_table_px2(rig: Rig, step_px: float = 4.0, rows: slice | None = None
                         ) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`silhouette_px2` at every point of a ``step_px`` grid over the image, vectorised.

    Parameters
    ----------
    rig : Rig
    step_px : float
    rows : slice, optional
        Only these rows of the grid (default: all, ``ceil((H - 1) / step) + 2`` of them).

    Returns
    -------
    (S, radius) : (Ny, Nx, 2, 2) and (Ny, Nx) float64 arrays, or None without a pose
        ``S[j, i]`` is the conic at ``(step_px * i, step_px * j)`` (NaN where the silhouette is
        undefined); ``radius`` its mean semi-axis, pixels. The same numbers as the per-point
        function (the sensor's tracking path reads them instead of computing each one).
    """
    cam, pl = rig.camera, rig.plane
    if pl.rvec_cam_rig is None or pl.t_cam_rig_m is None:
        return None
    nx = int(math.ceil((cam.width_px - 1) / step_px)) + 2
    ny = int(math.ceil((cam.height_px - 1) / step_px)) + 2
    jj = np.arange(ny)[rows if rows is not None else slice(None)]
    ny = len(jj)
    gx, gy = np.meshgrid(step_px * np.arange(nx), step_px * jj)
    pts = np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float64)
    und = cam.undistort_px(pts)
    R = _rotation(tuple(pl.rvec_cam_rig))
    t = np.asarray(pl.t_cam_rig_m, dtype=np.float64)
    un = np.column_stack([(und[:, 0] - cam.cx_px) / cam.fx_px, (und[:, 1] - cam.cy_px) / cam.fy_px])
    d = np.column_stack([un, np.ones(len(un))])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    C = -R.T @ t
    dr = d @ R                                   # rows: R^T d
    with np.errstate(all="ignore"):
        D = np.where(np.abs(dr[:, 2]) > 1e-12, -C[2] / dr[:, 2], np.nan)
        rho = rig.beam.ball_radius_m
        sb = rho / D
        cb = np.sqrt(1 - sb * sb)
        c2 = 1.0 / (1.0 + (un * un).sum(axis=1))
        den = c2 - sb * sb
        a, b = sb * cb / den, sb / np.sqrt(den)
        bad = ~np.isfinite(D) | (D <= rho) | ~(den > 0)
        nrm = np.hypot(un[:, 0], un[:, 1])
        small = nrm <= 1e-12
        ur = np.where(small[:, None], [1.0, 0.0], un / np.where(small, 1.0, nrm)[:, None])
    ut = np.column_stack([-ur[:, 1], ur[:, 0]])
    M = np.stack([a[:, None] * ur, b[:, None] * ut], axis=-1)        # (N, 2, 2), columns a ur, b ut
    M = M * np.array([cam.fx_px, cam.fy_px])[None, :, None]
    if np.any(cam.dist_coeffs):
        e = 2.0
        q = cam.distort_px(np.vstack([und + [e, 0], und - [e, 0], und + [0, e], und - [0, e]])).reshape(4, -1, 2)
        J = np.stack([(q[0] - q[1]) / (2 * e), (q[2] - q[3]) / (2 * e)], axis=-1)
        M = J @ M
    S = M @ np.swapaxes(M, 1, 2)
    S[bad] = np.nan
    ev = np.linalg.eigvalsh(np.where(bad[:, None, None], np.eye(2), S))
    rad = 0.5 * (np.sqrt(np.maximum(ev[:, 0], 0.0)) + np.sqrt(np.maximum(ev[:, 1], 0.0)))
    rad[bad] = np.nan
    return S.reshape(ny, nx, 2, 2), rad.reshape(ny, nx)


def beam_segment_px(rig: Rig, beam_angle_rad: float, overshoot_m: float = 0.0) -> np.ndarray:
    """Image of the ball-centre line from the left end to the right end (plus overshoot), (2, 2)."""
    L = rig.beam.length_m
    XY = position_to_plane(rig, np.array([-overshoot_m, L + overshoot_m]), beam_angle_rad)
    return plane_to_image(rig, XY)


def _ideal_to_plane(H: np.ndarray, xy: np.ndarray) -> np.ndarray:
    h = xy @ H[:, :2].T + H[:, 2]
    return h[:, :2] / h[:, 2:3]


def measurement_from_detection(rig: Rig, det: Detection, beam_angle_rad: float, t_s: float,
                               sigma_angle_rad: float = 0.0, sigma_inflation: float = 1.0
                               ) -> tuple[Detection, Measurement]:
    """Map a detection through the rig: position from the left end, volts, sigma, status.

    Parameters
    ----------
    rig : Rig
    det : Detection
        With status ok (others give a Measurement with NaN position and the same status).
    beam_angle_rad : float
        This frame's beam angle.
    t_s : float
    sigma_angle_rad : float
        Uncertainty of the angle (its share of ``sigma_m``).
    sigma_inflation : float
        Factor on the detection's covariance.

    Returns
    -------
    (Detection, Measurement)
        The detection with ``beam_angle_rad`` and ``sigma_px`` (along the beam) filled in.
    """
    a = float(beam_angle_rad) if math.isfinite(beam_angle_rad) else 0.0
    if det.status is not Status.OK:
        return replace(det, beam_angle_rad=beam_angle_rad), Measurement(
            t_s, math.nan, math.nan, math.nan, det.status, beam_angle_rad)
    cam = rig.camera
    x, y = float(det.x_px), float(det.y_px)
    (ux0, uy0), (ux1, uy1), (ux2, uy2) = cam.undistort_px(
        np.array([[x, y], [x + 0.5, y], [x, y + 0.5]])).tolist()
    # perspective: the shift from the silhouette's centre to the sphere's, at the centre
    sx, sy = silhouette_shift_px(rig, ux0, uy0, det.radius_px)
    H = rig.plane.H.tolist()
    XY = [ideal_to_plane(H, ux0 + sx, uy0 + sy), ideal_to_plane(H, ux1 + sx, uy1 + sy),
          ideal_to_plane(H, ux2 + sx, uy2 + sy)]
    pos = plane_to_position(rig, np.array(XY), a).tolist()
    J0, J1 = (pos[1] - pos[0]) / 0.5, (pos[2] - pos[0]) / 0.5
    cxx, cxy, cyy = det.cov_px2
    f2 = sigma_inflation ** 2
    cxx, cxy, cyy = cxx * f2, cxy * f2, cyy * f2
    var = J0 * J0 * cxx + 2.0 * J0 * J1 * cxy + J1 * J1 * cyy
    # angle's share: d position / d alpha = -(X sin a + Y cos a)
    dpda = XY[0][0] * math.sin(a) + XY[0][1] * math.cos(a)
    var += (dpda * sigma_angle_rad) ** 2 if math.isfinite(sigma_angle_rad) else 0.0
    sigma_m = math.sqrt(max(var, 0.0)) if math.isfinite(var) else math.nan
    # along-beam pixel direction: gradient of position in pixels
    nJ = max(math.hypot(J0, J1), 1e-300)
    g0, g1 = J0 / nJ, J1 / nJ
    sig_px = (math.sqrt(max(g0 * g0 * cxx + 2.0 * g0 * g1 * cxy + g1 * g1 * cyy, 0.0))
              if math.isfinite(cxx) else math.nan)
    p = float(pos[0])
    v, out = position_to_voltage(rig, np.array([p]))
    status = Status.OUT_OF_RANGE if bool(out[0]) else Status.OK
    det2 = replace(det, beam_angle_rad=beam_angle_rad, sigma_px=sig_px,
                   note=det.note if status is Status.OK else "ball centre beyond the beam's ends")
    return det2, Measurement(t_s, p, float(v[0]), sigma_m, status, beam_angle_rad)


def _same_middle_row(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two images of the same shape have the same middle row (a quick first test for a
    repeated frame: the sensor's noise makes two real frames differ in every row)."""
    r = a.shape[0] // 2
    return a[r].tobytes() == b[r].tobytes()


@dataclass
class _Track:
    xy: np.ndarray | None = None
    v: np.ndarray = field(default_factory=lambda: np.zeros(2))
    radius: float = math.nan
    coast: int = 0
    angle: float | None = None
    angle_sigma: float = math.nan
    edge_offset: float | None = None
    edge_sigma: float | None = None
    contrast: float = 0.0
    last_angle: float | None = None
    angle_age: int = 0


class BallSensor:
    """Stateful ball sensor for one rig: ``measure(frame)`` per frame, in order.

    Parameters
    ----------
    rig : Rig
    params : SensorParams

    Examples
    --------
    >>> sensor = BallSensor(rig)                                    # doctest: +SKIP
    >>> det, meas = sensor.measure(frame)                           # doctest: +SKIP
    >>> meas.position_m, meas.voltage_V, meas.sigma_m, meas.status  # doctest: +SKIP
    """

    def __init__(self, rig: Rig, params: SensorParams = SensorParams()):
        self.rig = rig
        self.params = params
        self.radius_px = float(expected_radius_px(rig))
        self._has_pose = rig.plane.rvec_cam_rig is not None and rig.plane.t_cam_rig_m is not None
        self._shape_cache: dict = {}
        self._table = None
        self._previous: np.ndarray | None = None
        self._track = _Track()
        self._seg_cache: dict[float, np.ndarray] = {}
        self._fan: np.ndarray | None = None

    def radius_at(self, x_px: float, y_px: float) -> float:
        """Expected apparent (mean) radius at an image point: from the pose when the rig has one
        (:func:`silhouette_px2`), else the rig's ``ball_radius_px`` or the plane geometry."""
        if self._has_pose:
            hit = self._table_at(x_px, y_px)
            if hit is not None:
                return hit[1] if hit[0] is not None else self.radius_px
        S = self.shape_at(x_px, y_px)
        if S is not None:
            ev = np.linalg.eigvalsh(S)
            return float(0.5 * (math.sqrt(max(ev[0], 0.0)) + math.sqrt(max(ev[1], 0.0))))
        return self.radius_px

    def shape_at(self, x_px: float, y_px: float) -> np.ndarray | None:
        """Expected silhouette conic at an image point (None without a pose), on a 4 px grid.

        Inside the image the grid is a table computed once (:func:`silhouette_table_px2`);
        outside it, computed point by point and cached.
        """
        if not self._has_pose:
            return None
        hit = self._table_at(x_px, y_px)
        if hit is not None:
            return hit[0]
        key = (int(round(x_px / 4)), int(round(y_px / 4)))
        S = self._shape_cache.get(key)
        if S is None:
            S = silhouette_px2(self.rig, 4.0 * key[0], 4.0 * key[1])
            if len(self._shape_cache) > 20000:
                self._shape_cache.clear()
            self._shape_cache[key] = S
        return S

    def _table_at(self, x_px: float, y_px: float) -> tuple[np.ndarray | None, float] | None:
        """(conic or None, radius) from the 4 px table, or None outside the table.

        The table is filled a band of 8 grid rows (32 px) at a time, when first needed: the
        ball stays near the beam, so a run computes a few bands, not the whole image.
        """
        if not (math.isfinite(x_px) and math.isfinite(y_px)):
            return None
        i, j = int(round(x_px / 4)), int(round(y_px / 4))
        if self._table is None:
            cam = self.rig.camera
            nx = int(math.ceil((cam.width_px - 1) / 4.0)) + 2
            ny = int(math.ceil((cam.height_px - 1) / 4.0)) + 2
            self._table = (np.full((ny, nx, 2, 2), np.nan), np.full((ny, nx), np.nan),
                           np.zeros((ny, nx), bool), np.zeros((ny + 7) // 8, bool))
        S, rad, ok, done = self._table
        if not (0 <= j < S.shape[0] and 0 <= i < S.shape[1]):
            return None
        b = j // 8
        if not done[b]:
            rows = slice(8 * b, min(8 * b + 8, S.shape[0]))
            Sb, rb = silhouette_table_px2(self.rig, 4.0, rows)
            S[rows], rad[rows] = Sb, rb
            ok[rows] = np.isfinite(Sb).all(axis=(2, 3))
            done[b] = True
        return (S[j, i].copy() if ok[j, i] else None), float(rad[j, i])

    def reset(self) -> None:
        """Forget the track (the next frame is searched in full) and the previous frame."""
        self._track = _Track()
        self._previous = None

    @property
    def tracking(self) -> bool:
        """True while the ball's position is predicted from earlier frames."""
        return self._track.xy is not None

    def measure(self, frame: Frame, encoder_angle_rad: float | None = None) -> tuple[Detection, Measurement]:
        """Measure one frame.

        Parameters
        ----------
        frame : Frame
        encoder_angle_rad : float, optional
            The beam angle from an encoder; used when the rig's ``beam_angle_source`` is
            "encoder" (without it, the angle is measured in the image).

        Returns
        -------
        (Detection, Measurement)
        """
        img = frame.image
        t_s = frame.t_s
        if img is None:
            det = Detection(Status.BAD_FRAME, note=frame.error or "no image")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)
        if img.ndim == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
        if img.dtype == np.uint16:
            img = (img >> 8).astype(np.uint8)
        cam = self.rig.camera
        if img.shape != (cam.height_px, cam.width_px):
            det = Detection(Status.WRONG_SIZE, note=f"frame is {img.shape[1]}x{img.shape[0]}, "
                            f"the rig's camera {cam.width_px}x{cam.height_px}")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.WRONG_SIZE)
        if img.dtype != np.uint8:
            det = Detection(Status.BAD_FRAME, note=f"unsupported pixel type {img.dtype}")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)

        if self.params.reject_repeated_frames:
            prev, self._previous = self._previous, img
            if prev is not None and prev.shape == img.shape and _same_middle_row(img, prev) \
                    and np.array_equal(img[::8, ::8], prev[::8, ::8]) and np.array_equal(img, prev):
                det = Detection(Status.BAD_FRAME, note="same image as the previous frame (dropped by the grabber?)")
                return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)
        tr = self._track
        pred = None if tr.xy is None else tr.xy + tr.v * (1 + tr.coast)
        angle, sig_a = self._angle(img, encoder_angle_rad, pred)
        found = self._find(img, angle if math.isfinite(sig_a) else None, pred)
        if math.isfinite(sig_a):
            det, meas = measurement_from_detection(self.rig, found, angle, t_s, sig_a, self.params.sigma_inflation)
        else:   # no angle at all: the ball's height gives the position and the angle
            det, meas = measurement_without_angle(self.rig, found, t_s, self.params.sigma_inflation,
                                                  self.params.max_sigma_without_angle_m,
                                                  plausible_angle_rad=self.params.beam.max_angle_rad)
        self._update(found)
        return det, meas

    # --- steps ------------------------------------------------------------------------------
    def _angle(self, img: np.ndarray, encoder: float | None, pred) -> tuple[float, float]:
        src = self.rig.detection.beam_angle_source
        tr = self._track
        if src == "level":
            return 0.0, 0.0
        if src == "encoder" and encoder is not None and math.isfinite(encoder):
            return float(encoder), 0.0
        prior = tr.angle if tr.angle is not None else encoder
        res: BeamAngle = measure_beam_angle(
            img, self.rig, prior, exclude_xy=None if pred is None else (float(pred[0]), float(pred[1])),
            exclude_radius_px=2.0 * self.radius_px + 4, edge_offset_px=tr.edge_offset, params=self.params.beam)
        if not res.ok and prior is not None:
            res = measure_beam_angle(img, self.rig, None, params=self.params.beam)
        if res.ok:
            tr.angle, tr.angle_sigma, tr.edge_offset = res.angle_rad, res.sigma_rad, res.edge_offset_px
            tr.last_angle, tr.angle_age = res.angle_rad, 0
            return res.angle_rad, res.sigma_rad
        tr.angle = None
        tr.edge_offset = None
        if encoder is not None and math.isfinite(encoder):
            return float(encoder), 0.0
        # not measured: a recent angle still serves (the beam moves a few mrad a frame), with
        # a sigma that grows with its age; beyond that the position cannot be trusted
        tr.angle_age += 1
        if tr.last_angle is not None and tr.angle_age <= self.params.max_angle_age_frames:
            return tr.last_angle, self.params.angle_drift_rad * tr.angle_age
        return 0.0, math.nan

    def _band(self, angle: float | None) -> np.ndarray:
        """The ball-centre line's image at this angle, or over all angles (None: unknown)."""
        if angle is not None:
            return beam_segment_px(self.rig, angle, self.params.overshoot_m)
        if self._fan is None:
            self._fan = beam_fan_px(self.rig, self.params.beam.max_angle_rad, self.params.overshoot_m,
                                    0.5 * self.rig.detection.search_margin_px)
        return self._fan

    def _find(self, img: np.ndarray, angle: float | None, pred) -> Detection:
        rig, P = self.rig, self.params
        s = rig.detection
        r = self.radius_px
        margin = s.search_margin_px
        tr = self._track
        if pred is not None:
            # fast path: refine straight at the prediction
            if tr.coast == 0 and np.hypot(*tr.v) < 0.75 * r:
                up = ball_up(img, s.polarity)
                r_here = self.radius_at(float(pred[0]), float(pred[1]))
                fit = refine_disc(up, float(pred[0]), float(pred[1]), r_here,
                                  half_width_px=P.detector.refine_half_width_px, first_extra_px=2.0,
                                  radius_prior_px=r_here, radius_prior_sigma=P.detector.radius_prior_sigma,
                                  shape_px2=self.shape_at(float(pred[0]), float(pred[1])),
                                  iterations=2, edge_sigma_px=tr.edge_sigma)
                if (fit.ok and abs(fit.radius_px / r_here - 1) < P.detector.radius_tolerance
                        and fit.rays_used >= 0.5 * fit.rays_total
                        and math.hypot(fit.x_px - pred[0], fit.y_px - pred[1]) < 2.5
                        and fit.contrast >= 0.5 * tr.contrast
                        and abs(profile_radius(up, fit.x_px, fit.y_px, 0.5 * r_here, 1.5 * r_here)
                                / r_here - 1) < 0.5 * P.detector.radius_tolerance):
                    tr.edge_sigma = fit.edge_sigma_px
                    return detection_from_fit(fit, Status.OK, fit.rays_used / fit.rays_total,
                                              edge_bias_coeff=P.detector.edge_bias_coeff)
            seg = self._band(angle)     # only when the fast path failed
            gate = (P.gate_px or 1.5 * r + 6) * (1 + tr.coast)
            det = find_ball(img, s, radius_px=r, predicted_xy=(float(pred[0]), float(pred[1])),
                            gate_px=gate, beam_segment=seg, beam_margin_px=margin,
                            radius_at=self.radius_at, shape_at=self.shape_at, params=P.detector)
            if det.status is Status.OK:
                return det
        if pred is None:
            seg = self._band(angle)
        m = margin + 2 * r + 2
        x0, y0 = np.floor(seg.reshape(-1, 2).min(axis=0) - m).astype(int)
        x1, y1 = np.ceil(seg.reshape(-1, 2).max(axis=0) + m).astype(int) + 1
        return find_ball(img, s, radius_px=r, region=(x0, y0, x1, y1), beam_segment=seg,
                         beam_margin_px=margin, radius_at=self.radius_at, shape_at=self.shape_at, params=P.detector)

    def _update(self, det: Detection) -> None:
        tr = self._track
        if det.status in (Status.OK, Status.OUT_OF_RANGE):
            xy = np.array([det.x_px, det.y_px])
            if tr.xy is not None:
                v_new = (xy - tr.xy) / (1 + tr.coast)
                tr.v = 0.5 * tr.v + 0.5 * v_new if tr.coast == 0 else v_new
            else:
                tr.v = np.zeros(2)
            tr.xy, tr.radius, tr.coast = xy, det.radius_px, 0
            if math.isfinite(det.contrast):
                tr.contrast = det.contrast
        elif tr.xy is not None:
            tr.coast += 1
            if tr.coast > self.params.max_coast_frames or det.status is Status.AMBIGUOUS:
                self._track = _Track(angle=tr.angle, angle_sigma=tr.angle_sigma, edge_offset=tr.edge_offset,
                                     last_angle=tr.last_angle, angle_age=tr.angle_age)
