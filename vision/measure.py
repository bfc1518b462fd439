"""A detection (pixels) -> a measurement (metres from the left end, volts, sigma): pure maps.

:func:`measurement_from_detection`: with this frame's beam angle. The sphere's silhouette
centre is corrected to the projection of its centre (perspective makes them differ by up to a
few hundredths of a pixel, :mod:`calibration.silhouette`), undistorted, mapped into the plane
of the ball's centre by ``plane.plane_from_image``, and projected on the beam axis at the angle
(:func:`calibration.beam_map.plane_to_position`). ``sigma_m`` propagates the centre's
covariance through the local Jacobian of that map, plus the angle's share.

:func:`measurement_without_angle`: when the beam's angle is not measured, from the ball's
centre alone. The ball's centre rides at the height ``h`` above the beam's axis, which turns
about the pivot, so its distance from the pivot is ``sqrt(X^2 + Y^2 - h^2)`` whatever the
angle, and the angle follows (:func:`calibration.beam_map.plane_to_position_and_angle`).

Conditioning without the angle: ``dx/dX = X / x`` and ``dx/dY = Y / x`` (``x`` the distance
from the pivot), so near the pivot an error in the centre's height counts ``|Y| / |x|`` times:
at ``h = 18 mm``, x 1 at 18 mm from the pivot, x 9 at 2 mm. Closer still the map is not
linear: ``x^2 = X^2 + Y^2 - h^2`` is smooth, ``x`` its square root, so ``sigma_m`` is half the
spread of ``sqrt(x^2 +/- sigma(x^2))`` (the linear figure far from the pivot, ``sqrt(sigma(x^2))
/ 2`` at it); and where the other root (the ball on the other side of the pivot, the beam
turned the other way) also gives a believable angle, ``sigma_m >= |x|``. The centre's
covariance (the fit's; plus the edge model's bias when ``DetectorParams.edge_bias_coeff > 0``,
see :func:`vision.detector.detection_from_fit`) gets an isotropic floor of ``centre_bias_px``:
this map amplifies the error across the beam, where a lit sphere's shading biases the centre
by a few hundredths of a pixel even on a sharp edge. A position less certain than
``max_sigma_m`` is not given (status ``no_angle``).

Not for: finding the ball or measuring the beam (``detector``, ``beam_angle``), or tracking
over frames (``sensor``).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from calibration.beam_map import (
    ideal_to_plane,
    plane_to_image,
    plane_to_position,
    plane_to_position_and_angle,
    position_to_plane,
    position_to_voltage,
)
from calibration.rig import Rig
from calibration.silhouette import ball_centre_to_plane, silhouette_shift_px
from vision.kernels import active_kernels, camera_arrays
from vision.types import Detection, Measurement, Status

#: note of a measurement whose angle came from the ball's position
NOTE_ANGLE_FROM_BALL = "beam angle not measured in this frame: taken from the ball's height"


def measurement_from_detection(rig: Rig, det: Detection, beam_angle_rad: float, t_s: float,
                               sigma_angle_rad: float = 0.0, sigma_inflation: float = 1.0,
                               angle_source: str = "") -> tuple[Detection, Measurement]:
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
    angle_source : str
        Where the angle came from (``Measurement.beam_angle_source``).

    Returns
    -------
    (Detection, Measurement)
        The detection with ``beam_angle_rad`` and ``sigma_px`` (along the beam) filled in.
    """
    a = float(beam_angle_rad) if math.isfinite(beam_angle_rad) else 0.0
    if det.status is not Status.OK:
        return replace(det, beam_angle_rad=beam_angle_rad), Measurement(
            t_s, math.nan, math.nan, math.nan, det.status, beam_angle_rad, sigma_angle_rad, angle_source)
    kern = active_kernels()
    packed = camera_arrays(rig) if kern is not None else None
    if packed is not None:   # the same map in one kernel call (vision.track_kernels.measure)
        cxx, cxy, cyy = det.cov_px2
        p, v, out, sigma_m, sig_px = kern.measure(
            float(det.x_px), float(det.y_px), float(det.radius_px), float(cxx), float(cxy), float(cyy), a,
            float(sigma_angle_rad), float(sigma_inflation), packed.camera, packed.pose, packed.H, packed.beam)
        status = Status.OUT_OF_RANGE if out else Status.OK
        det2 = replace(det, beam_angle_rad=beam_angle_rad, sigma_px=sig_px,
                       note=det.note if status is Status.OK else "ball centre beyond the beam's ends")
        return det2, Measurement(t_s, p, v, sigma_m, status, beam_angle_rad, sigma_angle_rad, angle_source)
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
    return det2, Measurement(t_s, p, float(v[0]), sigma_m, status, beam_angle_rad, sigma_angle_rad, angle_source)


def measurement_without_angle(rig: Rig, det: Detection, t_s: float, sigma_inflation: float = 1.0,
                              max_sigma_m: float = 0.005, max_angle_rad: float = 0.6,
                              plausible_angle_rad: float = 0.35, centre_bias_px: float = 0.05
                              ) -> tuple[Detection, Measurement]:
    """Position, implied beam angle and sigma of a detection, without a beam angle.

    Parameters
    ----------
    rig, det, t_s, sigma_inflation
        As for :func:`measurement_from_detection`.
    max_sigma_m : float
        A position less certain than this (near the pivot) is not given: status ``no_angle``.
    max_angle_rad : float
        A centre implying a larger angle is nowhere the ball can be: status ``no_angle``.
    plausible_angle_rad : float
        The beam's range: the other root counts (in ``sigma_m``) when its angle is within it.
    centre_bias_px : float
        Floor of the centre's standard deviation, pixels (see the module docstring).

    Returns
    -------
    (Detection, Measurement)
        Status ok or out_of_range with ``beam_angle_rad`` the implied angle, the note
        :data:`NOTE_ANGLE_FROM_BALL`, and ``sigma_m`` from the centre's covariance through the
        map (``sigma_px`` along the beam); or ``no_angle`` (NaN position) with the reason.
    """
    if det.status is not Status.OK:
        return det, Measurement(t_s, math.nan, math.nan, math.nan, det.status)
    x, y, e = float(det.x_px), float(det.y_px), 0.5
    XY = ball_centre_to_plane(rig, np.array([[x, y], [x + e, y], [x - e, y], [x, y + e], [x, y - e]]),
                           det.radius_px)
    pos, ang = plane_to_position_and_angle(rig, XY[:1], max_angle_rad)
    p, a = float(pos[0]), float(ang[0])
    if not (math.isfinite(p) and math.isfinite(a)):
        return _no_angle(det, t_s, "beam angle not measured, and the ball's centre fits no beam angle")
    # d(X, Y)/d(pixel) by central differences (the plane map is smooth), then the gradient of
    # x^2 = X^2 + Y^2 - h^2: 2 (X, Y)
    J = np.column_stack([(XY[1] - XY[2]) / (2 * e), (XY[3] - XY[4]) / (2 * e)])   # (2, 2)
    cxx, cxy, cyy = (v * sigma_inflation ** 2 for v in det.cov_px2)
    C = np.array([[cxx, cxy], [cxy, cyy]])
    g2 = 2.0 * XY[0] @ J                              # d(x^2)/d pixel, m^2/px
    Cf = C.copy()
    for i in (0, 1):                                  # (a floor on each axis' variance)
        Cf[i, i] = max(Cf[i, i], centre_bias_px ** 2)
    var2 = float(g2 @ Cf @ g2)
    sigma_m = _root_spread(float(XY[0] @ XY[0]) - rig.beam.ball_centre_height_m ** 2, var2)
    xp = p - rig.beam.pivot_from_left_m
    if abs(_other_root_angle(rig, XY[0], xp)) <= plausible_angle_rad:
        sigma_m = max(sigma_m, abs(xp))               # (the ball may be on the other side)
    if not sigma_m <= max_sigma_m:
        return _no_angle(det, t_s, f"beam angle not measured, and the ball's height gives the position only "
                                   f"to {1e3 * sigma_m:.1f} mm here (near the pivot)")
    # along-beam pixel direction: that of the beam's image at the implied angle
    t = plane_to_image(rig, position_to_plane(rig, np.array([p - 0.005, p + 0.005]), a))
    d = t[1] - t[0]
    d = d / max(float(np.hypot(*d)), 1e-300)
    sig_px = math.sqrt(max(float(d @ C @ d), 0.0)) if np.all(np.isfinite(C)) else math.nan
    v, out = position_to_voltage(rig, np.array([p]))
    status = Status.OUT_OF_RANGE if bool(out[0]) else Status.OK
    note = NOTE_ANGLE_FROM_BALL if status is Status.OK else "ball centre beyond the beam's ends"
    det2 = replace(det, status=status, beam_angle_rad=a, sigma_px=sig_px, note=note)
    return det2, Measurement(t_s, p, float(v[0]), sigma_m, status, a, math.nan, "ball")


def _root_spread(x2: float, var_x2: float) -> float:
    """Half the spread of ``sqrt(x2 +/- sigma)``, sigma = sqrt(var_x2) (NaN if not finite).

    A slightly negative ``x2`` (the centre measured a little closer to the pivot than ``h``:
    the position is the pivot's) counts as 0, so the spread is never 0 there.
    """
    if not (math.isfinite(x2) and math.isfinite(var_x2) and var_x2 >= 0):
        return math.nan
    sd = math.sqrt(var_x2)
    x2 = max(x2, 0.0)
    return 0.5 * (math.sqrt(max(x2 + sd, 0.0)) - math.sqrt(max(x2 - sd, 0.0)))


def _other_root_angle(rig: Rig, XY: np.ndarray, x_m: float) -> float:
    """The beam angle of the other solution (distance ``-x`` from the pivot) for centre ``XY``."""
    h = rig.beam.ball_centre_height_m
    a = math.atan2(h, -x_m) - math.atan2(float(XY[1]), float(XY[0]))
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _no_angle(det: Detection, t_s: float, note: str) -> tuple[Detection, Measurement]:
    return (replace(det, status=Status.NO_ANGLE, note=note),
            Measurement(t_s, math.nan, math.nan, math.nan, Status.NO_ANGLE))
