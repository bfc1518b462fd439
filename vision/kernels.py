"""Which implementation the vision's per-frame arithmetic runs: the compiled kernels or the
numpy reference.

What this module is for: the choice, made by whoever builds a sensor (``SensorParams.kernels``,
``PixelTrackerParams.kernels``) and in force while it measures a frame, and otherwise by
:func:`use_kernels` (tests, benchmarks). The functions that have a compiled twin
(``subpixel.refine_disc`` and ``profile_radius``, ``beam_angle``'s edge fit, ``measure``'s map,
``detector``'s candidate search) ask :func:`active_kernels` and take the compiled path when it
returns a module. The default is the reference: a function called on its own (the rig
calibration, a script) never imports numba. Not for the kernels themselves
(:mod:`vision.track_kernels`, :mod:`vision.search_kernels`).

The two agree to rounding (centres within 1e-9 px on rendered frames; see
``tests/vision/test_track_kernels.py`` for what differs and why).
"""
from __future__ import annotations

from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from calibration.compiled import KernelSet
from calibration.rig import Rig
from calibration.silhouette import rotation

#: the kernels of the tracking path and of the full-frame search (one module lists both)
TRACK_KERNELS = KernelSet("vision.track_kernels", "the vision's kernels")
KERNEL_CHOICES = ("compiled", "numpy")

_ACTIVE: ContextVar = ContextVar("vision_kernels", default=None)


def kernels_for(choice: str) -> ModuleType | None:
    """The kernel module for ``choice`` ("compiled": loaded, compiled on the first run of an
    install; "numpy": None)."""
    if choice not in KERNEL_CHOICES:
        raise ValueError(f"kernels: expected one of {KERNEL_CHOICES}, got {choice!r}")
    return TRACK_KERNELS.load() if choice == "compiled" else None


def active_kernels() -> ModuleType | None:
    """The compiled kernel module when the compiled path is in force here, else None."""
    return _ACTIVE.get()


def activate(module: ModuleType | None):
    """Put ``module`` (from :func:`kernels_for`) in force; returns the token for :func:`restore`
    (the sensors' per-frame form of :func:`use_kernels`, without a generator's overhead)."""
    return _ACTIVE.set(module)


def restore(token) -> None:
    _ACTIVE.reset(token)


@contextmanager
def use_kernels(choice: str):
    """``with use_kernels("compiled"): ...``: the compiled (or "numpy") path inside the block."""
    token = _ACTIVE.set(kernels_for(choice))
    try:
        yield
    finally:
        _ACTIVE.reset(token)


@dataclass(frozen=True)
class CameraArrays:
    """A rig's maps packed for the kernels (see ``vision.track_kernels``).

    Attributes
    ----------
    camera : (17,) float64
        fx, fy, cx, cy, has_distortion (0 or 1), OpenCV's k[0..11].
    H : (3, 3) float64
        ``rig.plane.H`` (undistorted pixels -> plane of the ball's centre).
    pose : (6,) float64
        has_pose, the rig's Z axis in the camera (R[:, 2]), the camera centre's rig Z, the ball's
        radius (calibration.silhouette.angular_radius2's constants).
    beam : (4,) float64
        pivot_from_left_m, length_m, volts at the left end, at the right end.
    """

    camera: np.ndarray
    H: np.ndarray
    pose: np.ndarray
    beam: np.ndarray


_CAMERA_CACHE: dict = {}


def camera_arrays(rig: Rig) -> CameraArrays | None:
    """The rig packed for the kernels (cached per rig), or None for a camera they do not model
    (a tilted sensor: distortion coefficients tau_x, tau_y)."""
    hit = _CAMERA_CACHE.get(id(rig))
    if hit is not None and hit[0] is rig:
        return hit[1]
    cam, pl = rig.camera, rig.plane
    d = np.zeros(14)
    dist = np.asarray(cam.dist_coeffs, dtype=np.float64).ravel()
    d[:len(dist)] = dist
    packed = None
    if not np.any(d[12:]):
        camera = np.concatenate([[cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px, float(np.any(dist))], d[:12]])
        pose = np.zeros(6)
        if pl.has_pose:
            R = rotation(tuple(pl.rvec_cam_rig))
            C = -R.T @ np.asarray(tuple(pl.t_cam_rig_m), dtype=np.float64)   # (as silhouette._depth_axis)
            pose[:] = 1.0, R[0, 2], R[1, 2], R[2, 2], C[2], rig.beam.ball_radius_m
        beam = np.array([rig.beam.pivot_from_left_m, rig.beam.length_m, rig.voltage.volts_at_left_V,
                         rig.voltage.volts_at_right_V], dtype=np.float64)
        packed = CameraArrays(camera, np.array(pl.H, dtype=np.float64), pose, beam)
    if len(_CAMERA_CACHE) > 16:
        _CAMERA_CACHE.clear()
    _CAMERA_CACHE[id(rig)] = (rig, packed)
    return packed


def compiled_calls(kern: ModuleType, names: tuple[str, ...], cache: dict) -> tuple:
    """The kernels ``names`` of ``kern`` as a fast path calls them (``vision.fast_track``,
    ``vision.fast_search``): the compiled entries of the vision's kernel set
    (``KernelSet.entry``: without the dispatcher's typing of their arguments, ~0.1 us a call; the
    callers make the arguments with the signatures' types, and their tests compare their results
    with the general path's), or ``kern``'s attributes for any other module. Kept in ``cache``
    (the caller's, keyed by the module's id and holding the module, so a new module is seen)."""
    hit = cache.get(id(kern))
    if hit is None or hit[0] is not kern:
        if TRACK_KERNELS.loaded and kern is TRACK_KERNELS.load():
            calls = tuple(TRACK_KERNELS.entry(n) for n in names)
        else:
            calls = tuple(getattr(kern, n) for n in names)
        hit = cache[id(kern)] = (kern, calls)
    return hit[1]


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` as a read-only array (the kernels take the reference's cached, read-only tables)."""
    if not a.flags.writeable:
        return a
    v = a.view()
    v.setflags(write=False)
    return v
