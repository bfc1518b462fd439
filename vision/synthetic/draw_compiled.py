"""The renderer's compiled path: its arrays and constants handed to the numba kernels.

What this module is for: a mixin of :class:`vision.synthetic.render.Renderer` that packs what
the kernels of :mod:`vision.synthetic.render_kernels` need (once per renderer and photometry)
and calls them per frame: one call makes the whole frame (the beam's projection, edges, radiance and extent,
the ball's rectangle, the noise and quantisation: no per-frame Python arithmetic for them). It imports no numba itself: the
kernel module comes from ``render.KERNELS.load()``. Not for the method (``render``'s module
docstring) or the reference (``draw_numpy``).
"""
from __future__ import annotations

import numpy as np

from vision.synthetic.noise import normal_table

_MODES = {"off": 0, "fresh": 1, "bank": 2}
_NO_BANK = np.zeros(1, np.int16)
_NO_RECT = np.array([-1, -1, -1, -1], np.int64)
_NO_CENTRES = np.zeros((0, 3))
_NO_E = np.zeros((0, 0), np.float32)
_ONE_ANGLE = np.zeros(1)


class CompiledDrawing:
    """Mixin of Renderer: the dynamic pixels and the base frame by the compiled kernels."""

    def _setup_compiled(self, kernels, frame_entry) -> None:
        """Pack the renderer's constants for the kernels (after every photometry change);
        ``frame_entry``: the frame kernel's compiled entry (``KernelSet.entry``)."""
        k = kernels
        self._k_frame = frame_entry
        self._bands = self.threads if self.threads is not None else k.default_bands()
        if self.threads is not None and self._bands > 1:
            k.threading_layer()          # the pool started here (default_bands does it otherwise)
        cam = self.rig.camera
        d = np.zeros(14)
        dist = np.asarray(cam.dist_coeffs, dtype=np.float64).ravel()
        d[:len(dist)] = dist
        if np.any(d[12:14]):
            raise ValueError("Renderer(kernels='compiled'): a tilted sensor (distortion tau_x, tau_y) "
                             "is not supported by the kernels; use kernels='numpy'")
        self._k = k
        self._k_cam = np.concatenate([[cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px], d[:12]])
        sp, p = self.scene, self.photometry
        geo = np.zeros(k.G_SIZE)
        geo[k.G_RAMP_W], geo[k.G_IW], geo[k.G_F_PX] = self._ramp_w, self._iw, self.f_px
        geo[k.G_BALL_R] = self.rig.beam.ball_radius_m
        geo[k.G_RAD_A0], geo[k.G_RAD_DA], geo[k.G_LAMP_NORM] = self._rad_a0, self._rad_da, self._lamp_norm
        geo[k.G_BEAM_H], geo[k.G_BEAM_D] = sp.beam_height_m, sp.beam_depth_m
        geo[k.G_FRONT_ALB], geo[k.G_TOP_ALB], geo[k.G_AMBIENT] = sp.beam_front_albedo, sp.beam_top_albedo, sp.ambient
        geo[k.G_BALL_ALB], geo[k.G_SHADING], geo[k.G_SPECULAR] = sp.ball_albedo, p.ball_shading, sp.specular
        geo[k.G_SPEC_EXP], geo[k.G_HIGHLIGHT] = sp.specular_exponent, float(bool(p.highlight))
        geo[k.G_TONE_SCALE] = self._tone.scale
        geo[k.G_GUESS_PAD] = k.GUESS_PAD_ROWS
        self._k_geo = geo
        U, Wc, Z = self._beam_pts
        self._k_beam = (np.ascontiguousarray(U), np.ascontiguousarray(Wc), np.ascontiguousarray(Z),
                        len(self._u_line), np.ascontiguousarray(self._u_line), np.ascontiguousarray(self._R),
                        np.ascontiguousarray(self._t), self._k_cam, geo, self._rad_front, self._rad_top,
                        self._u_rad, self._lamps, self._lamp_w)
        self._k_arrays = (self._V, self._Dx, self._Dy, self._Dz, self._tone.level_q, self._tone.sigma_q)
        self._k_ztab = normal_table()
        self._k_rect = np.zeros(4, np.int64)
        self._k_bank = self._bank.flat if self._bank is not None else _NO_BANK

    def _k_noise(self, noise: tuple) -> tuple:
        mode, key, off, sign = noise
        return (_MODES[mode], key, self._k_ztab, self._k_bank, off, sign)   # key: a Python int, unboxed as uint64

    def _frame_compiled(self, st, angles, rect, centres, lamp: float, noise: tuple, occ, fl) -> np.ndarray:
        """The whole frame: one kernel call (two when an occluder or a distractor is drawn: the
        rectangle's radiance comes back to get them, see ``NumpyDrawing._rect_faults``)."""
        img = np.empty((self.H, self.W), np.uint8)
        draw_beam = angles is not None
        if rect is not None:
            rect_in = self._k_rect
            rect_in[:] = rect                    # the kernel copies it before growing it
        else:
            rect_in = _NO_RECT
        ctr = centres if (not fl.no_ball and len(centres)) else _NO_CENTRES
        args = ((img, st.level_q, st.sigma_q, st.E) + self._k_arrays + self._k_noise(noise)
                + (draw_beam, angles if draw_beam else _ONE_ANGLE) + self._k_beam
                + (float(lamp), ctr, self.eye, rect_in))
        # one band in a child forked after this renderer's process started numba's pool
        bands = self._bands if self._bands == 1 or self._k.pool_usable() else 1
        if occ is None and fl.distractor is None:
            self._k_frame(*args, _NO_E, 0, bands)
            return img
        rect_out, E = self._k_frame(*args, _NO_E, 1, 1)
        if rect_out[0] >= 0:
            x0, y0, x1, y1 = (int(v) for v in rect_out)
            E = np.ascontiguousarray(self._rect_faults(E, (x0, y0, x1, y1), occ, fl.distractor, lamp),
                                     dtype=np.float32)
        self._k_frame(*args, E, 2, bands)
        return img
