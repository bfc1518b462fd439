"""Frames of the ball and beam rendered from the plant's state, with exact ground truth.

Pixel convention (as everywhere in ballbeam, see :mod:`vision.types`): ``(x, y)``, x right, y
down, origin at the *centre* of pixel (0, 0); pixel (i, j) covers ``[i-0.5, i+0.5] x [j-0.5, j+0.5]``.

Ground truth
------------
``x_px, y_px`` is the projection of the ball's 3D centre through the rig's pose and lens
(``cv2.projectPoints``): ``position_to_plane(rig, position_m, beam_angle_rad)`` at Z = 0. That is
what :func:`calibration.beam_map.image_to_plane` inverts, so truth -> plane -> position is exact.
The sphere's *silhouette* is an ellipse whose centre lies radially outward from the projected
centre: in normalised coordinates by the factor ``Z^2 / (Z^2 - R^2)`` (Z: the centre's depth in
the camera), i.e. by ``|m| * R^2 / (Z^2 - R^2)`` with ``m`` the projected centre. For the default
rig (Z ~ 1.3 m, R = 0.02 m) that is 2.4e-4 times the distance from the principal point, 0 on
the optical axis; the lens then bends the ellipse a little. Together: at most 0.05 px along the
default rig's beam (``vision.synthetic.scene.perspective_offset_px``: 0.044 px at the left end,
0.047 px at the right, level beam). ``ellipse_x_px, ellipse_y_px`` report the centroid of
the distorted silhouette (:func:`vision.synthetic.scene.silhouette_centroid_px`, with
``silhouette_truth=True``), so a detector can be scored against either.

How a frame is made (and why it is fast)
---------------------------------------
* The static scene (wall, table, stand) is rendered once as linear radiance, with the lens
  falloff and the fixed-pattern gain folded in, and turned into output level and noise std maps
  (cached per lamp level).
* Every frame, only the pixels near the beam and the ball are computed from the scene: the beam
  in a strip of ~24 rows per column, from its projected edges (exact 1-D box coverage across
  each edge: anti-aliased); the ball in a small rectangle, by casting each pixel's ray (lens
  distortion included, precomputed) against the sphere: exact silhouette, anti-aliased by the
  signed distance to the limb, Lambert shading from the two lamps and a Blinn-Phong highlight.
  Every pixel then gets ``round(level + sigma * z)`` in fixed point, with the static level and
  noise std or those of its computed radiance, and ``z`` a fresh normal of this frame (or, as
  an option, a window of a noise bank; see :mod:`vision.synthetic.noise`).
* Two implementations of the same arithmetic (``kernels=``): the compiled kernels
  (:mod:`vision.synthetic.render_kernels`, numba; the default, 0.24-0.27 ms a VGA frame on this
  project's 2-core machine with the raster pass on both cores, 0.37-0.40 ms on one,
  ``benchmarks/bench_render.py``) and the numpy reference
  (:mod:`vision.synthetic.draw_numpy`, ~8 ms). They give the same frames (tested: identical
  over faults, blur and photometry variants) and the same ground truth, which is computed once,
  here, for both.
* Motion blur: the exposure is sampled at ``n`` sub-instants centred on the mid-exposure time
  stamp (state extrapolated with its velocities), ``n`` chosen so that successive sub-positions
  (of the ball, of the beam's ends) are at most half an edge ramp apart (w/2: 0.5 px without
  lens blur, 1 px with the default), up to 24 sub-instants for the ball and 12 for the beam
  (streaks beyond 24 w / 12 w px are sampled more coarsely); coverages and radiances are averaged over them. Streaks
  shorter than 0.3 w (ball) / 0.4 w (beam ends) are drawn at the mid-exposure instant: they
  would widen the edge ramp by < 10 % of its variance. Sampling never moves a streak's centre.
  Where a moving ball meets a moving front face the product of time averages stands for the
  average of products.
* Lamp dimming and flicker change the static scene's light: each new lamp level costs one
  full-frame tone/noise computation (~10-20 ms; the last four levels are cached), so
  flickering frames are slow. ImageFaults are not on the fast path.
* Lens blur (``Photometry.psf_sigma_px``): a Gaussian on the static scene; on the ball's and
  beam's edges a linear coverage ramp of integer width w with the Gaussian's variance (w = 2 px
  by default), which keeps every edge's integral in place.
* Not modelled: rolling shutter, colour, shadows, the beam's end faces' own shading.
* The beam's end faces are cut by straight image lines through their projected corners.

Not for: detection, calibration, or simulating dynamics (``control_loop``).
"""
from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import cv2
import numpy as np

from calibration.camera_model import distort_normalised
from calibration.rig import Rig
from vision.synthetic import faults as _faults
from vision.synthetic.background import lens_falloff, static_radiance
from vision.synthetic.faults import ImageFaults
from calibration.compiled import KernelSet
from vision.synthetic.draw_compiled import CompiledDrawing
from vision.synthetic.draw_numpy import NumpyDrawing
from vision.synthetic.noise import NoiseBank, frame_key, to_fixed
from vision.synthetic.photometry import Photometry, ToneTable, noise_sigma_dn, tone
from vision.synthetic.scene import (
    SceneParams,
    default_rig,
    lamp_norm,
    pixel_rays,
    rig_pose,
    silhouette_centroid_px,
)

__all__ = ["Renderer", "SceneState", "GroundTruth", "Photometry", "ImageFaults", "SceneParams", "default_rig"]


@dataclass(frozen=True)
class SceneState:
    """The plant's state at mid-exposure.

    Attributes
    ----------
    t_s : float
        Mid-exposure time stamp, seconds.
    position_m : float
        Ball centre's distance from the beam's left end along the axis, metres. Positions
        beyond the ends are drawn as if the beam went on (the plant should stop the ball).
    beam_angle_rad : float
        Positive when the right end is down (the paper's alpha).
    velocity_mps, beam_rate_radps : float
        Rates, for the motion blur over the exposure.
    """

    t_s: float
    position_m: float
    beam_angle_rad: float
    velocity_mps: float = 0.0
    beam_rate_radps: float = 0.0


@dataclass(frozen=True)
class GroundTruth:
    """What the renderer knows exactly about one frame.

    Attributes
    ----------
    t_s, position_m, beam_angle_rad : float
        The state at mid-exposure.
    x_px, y_px : float
        Projection of the ball's 3D centre (distorted pixels, see the module docstring).
    ball_visible : bool
        The ball is present, its centre projects inside the image, and at most half of its
        disc is occluded (``visible_fraction >= 0.5``).
    radius_px : float
        Apparent radius: the minor semi-axis of the pinhole silhouette, ``f R / sqrt(Z^2 - R^2)``
        (Z: the centre's depth in the camera; the lens's local scale is not applied, it shrinks
        the radius by ~1 % in the image corners of the default rig).
    ellipse_x_px, ellipse_y_px : float
        Area centroid of the sphere's silhouette in the distorted image (NaN unless the renderer
        was made with ``silhouette_truth=True``); see the module docstring.
    visible_fraction : float
        Fraction of the disc not hidden by an occluder (the beam's front rail, which always
        hides the ball's bottom ~2 mm, is not counted).
    blur_px : float
        Length of the ball's motion streak over the exposure, pixels (its speed in the plane
        times ``f / depth``: foreshortening and the lens are neglected).
    frame_fault : str
        "ok", "dropped", or "corrupt:<kind>".
    lamp_factor : float
        The lamps' mean light over the exposure (faults: dimming, flicker).
    """

    t_s: float
    position_m: float
    beam_angle_rad: float
    x_px: float
    y_px: float
    ball_visible: bool
    radius_px: float
    ellipse_x_px: float = float("nan")
    ellipse_y_px: float = float("nan")
    visible_fraction: float = 1.0
    blur_px: float = 0.0
    frame_fault: str = "ok"
    lamp_factor: float = 1.0


_NO_FAULTS = ImageFaults()

KERNELS = KernelSet("vision.synthetic.render_kernels", "the renderer's kernels")
KERNEL_CHOICES = ("compiled", "numpy")
NOISE_SOURCES = ("fresh", "bank")


@dataclass
class _Static:
    E: np.ndarray         # (H, W) float32 radiance after falloff and fixed pattern
    level_q: np.ndarray   # (H, W) uint16 noise-free output level, 1/256 DN
    sigma_q: np.ndarray   # (H, W) uint16 noise std, 1/256 DN


class Renderer(NumpyDrawing, CompiledDrawing):
    """Render frames of a rig (see the module docstring for conventions and method).

    Parameters
    ----------
    rig : calibration.rig.Rig
        Must carry its pose (``plane.rvec_cam_rig``, ``plane.t_cam_rig_m``).
    photometry : Photometry
    rng : numpy.random.Generator or None
        Source of all randomness: the background texture and the fixed pattern at construction
        (and the noise bank, if chosen); the noise key (or bank offset) and fault details per
        frame. Same seed, same frames. None: ``numpy.random.default_rng(0)``.
    scene : SceneParams
    silhouette_truth : bool
        Also compute the silhouette's centroid (``GroundTruth.ellipse_x_px``/``ellipse_y_px``,
        ~0.1 ms a frame); otherwise those fields are NaN.
    kernels : {"compiled", "numpy"}
        "compiled": the numba kernels (``render_kernels``; numba is imported and the kernels
        compiled, or loaded from numba's cache, when the first such renderer is built);
        "numpy": the numpy reference (``draw_numpy``; ~1 ms a frame more). Same frames up to
        float rounding (see ``tests/synthetic/test_render_kernels.py``), same ground truth.
    noise_source : {"fresh", "bank"}
        "fresh": new normals every frame (:mod:`vision.synthetic.noise`); "bank": windows of
        one pre-drawn field (:class:`vision.synthetic.noise.NoiseBank`: frames are translates
        of each other's noise; for comparison).
    threads : int or None
        Compiled kernels only: threads for the frame's raster pass (the noise and the 8-bit
        output, in bands of rows; the same frame whatever the count). None: numba's thread count
        (the machine's cores unless ``NUMBA_NUM_THREADS`` or ``numba.set_num_threads`` says
        otherwise), at most 4, when numba runs on OpenMP or TBB, else 1
        (``render_kernels.default_bands``). 1: the frame in the calling thread (for processes
        that already share the cores, e.g. a sweep's workers).
    """

    def __init__(self, rig: Rig | None = None, photometry: Photometry = Photometry(),
                 rng: np.random.Generator | None = None, scene: SceneParams = SceneParams(),
                 silhouette_truth: bool = False, kernels: str = "compiled",
                 noise_source: str = "fresh", threads: int | None = None):
        if kernels not in KERNEL_CHOICES:
            raise ValueError(f"Renderer: kernels must be one of {KERNEL_CHOICES}, got {kernels!r}")
        if noise_source not in NOISE_SOURCES:
            raise ValueError(f"Renderer: noise_source must be one of {NOISE_SOURCES}, got {noise_source!r}")
        self.rig = rig if rig is not None else default_rig()
        self.silhouette_truth = silhouette_truth
        self.photometry = photometry
        self.scene = scene
        self.kernels = kernels
        self.noise_source = noise_source
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
            raise ValueError(f"Renderer: threads must be a positive integer or None, got {threads!r}")
        self.threads = threads
        self.rng = rng if rng is not None else np.random.default_rng(0)
        cam = self.rig.camera
        self.H, self.W = cam.height_px, cam.width_px
        R, t = rig_pose(self.rig)
        self._R, self._t = R, t
        self._R01t = tuple((float(R[i, 0]), float(R[i, 1]), float(t[i])) for i in range(3))
        self._tau_cache: dict = {}
        self.eye = -R.T @ t
        self._rvec = np.asarray(self.rig.plane.rvec_cam_rig, dtype=np.float64)
        self._tvec = np.asarray(self.rig.plane.t_cam_rig_m, dtype=np.float64)
        self._K, self._dist = cam.matrix, cam.dist_coeffs
        d = np.zeros(14)
        d[:len(self._dist)] = self._dist
        self._pose_f = tuple(float(v) for v in np.concatenate([R.ravel(), t]))
        # OpenCV order: k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 (tau_x, tau_y: not in the scalar path)
        self._lens = None if np.any(d[12:]) else (
            float(cam.fx_px), float(cam.fy_px), float(cam.cx_px), float(cam.cy_px),
            *(float(v) for v in (d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9], d[10], d[11])))
        self._lens_k = None if self._lens is None else self._lens[4:]
        rays_cam = pixel_rays(cam)
        rays_rig = rays_cam @ R                      # D_rig = R^T D_cam for row vectors
        rays_rig /= np.linalg.norm(rays_rig, axis=-1, keepdims=True)
        self._Dx = np.ascontiguousarray(rays_rig[..., 0], dtype=np.float32)
        self._Dy = np.ascontiguousarray(rays_rig[..., 1], dtype=np.float32)
        self._Dz = np.ascontiguousarray(rays_rig[..., 2], dtype=np.float32)
        self._D3 = np.stack([self._Dx, self._Dy, self._Dz])
        self.f_px = 0.5 * (cam.fx_px + cam.fy_px)
        # one seed for the textures (the ambient and lamp parts must share them), then children
        tex_seed = int(self.rng.integers(0, 2**63 - 1))
        fp_rng, nb_rng = self.rng.spawn(2)
        self._E_amb, self._E_lamp = static_radiance(self.rig, scene, rays_rig, self.eye,
                                                    np.random.default_rng(tex_seed))
        self._cos4 = lens_falloff(rays_cam, 1.0)
        self._fixed_pattern = fp_rng.standard_normal((self.H, self.W), dtype=np.float32)
        self._bank = NoiseBank(self.H, self.W, nb_rng) if noise_source == "bank" else None
        self._previous: np.ndarray | None = None
        self._cols = np.arange(self.W, dtype=np.float32)
        # beam polyline parameter: beyond the ends too, the end cut is done by the end lines
        b = self.rig.beam
        self._u0 = -b.pivot_from_left_m
        self._u1 = b.length_m - b.pivot_from_left_m
        self._u_line = np.linspace(self._u0 - 0.04, self._u1 + 0.04, 33)
        self._u_rad = np.linspace(self._u0, self._u1, 16)
        self._beam_pts = self._beam_points()
        self._arange = np.arange(max(self.H, self.W), dtype=np.intp)
        self._lamps = np.asarray(scene.lamps_rig_m, dtype=np.float64)
        self._lamp_w = np.asarray(scene.lamp_power, dtype=np.float64)
        self._lamp_norm = lamp_norm(scene)
        self._rad_a0, self._rad_da = -0.6, 0.002
        self._rad_front, self._rad_top = self._beam_irradiance(np.arange(601) * self._rad_da + self._rad_a0)
        self._set_photometry(photometry)

    def _project_point(self, X: float, Y: float, Z: float) -> tuple[float, float]:
        """One rig point through the pose and lens in scalar math: OpenCV's model in
        cv2.projectPoints' order of operations (agrees with it to ~1e-13 px; a few times faster
        for the handful of ball centres of a frame)."""
        (r00, r01, r02, r10, r11, r12, r20, r21, r22, t0, t1, t2) = self._pose_f
        fx, fy, cx, cy = self._lens[:4]
        xc = r00 * X + r01 * Y + r02 * Z + t0
        yc = r10 * X + r11 * Y + r12 * Z + t1
        zc = r20 * X + r21 * Y + r22 * Z + t2
        iz = 1.0 / zc if zc != 0.0 else 1.0
        xd, yd = distort_normalised(xc * iz, yc * iz, self._lens_k)
        return xd * fx + cx, yd * fy + cy

    def _project(self, pts: np.ndarray) -> np.ndarray:
        """cv2.projectPoints through the rig's pose and lens, (N, 3) or (N, 1, 3) metres ->
        (N, 1, 2) px."""
        return cv2.projectPoints(pts, self._rvec, self._tvec, self._K, self._dist)[0]

    def _set_photometry(self, photometry: Photometry) -> None:
        self.photometry = photometry
        V = 1.0 - photometry.lens_falloff * (1.0 - self._cos4)
        if photometry.prnu > 0:
            V = V * (1.0 + photometry.prnu * self._fixed_pattern)
        self._V = V.astype(np.float32)
        self._Vflat = self._V.ravel()
        self._tone = ToneTable(photometry)
        # The lens PSF on moving edges: the pixel's one-pixel coverage ramp becomes a linear
        # ramp of width w, with w = sqrt(1 + 12 sigma^2) (same variance) rounded to an integer:
        # only integer widths keep the sum over pixels of a sampled edge exactly in place
        # (w = 2 for sigma = 0.5, i.e. two half-pixel-shifted copies; w = 3 for sigma 0.82).
        self._ramp_w = float(max(1, round(np.sqrt(1.0 + 12.0 * photometry.psf_sigma_px ** 2))))
        self._iw = 1.0 / self._ramp_w
        self._static_cache: OrderedDict[float, _Static] = OrderedDict()
        self._static_key: float | None = None       # the last level asked for, and its maps
        self._static_last: _Static | None = None
        if self.kernels == "compiled":
            self._setup_compiled(KERNELS.load(), KERNELS.entry("frame"))
        # the static maps at the lamp's nominal level made now (~10 ms), not in the first frame
        self._static(1.0)

    def with_photometry(self, photometry: Photometry) -> "Renderer":
        """A renderer of the same scene (same background, fixed pattern, noise bank, random
        stream) with other sensor settings."""
        import copy

        other = copy.copy(self)
        other._set_photometry(photometry)
        return other

    # --- static part ------------------------------------------------------------------------
    def _static(self, lamp_factor: float) -> _Static:
        key = round(float(lamp_factor), 6)
        if key == self._static_key:
            # the common case, frame after frame at one lamp level: no dictionary work
            return self._static_last
        st = self._static_cache.get(key)
        if st is None:
            E = self._E_amb + key * self._E_lamp
            p = self.photometry
            if p.psf_sigma_px > 0:
                E = cv2.GaussianBlur(E, (0, 0), p.psf_sigma_px, borderType=cv2.BORDER_REFLECT)
            E = E * self._V
            st = _Static(E=E.astype(np.float32), level_q=to_fixed(tone(p, E)),
                         sigma_q=to_fixed(noise_sigma_dn(p, E)))
            self._static_cache[key] = st
            if len(self._static_cache) > 4:
                self._static_cache.popitem(last=False)
        else:
            self._static_cache.move_to_end(key)
        self._static_key, self._static_last = key, st
        return st

    # --- the frame ---------------------------------------------------------------------------
    def render(self, state: SceneState, faults: ImageFaults | None = None) -> tuple[np.ndarray, GroundTruth]:
        """Render one frame.

        Parameters
        ----------
        state : SceneState
            The plant's state at mid-exposure.
        faults : ImageFaults or None

        Returns
        -------
        image : (H, W) uint8 array
        truth : GroundTruth
        """
        fl = faults if faults is not None else _NO_FAULTS
        p = self.photometry
        T = p.exposure_s if p.motion_blur else 0.0
        # the same product as with the flicker's factor 1.0, without the call
        lamp = fl.lamp_level * (1.0 if fl.flicker_depth <= 0 else
                                _faults.flicker_factor(state.t_s, p.exposure_s, fl.flicker_depth, fl.mains_hz))
        st = self._static(lamp)
        blur_px, tau_b, tau_m = self._sub_instants(state, T)
        centres_all, proj, C_cam, radius_px = self._ball_geometry(state, tau_b)
        x_px, y_px = proj[0]
        ell = silhouette_centroid_px(self.rig.camera, np.array(C_cam), self.rig.beam.ball_radius_m) \
            if self.silhouette_truth else (float("nan"), float("nan"))
        angles = None
        if self.scene.draw_beam:
            if len(tau_m) == 1:
                # the one instant's angle in float64 scalars (what the array operations compute
                # element-wise), one array made instead of two operations
                angles = np.array([float(state.beam_angle_rad) + float(state.beam_rate_radps) * float(tau_m[0])])
            else:
                angles = state.beam_angle_rad + state.beam_rate_radps * tau_m
        noise = self._draw_noise()
        rect, centres, occ = self._dynamic_rect(fl, centres_all, proj, radius_px)
        if self.kernels == "compiled":
            img = self._frame_compiled(st, angles, rect, centres, lamp, noise, occ, fl)
        else:
            img = self._base_frame_numpy(st, noise)
            self._draw_dynamic_numpy(img, st, angles, rect, centres, lamp, noise, occ, fl)
        img, frame_fault = self._frame_faults(img, fl)
        inside = -0.5 <= x_px <= self.W - 0.5 and -0.5 <= y_px <= self.H - 0.5
        visible_fraction = 0.0 if fl.no_ball else 1.0 - fl.occlusion
        truth = GroundTruth(
            t_s=state.t_s, position_m=state.position_m, beam_angle_rad=state.beam_angle_rad,
            x_px=x_px, y_px=y_px, ball_visible=bool(inside and visible_fraction >= 0.5),
            radius_px=float(radius_px), ellipse_x_px=float(ell[0]), ellipse_y_px=float(ell[1]),
            visible_fraction=visible_fraction, blur_px=float(blur_px), frame_fault=frame_fault,
            lamp_factor=float(lamp),
        )
        return img, truth

    def _draw_noise(self) -> tuple[str, int, int, int]:
        """This frame's noise draw: (source, key, bank offset, bank sign); ("off", 0, 0, 0)
        without noise (no random number is drawn then)."""
        if not self.photometry.noise:
            return "off", 0, 0, 0
        if self._bank is not None:
            off, sign = self._bank.draw(self.rng)
            return "bank", 0, off, sign
        return "fresh", frame_key(self.rng), 0, 0

    # --- the steps of a frame -----------------------------------------------------------------
    def _sub_instants(self, state: SceneState, T: float) -> tuple[float, tuple, np.ndarray]:
        """The ball's motion streak (px) and the exposure's sub-instants for the ball (a tuple)
        and the beam (an array), s from mid-exposure (the state is extrapolated linearly from
        mid-exposure). Scalar math: this runs every frame, after the kernels have flushed the
        caches, where each numpy call on a 3-vector costs several microseconds."""
        b = self.rig.beam
        h = b.ball_centre_height_m
        x_mid = state.position_m - b.pivot_from_left_m
        moving = T > 0 and (state.velocity_mps != 0.0 or state.beam_rate_radps != 0.0)
        if moving:
            # image speed of the ball centre and of the beam's far end, px/s (depth ~ constant)
            (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._R01t
            depth = math.sqrt((a0 * x_mid + a1 * h + a2) ** 2 + (b0 * x_mid + b1 * h + b2) ** 2
                              + (c0 * x_mid + c1 * h + c2) ** 2)
            w = state.beam_rate_radps
            # centre velocity in the plane: (v + w h) along the axis, -w x' along the normal
            speed = math.hypot(state.velocity_mps + w * h, w * x_mid) * self.f_px / depth
            blur_px = speed * T
            # sub-instants at most half an edge ramp (w/2 px) apart; below 0.3 w of travel one
            # instant is enough: the streak would widen the edge profile by < 10 % of its
            # variance, and the sampling never moves its centre
            wr = self._ramp_w
            n_ball = int(min(math.ceil(blur_px / (0.5 * wr)) + 1, 24)) if blur_px > 0.3 * wr else 1
            beam_blur = abs(w) * T * max(-self._u0, self._u1) * self.f_px / depth
            n_beam = int(min(math.ceil(beam_blur / (0.5 * wr)) + 1, 12)) if beam_blur > 0.4 * wr else 1
        else:
            blur_px, n_ball, n_beam = 0.0, 1, 1
        return blur_px, self._taus(n_ball, T)[0], self._taus(n_beam, T)[1]

    def _taus(self, n: int, T: float) -> tuple[tuple, np.ndarray]:
        """n sub-instants centred on mid-exposure, s: (tuple, array) (cached)."""
        key = (n, T)
        taus = self._tau_cache.get(key)
        if taus is None:
            a = (np.arange(n) + 0.5) * (T / n) - T / 2
            taus = self._tau_cache[key] = (tuple(float(v) for v in a), a)
        return taus

    def _ball_geometry(self, state: SceneState, tau_b: tuple) -> tuple:
        """Ball centres in the rig frame ((n + 1, 3); index 0: mid-exposure, the truth; then the
        sub-instants), their projections (n + 1 (x, y) px tuples), the mid-exposure centre in the
        camera frame (3 floats) and the apparent radius."""
        b = self.rig.beam
        h, rad = b.ball_centre_height_m, b.ball_radius_m
        x_mid = state.position_m - b.pivot_from_left_m
        v, a, w = state.velocity_mps, state.beam_angle_rad, state.beam_rate_radps
        rows = []
        for tau in (0.0,) + tau_b:
            x, an = x_mid + v * tau, a + w * tau
            ca, sa = math.cos(an), math.sin(an)
            rows.append((x * ca + h * sa, -x * sa + h * ca, 0.0))
        centres_all = np.array(rows)
        if self._lens is not None and len(rows) <= 6:
            # a sub-instant at mid-exposure (one sub-instant: tau = 0) has the mid centre's
            # coordinates: its projection is the same numbers, computed once
            p0 = self._project_point(*rows[0])
            proj = [p0] + [p0 if c == rows[0] else self._project_point(*c) for c in rows[1:]]
        else:
            proj = [tuple(p) for p in self._project(centres_all).reshape(-1, 2).tolist()]
        cx, cy, _ = rows[0]
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._R01t
        C_cam = (a0 * cx + a1 * cy + a2, b0 * cx + b1 * cy + b2, c0 * cx + c1 * cy + c2)
        # the pinhole silhouette's minor semi-axis: f R / sqrt(Z^2 - R^2) with Z the centre's
        # depth (with the distance |C| instead it would be 6 % short at the beam's ends)
        depth = C_cam[2]
        radius_px = self.f_px * rad / math.sqrt(depth * depth - rad * rad)
        return centres_all, proj, C_cam, radius_px

    def _dynamic_rect(self, fl: ImageFaults, centres_all: np.ndarray, proj: list, radius_px: float):
        """The rectangle that needs everything - ball (+ occluder) (+ distractor) - as
        [x0, y0, x1, y1] or None, the ball's sub-instant centres drawn in it, the occluder."""
        ball_present = not fl.no_ball
        x_px, y_px = proj[0]
        # the union's bounds as a running min/max over the parts in order (ball, occluder,
        # distractor): the same fold, so the same floats, as min/max over a list of them
        lx = ly = hx = hy = None
        occ = None
        if ball_present:
            centres = centres_all[1:]
            m = radius_px + self._ramp_w / 2 + 1.0
            if len(proj) == 2:
                (sx, sy), = proj[1:]
                lx, ly, hx, hy = sx - m, sy - m, sx + m, sy + m
            else:
                xs_, ys_ = [q[0] for q in proj[1:]], [q[1] for q in proj[1:]]
                lx, ly, hx, hy = min(xs_) - m, min(ys_) - m, max(xs_) + m, max(ys_) + m
            if fl.occlusion > 0:
                ux, uy = {"top": (0, -1), "left": (-1, 0), "right": (1, 0)}[fl.occluder_from]
                # a finger or cable reaching in from the image border
                far = np.array([x_px if ux == 0 else (0.0 if ux < 0 else self.W - 1.0),
                                0.0 if uy < 0 else y_px])
                w = 1.4 * radius_px + 1
                lx, ly = min(lx, min(x_px, far[0]) - w), min(ly, min(y_px, far[1]) - w)
                hx, hy = max(hx, max(x_px, far[0]) + w), max(hy, max(y_px, far[1]) + w)
                occ = (np.array([x_px, y_px]), radius_px, fl.occlusion, fl.occluder_from)
        else:
            centres = np.zeros((0, 3))
        if fl.distractor is not None:
            dx, dy, dr, _ = fl.distractor
            if lx is None:
                lx, ly, hx, hy = dx - dr - 2, dy - dr - 2, dx + dr + 2, dy + dr + 2
            else:
                lx, ly = min(lx, dx - dr - 2), min(ly, dy - dr - 2)
                hx, hy = max(hx, dx + dr + 2), max(hy, dy + dr + 2)
        rect = None
        if lx is not None:
            x0 = max(math.floor(lx), 0)
            y0 = max(math.floor(ly), 0)
            x1 = min(math.ceil(hx), self.W - 1)
            y1 = min(math.ceil(hy), self.H - 1)
            if x1 >= x0 and y1 >= y0:
                rect = [x0, y0, x1, y1]
        return rect, centres, occ

    def _frame_faults(self, img: np.ndarray, fl: ImageFaults) -> tuple[np.ndarray, str]:
        """Dropped, corrupt and JPEG frames; returns the frame and its ``frame_fault``."""
        if fl.frame == "dropped":
            img = self._previous.copy() if self._previous is not None else np.zeros_like(img)
            return img, "dropped"
        frame_fault = "ok"
        if fl.frame == "corrupt":
            img, kind = _faults.corrupt(img, self.rng, self._previous)
            frame_fault = f"corrupt:{kind}"
        if fl.jpeg_quality is not None:
            img = _faults.jpeg(img, fl.jpeg_quality)
        self._previous = img
        return img, frame_fault
