"""The ball's image: where a sphere's silhouette is centred, how large and what shape it is.

A sphere of radius ``rho`` whose centre is ``D`` from the camera along a ray at ``theta`` off
the optical axis (angular radius ``beta``, ``sin beta = rho / D``) projects to an ellipse:

* its centre lies ``(rho / D)^2 (1 + |u|^2)`` further from the principal point than the
  projection of the sphere's centre (``u`` the normalised image coordinate): a few hundredths
  of a pixel on a rig, removed before the plane homography (:func:`silhouette_shift_px`,
  :func:`ball_centre_to_plane`);
* its semi-axes, in normalised coordinates, are ``a = sin(beta) cos(beta) / (cos^2 theta -
  sin^2 beta)`` (radial) and ``b = sin(beta) / sqrt(cos^2 theta - sin^2 beta)`` (tangential);
  the lens's local Jacobian maps it into distorted pixels (:func:`silhouette_px2`,
  :func:`silhouette_table_px2`, :class:`SilhouetteTable`).

``D`` comes from the rig's pose (the pixel's ray meets the plane of the ball's centre); without
a pose the apparent radius stands in for ``rho / D``. Pure functions of a
:class:`calibration.rig.Rig`, plus one lazily filled look-up table for the per-frame path.

Not for: finding the ball in an image (``vision``).
"""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from calibration.beam_map import ideal_to_plane, plane_to_image, position_to_plane
from calibration.rig import Rig


@lru_cache(maxsize=16)
def rotation(rvec: tuple) -> np.ndarray:
    """Rotation matrix of an OpenCV rotation vector (cached: the rig's pose does not change)."""
    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))
    R.setflags(write=False)
    return R


@lru_cache(maxsize=16)
def _depth_axis(rvec: tuple, tvec: tuple) -> tuple[float, float, float, float]:
    """The rig's Z axis in camera coordinates (third column of R) and the camera centre's
    rig Z, metres (cached). A unit ray ``d`` (camera frame) meets the plane Z = 0 at the
    distance ``D = -C_z / (R^T d)_z``."""
    R = rotation(rvec)
    C = -R.T @ np.asarray(tvec, dtype=np.float64)
    return float(R[0, 2]), float(R[1, 2]), float(R[2, 2]), float(C[2])


def ray_depth_m(rig: Rig, un: np.ndarray) -> np.ndarray:
    """Distance from the camera centre along the rays of normalised image points to the plane
    of the ball's centre, metres (NaN where a ray is parallel to it; needs the rig's pose).

    Parameters
    ----------
    rig : Rig
    un : (N, 2) float array
        Normalised (undistorted, ``(x - cx) / fx``) image coordinates.

    Returns
    -------
    (N,) float64 array
    """
    pl = rig.plane
    R = rotation(tuple(pl.rvec_cam_rig))
    C = -R.T @ np.asarray(pl.t_cam_rig_m, dtype=np.float64)
    un = np.asarray(un, dtype=np.float64).reshape(-1, 2)
    d = np.column_stack([un, np.ones(len(un))])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    dz = d @ R[:, 2]                              # rig Z of the unit rays: (R^T d)_z
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(dz) > 1e-12, -C[2] / dz, np.nan)


def angular_radius2(rig: Rig, u0: float, u1: float, radius_px: float) -> float:
    """``(rho / D)^2`` for the ball seen along normalised direction ``(u0, u1)``: ``D`` from the
    rig's pose (the ray meets the plane of the ball's centre), else from the apparent radius.
    Scalar: the per-frame map calls it once (the same formula as :func:`ray_depth_m`)."""
    pl = rig.plane
    if pl.has_pose:
        r0, r1, r2, c2 = _depth_axis(tuple(pl.rvec_cam_rig), tuple(pl.t_cam_rig_m))
        dz = (r0 * u0 + r1 * u1 + r2) / math.sqrt(u0 * u0 + u1 * u1 + 1.0)  # rig Z of the unit ray
        if abs(dz) > 1e-9:
            D = -c2 / dz
            if D > 0:
                return (rig.beam.ball_radius_m / D) ** 2
    if math.isfinite(radius_px):
        return (radius_px / rig.camera.fx_px) ** 2
    return 0.0


def silhouette_shift_px(rig: Rig, ux: float, uy: float, radius_px: float) -> tuple[float, float]:
    """Undistorted silhouette centre ``(ux, uy)`` -> the shift (px) onto the projection of the
    sphere's centre."""
    cam = rig.camera
    u0, u1 = (ux - cam.cx_px) / cam.fx_px, (uy - cam.cy_px) / cam.fy_px
    k = 1.0 - angular_radius2(rig, u0, u1, radius_px) * (1.0 + u0 * u0 + u1 * u1)
    return cam.cx_px + k * u0 * cam.fx_px - ux, cam.cy_px + k * u1 * cam.fy_px - uy


def ball_centre_to_plane(rig: Rig, xy_px: np.ndarray, radius_px: float = math.nan) -> np.ndarray:
    """Image points of a ball's silhouette centre -> its centre in the plane (X, Y), metres.

    Undistorted, shifted onto the projection of the sphere's centre
    (:func:`silhouette_shift_px`), through the plane homography.

    Parameters
    ----------
    rig : Rig
    xy_px : (N, 2) float array
        Silhouette centres, distorted pixels.
    radius_px : float
        The ball's apparent radius (only used when the rig has no pose, for ``rho / D``).

    Returns
    -------
    (N, 2) float64 array, metres, in the plane of the ball's centre
    """
    und = rig.camera.undistort_px(np.asarray(xy_px, dtype=np.float64).reshape(-1, 2)).tolist()
    H = rig.plane.H.tolist()
    out = []
    for ux, uy in und:
        sx, sy = silhouette_shift_px(rig, ux, uy, radius_px)
        out.append(ideal_to_plane(H, ux + sx, uy + sy))
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def expected_radius_px(rig: Rig, position_m: float | None = None, beam_angle_rad: float = 0.0) -> float:
    """Apparent ball radius: ``detection.ball_radius_px`` or, when 0, from the geometry (the
    mean of the ball's horizontal and vertical diameters through the plane map, at
    ``position_m``; default the pivot; times ``detection.silhouette_scale``)."""
    if rig.detection.ball_radius_px > 0:
        return rig.detection.ball_radius_px
    p = rig.beam.pivot_from_left_m if position_m is None else position_m
    XY = position_to_plane(rig, np.array([p]), beam_angle_rad)
    rho = rig.beam.ball_radius_m
    pts = plane_to_image(rig, np.vstack([XY - [[rho, 0]], XY + [[rho, 0]], XY - [[0, rho]], XY + [[0, rho]]]))
    return (0.25 * rig.detection.silhouette_scale
            * (np.linalg.norm(pts[1] - pts[0]) + np.linalg.norm(pts[3] - pts[2])))


def silhouette_conics_px2(rig: Rig, xy_px: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The ball's expected silhouette at distorted image points, as conics (see the module
    docstring): ``S = M M^T`` with ``M`` the map from the unit circle, in pixels^2.

    Parameters
    ----------
    rig : Rig
    xy_px : (N, 2) float array
        Where the silhouette is centred, distorted pixels.

    Returns
    -------
    (S, radius) : (N, 2, 2) and (N,) float64 arrays, or None without a pose
        NaN where the silhouette is undefined (the ray misses the plane, or the camera is
        inside the sphere); ``radius`` is the mean semi-axis, pixels. Both scaled by
        ``rig.detection.silhouette_scale`` (the outline the detector sees).
    """
    cam, pl = rig.camera, rig.plane
    if not pl.has_pose:
        return None
    und = cam.undistort_px(np.asarray(xy_px, dtype=np.float64).reshape(-1, 2))
    un = np.column_stack([(und[:, 0] - cam.cx_px) / cam.fx_px, (und[:, 1] - cam.cy_px) / cam.fy_px])
    D = ray_depth_m(rig, un)
    rho = rig.beam.ball_radius_m
    with np.errstate(all="ignore"):
        sb = rho / D
        cb = np.sqrt(1 - sb * sb)
        c2 = 1.0 / (1.0 + (un * un).sum(axis=1))          # cos^2 theta
        den = c2 - sb * sb
        a, b = sb * cb / den, sb / np.sqrt(den)
        bad = ~np.isfinite(D) | (D <= rho) | ~(den > 0)
        nrm = np.hypot(un[:, 0], un[:, 1])
        small = nrm <= 1e-12
        ur = np.where(small[:, None], [1.0, 0.0], un / np.where(small, 1.0, nrm)[:, None])
    ut = np.column_stack([-ur[:, 1], ur[:, 0]])
    M = np.stack([a[:, None] * ur, b[:, None] * ut], axis=-1)        # (N, 2, 2), columns a ur, b ut
    M = M * np.array([cam.fx_px, cam.fy_px])[None, :, None]          # ideal pixels
    if cam.has_distortion:
        M = cam.distortion_jacobian(und) @ M
    S = M @ np.swapaxes(M, 1, 2)
    S[bad] = np.nan
    ev = np.linalg.eigvalsh(np.where(bad[:, None, None], np.eye(2), S))
    rad = 0.5 * (np.sqrt(np.maximum(ev[:, 0], 0.0)) + np.sqrt(np.maximum(ev[:, 1], 0.0)))
    rad[bad] = np.nan
    k = float(rig.detection.silhouette_scale)
    if k != 1.0:                 # the outline the detector sees (DetectionSettings)
        S, rad = S * (k * k), rad * k
    return S, rad


def silhouette_px2(rig: Rig, x_px: float, y_px: float) -> np.ndarray | None:
    """The ball's expected silhouette centred near (x, y) as a conic ``S`` (2, 2), pixels^2, or
    None (no pose, or undefined there): :func:`silhouette_conics_px2` at one point."""
    res = silhouette_conics_px2(rig, np.array([[x_px, y_px]], dtype=np.float64))
    if res is None or not np.all(np.isfinite(res[0][0])):
        return None
    return res[0][0]


def silhouette_table_px2(rig: Rig, step_px: float = 4.0, rows: slice | None = None
                         ) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`silhouette_conics_px2` at every point of a ``step_px`` grid over the image.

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
        undefined); ``radius`` its mean semi-axis, pixels.
    """
    cam = rig.camera
    if not rig.plane.has_pose:
        return None
    nx = int(math.ceil((cam.width_px - 1) / step_px)) + 2
    ny = int(math.ceil((cam.height_px - 1) / step_px)) + 2
    jj = np.arange(ny)[rows if rows is not None else slice(None)]
    gx, gy = np.meshgrid(step_px * np.arange(nx), step_px * jj)
    S, rad = silhouette_conics_px2(rig, np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float64))
    return S.reshape(len(jj), nx, 2, 2), rad.reshape(len(jj), nx)


class SilhouetteTable:
    """The expected silhouette (conic and mean radius) at any image point, on a 4 px grid.

    Inside the image the grid is filled a band of 8 grid rows (32 px) at a time, when first
    needed (:func:`silhouette_table_px2`): the ball stays near the beam, so a run computes a
    few bands, not the whole image. Outside it, points are computed one by one and cached.
    Without a pose there is no conic and the radius is ``fallback_radius_px``.

    Parameters
    ----------
    rig : Rig
    fallback_radius_px : float
        The radius where the geometry gives none (no pose, undefined silhouette).
    """

    STEP_PX = 4.0
    _BAND_ROWS = 8
    _MAX_OUTSIDE = 20000

    def __init__(self, rig: Rig, fallback_radius_px: float):
        self.rig = rig
        self.fallback_radius_px = float(fallback_radius_px)
        self.has_pose = rig.plane.has_pose
        self._outside: dict[tuple[int, int], np.ndarray | None] = {}
        self._table = None
        self._terms: dict[tuple[int, int], tuple[float, tuple[float, float, float] | None]] = {}

    def expected_at(self, x_px: float, y_px: float) -> tuple[float, np.ndarray | None]:
        """(:meth:`radius_at`, :meth:`shape_at`) at an image point, from one look-up of the grid
        where the point is on it."""
        hit = self._table_at(x_px, y_px) if self.has_pose else None
        if hit is not None:
            return (hit[1] if hit[0] is not None else self.fallback_radius_px), hit[0]
        return self.radius_at(x_px, y_px), self.shape_at(x_px, y_px)

    def expected_terms_at(self, x_px: float, y_px: float) -> tuple[float, tuple[float, float, float] | None]:
        """:meth:`expected_at` with the conic as its terms ``(S[0, 0], S[0, 1], S[1, 1])`` (None
        where there is none), cached per grid cell (both depend only on the cell): the tracked
        frame's fast path asks for them every frame, where the grid's look-up, the conic's copy
        and its conversion to floats cost several microseconds."""
        if not self.has_pose:
            return self.fallback_radius_px, None
        key = None
        if math.isfinite(x_px) and math.isfinite(y_px):
            step = self.STEP_PX
            key = (int(round(x_px / step)), int(round(y_px / step)))
            hit = self._terms.get(key)
            if hit is not None:
                return hit
        r, S = self.expected_at(x_px, y_px)
        terms = None
        if S is not None:
            (sa, sb), (_, sd) = S.tolist()
            terms = (sa, sb, sd)
        out = (r, terms)
        if key is not None:
            if len(self._terms) > self._MAX_OUTSIDE:
                self._terms.clear()
            self._terms[key] = out
        return out

    def radius_at(self, x_px: float, y_px: float) -> float:
        """Expected apparent (mean) radius at an image point, pixels."""
        if self.has_pose:
            hit = self._table_at(x_px, y_px)
            if hit is not None:
                return hit[1] if hit[0] is not None else self.fallback_radius_px
        S = self.shape_at(x_px, y_px)
        if S is not None:
            ev = np.linalg.eigvalsh(S)
            return float(0.5 * (math.sqrt(max(ev[0], 0.0)) + math.sqrt(max(ev[1], 0.0))))
        return self.fallback_radius_px

    def shape_at(self, x_px: float, y_px: float) -> np.ndarray | None:
        """Expected silhouette conic at an image point (None without a pose or where undefined)."""
        if not self.has_pose:
            return None
        hit = self._table_at(x_px, y_px)
        if hit is not None:
            return hit[0]
        step = self.STEP_PX
        key = (int(round(x_px / step)), int(round(y_px / step)))
        if key not in self._outside:
            if len(self._outside) > self._MAX_OUTSIDE:
                self._outside.clear()
            self._outside[key] = silhouette_px2(self.rig, step * key[0], step * key[1])
        return self._outside[key]

    def _table_at(self, x_px: float, y_px: float) -> tuple[np.ndarray | None, float] | None:
        """(conic or None, radius) from the grid, or None outside the image's grid."""
        if not (math.isfinite(x_px) and math.isfinite(y_px)):
            return None
        step, band = self.STEP_PX, self._BAND_ROWS
        i, j = int(round(x_px / step)), int(round(y_px / step))
        if self._table is None:
            cam = self.rig.camera
            nx = int(math.ceil((cam.width_px - 1) / step)) + 2
            ny = int(math.ceil((cam.height_px - 1) / step)) + 2
            self._table = (np.full((ny, nx, 2, 2), np.nan), np.full((ny, nx), np.nan),
                           np.zeros((ny, nx), bool), np.zeros((ny + band - 1) // band, bool))
        S, rad, ok, done = self._table
        if not (0 <= j < S.shape[0] and 0 <= i < S.shape[1]):
            return None
        b = j // band
        if not done[b]:
            rows = slice(band * b, min(band * b + band, S.shape[0]))
            Sb, rb = silhouette_table_px2(self.rig, step, rows)
            S[rows], rad[rows] = Sb, rb
            ok[rows] = np.isfinite(Sb).all(axis=(2, 3))
            done[b] = True
        return (S[j, i].copy() if ok[j, i] else None), float(rad[j, i])
