"""The renderer's compiled kernels (numba, nopython, ``cache=True``): the beam's geometry and
strip, the ball's patch, the frame's noise and quantisation, in one call per frame.

What this module is for: the per-pixel loops of :class:`vision.synthetic.render.Renderer` with
``kernels="compiled"``. They compute what the numpy reference in ``render`` computes, in the
same order and precision (float32 where it uses float32, float64 where numpy's type rules give
float64), so frames agree to the DN except where float rounding differs (see the tests). Import
it only through :data:`vision.synthetic.render.KERNELS` (it imports numba, and its signatures are
compiled by :class:`calibration.compiled.KernelSet`). Not for geometry the ground truth
depends on: that stays in ``render`` (shared by both paths, so the truth is identical).

How a frame is composed here: a prelude (``_prelude``) works out the beam's projection and
per-column edges, radiance and extent (``beam_geometry``) and the ball's rectangle as radiance
(``_rect_radiance``); the raster pass (``_raster``) makes each row: the row's normals (hashed in
groups of 4, looked up), the static level/sigma of the row, replaced by the tone of the beam's
or the rectangle's radiance where those are drawn, then level + sigma * z rounded, vectorised.
With ``bands`` > 1 the frame is drawn on that many of numba's threads (``_bands``): one runs
the prelude and then the rows it touched, while the others draw the rows it does not touch
(guessed from the beam's end corners, ``_static_guess``), all of them meeting on those; the
frame is the same: a pixel's value depends on its row's inputs only. The reference
(``draw_numpy``) draws the base frame first and overwrites the dynamic pixels; since
a pixel's normal depends only on the frame's key and the pixel, the results are the same.

Packed constants: ``geo`` (float64) holds the renderer's fixed scalars at the ``G_*`` indices,
``cam`` the camera as ``fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4``
(OpenCV's order; no tilted sensor).
"""
from __future__ import annotations

import math
import os

import numpy as np
import numba
from numba import njit, prange
from numba import types as nt

from calibration.lens_kernels import distort_normalised
from vision.synthetic.noise import GAMMA, HALF, MIX1, MIX2, SHIFT, Z_SCALE

_JIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")
# Per-pixel helpers take scalars only: a call that passes arrays is not inlined by LLVM and
# costs ~50 ns of reference counting; the loops that need the arrays are written out instead.

_GAMMA, _MIX1, _MIX2 = np.uint64(GAMMA), np.uint64(MIX1), np.uint64(MIX2)
_BLOCK = 1024       # pixels per block of the base pass (its normals stay in L1)

# indices into ``geo``
G_RAMP_W, G_IW, G_F_PX, G_BALL_R, G_RAD_A0, G_RAD_DA, G_LAMP_NORM = 0, 1, 2, 3, 4, 5, 6
G_BEAM_H, G_BEAM_D, G_FRONT_ALB, G_TOP_ALB, G_AMBIENT = 7, 8, 9, 10, 11
G_BALL_ALB, G_SHADING, G_SPECULAR, G_SPEC_EXP, G_HIGHLIGHT, G_TONE_SCALE = 12, 13, 14, 15, 16, 17
G_GUESS_PAD = 18    # rows added to _static_guess's band (GUESS_PAD_ROWS; < 0: every row guessed static)
G_SIZE = 19

#: ``_static_guess``'s margin for an edge bowed by the lens, rows
GUESS_PAD_ROWS = 8.0

NOISE_OFF, NOISE_FRESH, NOISE_BANK = 0, 1, 2
MAX_BANDS = 4       # threads a frame is drawn on, at most (480 rows: more gain little)


#: numba threading layers a frame's bands may run on by default: OpenMP and TBB hand work to
#: their threads in microseconds; numba's own workqueue (the fallback where neither library is
#: installed, e.g. a container without libgomp) took 0.81 ms a frame on two threads against
#: 0.40 on one here (``NUMBA_THREADING_LAYER=workqueue python benchmarks/bench_loop.py
#: --render-threads 2``, its render column)
FAST_LAYERS = ("omp", "tbb")


#: the process that started numba's pool through :func:`threading_layer` (a child forked after
#: that inherits the pool's state but not its threads: GNU OpenMP terminates it at its first
#: parallel region, "fork() called from a process already using GNU OpenMP")
_POOL_PID: list = []


def threading_layer() -> str:
    """The threading layer numba runs parallel kernels on (its pool started if need be)."""
    try:
        from numba.np.ufunc.parallel import _launch_threads

        if pool_usable():
            _launch_threads()
            if not _POOL_PID:
                _POOL_PID.append(os.getpid())
        return str(numba.threading_layer())
    except Exception:      # no layer could be started: numba runs parallel kernels serially
        return "none"


def pool_usable() -> bool:
    """Whether this process may run parallel kernels: not a child forked after its parent
    started numba's pool (such a child draws its frames in one band)."""
    return not _POOL_PID or _POOL_PID[0] == os.getpid()


def default_bands() -> int:
    """Threads a frame's raster pass runs on by default: numba's thread count
    (``NUMBA_NUM_THREADS``, ``numba.set_num_threads``; the machine's cores unless set), at most
    ``MAX_BANDS``, on a layer of ``FAST_LAYERS`` in a process that may use it; else 1 (the
    calling thread)."""
    n = max(1, min(MAX_BANDS, numba.get_num_threads()))
    return n if n > 1 and pool_usable() and threading_layer() in FAST_LAYERS else 1


# --- noise and output -----------------------------------------------------------------------
@njit(**_JIT)
def _mix(x):
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


@njit(**_JIT)
def _tone_index(E, scale32, n):
    """Table entry of radiance E: floor(E * scale + 1/2) in float32, clipped to the table (for
    x >= 0 truncation is the floor; x < 0 clips to 0 either way)."""
    x = E * scale32 + np.float32(0.5)
    if not x >= np.float32(0.0):
        return 0
    return min(int(x), n - 1)


# --- projection and interpolation (cv2.projectPoints and np.interp, re-done) ---------------
@njit(**_JIT)
def _project(X, Y, Z, R, t, cam):
    """cv2.projectPoints of one rig point: OpenCV's pinhole + radial/tangential/rational/
    thin-prism distortion (no tilt), in its order of operations."""
    xc = R[0, 0] * X + R[0, 1] * Y + R[0, 2] * Z + t[0]
    yc = R[1, 0] * X + R[1, 1] * Y + R[1, 2] * Z + t[1]
    zc = R[2, 0] * X + R[2, 1] * Y + R[2, 2] * Z + t[2]
    iz = 1.0 / zc if zc != 0.0 else 1.0
    xd, yd = distort_normalised(xc * iz, yc * iz, cam[4:16])
    return xd * cam[0] + cam[2], yd * cam[1] + cam[3]


@njit(**_JIT)
def _interp_walk(xs, xp, fp, left, right, out, slopes):
    """``_interp_seq`` for any order: the interval search walks on from the previous query's,
    restarting from 0 when a query goes back."""
    m = xp.size
    j = 0
    for i in range(xs.size):
        x = xs[i]
        if x < xp[0]:
            out[i] = left
            continue
        if x > xp[m - 1]:
            out[i] = right
            continue
        if xp[j] > x:
            j = 0
        while j < m - 1 and xp[j + 1] <= x:
            j += 1
        if j == m - 1 or xp[j] == x:
            out[i] = fp[j]
            continue
        slope = slopes[j]
        res = slope * (x - xp[j]) + fp[j]
        if math.isnan(res):
            res = slope * (x - xp[j + 1]) + fp[j + 1]
            if math.isnan(res) and fp[j] == fp[j + 1]:
                res = fp[j]
        out[i] = res


@njit(**_JIT)
def _interp_seq(xs, xp, fp, left, right, out):
    """out[i] = np.interp(xs[i], xp, fp, left, right), numpy's algorithm and rounding.

    Increasing ``xp`` and non-decreasing ``xs`` (the beam's columns and what follows from them;
    NaN fails the test): segment by segment, the queries strictly inside one in a loop without
    search or branches (vectorised; ~2.5x faster than a query at a time), those on a knot
    taking its value as numpy does. Otherwise the query-at-a-time walk (``_interp_walk``). Both
    give numpy's result bit for bit: the same operations on the same operands, NaN fallbacks
    included."""
    m = xp.size
    n = xs.size
    slopes = np.empty(m)
    for q in range(m - 1):
        slopes[q] = (fp[q + 1] - fp[q]) / (xp[q + 1] - xp[q])
    ordered = True
    for q in range(m - 1):
        ordered = ordered and xp[q + 1] > xp[q]
    for i in range(1, n):
        ordered = ordered and xs[i] >= xs[i - 1]
    if not ordered or n == 0:
        _interp_walk(xs, xp, fp, left, right, out, slopes)
        return
    i = 0
    while i < n and xs[i] < xp[0]:
        out[i] = left
        i += 1
    for j in range(m - 1):
        a, b = xp[j], xp[j + 1]
        f0, f1, s = fp[j], fp[j + 1], slopes[j]
        while i < n and xs[i] == a:
            out[i] = f0
            i += 1
        e = i
        while e < n and xs[e] < b:
            e += 1
        for q in range(i, e):
            # numpy's NaN fallbacks, computed for every query and selected
            x = xs[q]
            res = s * (x - a) + f0
            alt = s * (x - b) + f1
            alt = f0 if (math.isnan(alt) and f0 == f1) else alt
            out[q] = alt if math.isnan(res) else res
        i = e
    while i < n and xs[i] == xp[m - 1]:
        out[i] = fp[m - 1]
        i += 1
    while i < n:
        out[i] = right
        i += 1


# --- the beam -------------------------------------------------------------------------------
@njit(**_JIT)
def _beam_irradiance(angle, u_rad, geo, lamps, lamp_w, out_f, out_t):
    """Lamp light on the front and top faces at the points u_rad (scene.lamp_irradiance)."""
    c, s_ = math.cos(angle), math.sin(angle)
    hb = -geo[G_BEAM_H] / 2
    zf = geo[G_BEAM_D] / 2
    for i in range(u_rad.size):
        u = u_rad[i]
        pf = (u * c + hb * s_, -u * s_ + hb * c, zf)
        pt = (u * c, -u * s_, 0.0)
        tf = 0.0
        tt = 0.0
        for L in range(lamps.shape[0]):
            dx, dy, dz = lamps[L, 0] - pf[0], lamps[L, 1] - pf[1], lamps[L, 2] - pf[2]
            r2 = dx * dx + dy * dy + dz * dz
            tf += lamp_w[L] * max(dz / math.sqrt(r2), 0.0) / r2
            dx, dy, dz = lamps[L, 0] - pt[0], lamps[L, 1] - pt[1], lamps[L, 2] - pt[2]
            r2 = dx * dx + dy * dy + dz * dz
            tt += lamp_w[L] * max((dx * s_ + dy * c) / math.sqrt(r2), 0.0) / r2
        out_f[i] = tf / geo[G_LAMP_NORM]
        out_t[i] = tt / geo[G_LAMP_NORM]


@njit(**_JIT)
def beam_geometry(angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top, u_rad, lamps,
                  lamp_w, lamp, W, H, yw, corners, Ef, Et):
    """The beam at the sub-instants' angles: edge rows per column, end corners, faces' radiance
    per column, and the rows/columns it touches (Renderer._beam_edges, _beam_radiance and
    _beam_extent of the reference), into the caller's arrays:

    * ``yw`` (4, n, W) float32: rows of the back-top, front-top, front-bottom and mid-top edges
      divided by the ramp width (-1e6 / w where a column misses the beam at that sub-instant);
    * ``corners`` (n, 4, 2) float64: left top, left bottom, right top, right bottom end
      corners, pixels;
    * ``Ef``, ``Et`` (W,) float32: front- and top-face radiance per column (before the lens
      falloff).

    Returns
    -------
    lo, hi : (W,) float32
        First/last row the beam may touch per column (0 where it does not).
    c0c1 : (2,) int64
        First and last column of the beam (c1 < c0: none).
    """
    n = angles.size
    npts = U.size
    img = np.empty((n, npts, 2))
    for k in range(n):
        c, s_ = math.cos(angles[k]), math.sin(angles[k])
        for i in range(npts):
            img[k, i, 0], img[k, i, 1] = _project(U[i] * c + Wc[i] * s_, -U[i] * s_ + Wc[i] * c, Zc[i],
                                                  R, t, cam)
    iw32 = np.float32(geo[G_IW])
    cols = np.empty(W)
    for col in range(W):
        cols[col] = col
    ys = np.empty((4, n, W), np.float32)
    valid = np.ones((n, W), np.bool_)
    for k in range(n):
        for e in range(4):
            _interp_seq(cols, img[k, e * m:(e + 1) * m, 0].copy(), img[k, e * m:(e + 1) * m, 1].copy(),
                        np.nan, np.nan, ys[e, k])
        for col in range(W):
            if (math.isnan(ys[0, k, col]) or math.isnan(ys[1, k, col]) or math.isnan(ys[2, k, col])
                    or math.isnan(ys[3, k, col])):
                valid[k, col] = False
                for e in range(4):
                    ys[e, k, col] = -1e6
    for e in range(4):
        for k in range(n):
            for col in range(W):
                yw[e, k, col] = ys[e, k, col] * iw32
    for k in range(n):
        for q in range(4):
            corners[k, q, 0] = img[k, 4 * m + q, 0]
            corners[k, q, 1] = img[k, 4 * m + q, 1]
    mid = n // 2
    # faces' radiance: tabulated lamp light, interpolated in angle, then along the axis
    a = angles[mid]
    x = (a - geo[G_RAD_A0]) / geo[G_RAD_DA]
    i = int(math.floor(x))
    nu = u_rad.size
    irr_f = np.empty(nu)
    irr_t = np.empty(nu)
    if 0 <= i < rad_front.shape[0] - 1:
        f = x - i
        for q in range(nu):
            irr_f[q] = (1 - f) * rad_front[i, q] + f * rad_front[i + 1, q]
            irr_t[q] = (1 - f) * rad_top[i, q] + f * rad_top[i + 1, q]
    else:
        _beam_irradiance(a, u_rad, geo, lamps, lamp_w, irr_f, irr_t)
    amb = geo[G_AMBIENT]
    for q in range(nu):
        irr_f[q] = geo[G_FRONT_ALB] * (amb + lamp * irr_f[q])
        irr_t[q] = geo[G_TOP_ALB] * (amb + lamp * irr_t[q])
    ucol = np.empty(W, np.float32)
    _interp_seq(cols, img[mid, m:2 * m, 0].copy(), u_line, u_line[0], u_line[u_line.size - 1], ucol)
    uc = np.empty(W)
    for col in range(W):
        uc[col] = ucol[col]
    _interp_seq(uc, u_rad, irr_f, irr_f[0], irr_f[nu - 1], Ef)
    _interp_seq(uc, u_rad, irr_t, irr_t[0], irr_t[nu - 1], Et)
    # extent: rows an edge ramp touches, columns between the end corners (+- 2 px)
    half = np.float32(geo[G_RAMP_W] / 2)
    lo = np.empty(W, np.float32)
    hi = np.empty(W, np.float32)
    for col in range(W):
        l_ = min(ys[0, 0, col], ys[1, 0, col])
        h_ = ys[2, 0, col]
        for k in range(1, n):
            l_ = min(l_, min(ys[0, k, col], ys[1, k, col]))
            h_ = max(h_, ys[2, k, col])
        lo[col] = math.floor(l_ - half)
        hi[col] = math.ceil(h_ + half)
    xmin = corners[0, 0, 0]
    xmax = corners[0, 0, 0]
    for k in range(n):
        for q in range(4):
            xmin = min(xmin, corners[k, q, 0])
            xmax = max(xmax, corners[k, q, 0])
    x0 = max(0, int(math.floor(xmin)) - 2)
    x1 = min(W - 1, int(math.ceil(xmax)) + 2)
    c0c1 = np.array([0, -1], np.int64)
    first = True
    for col in range(W):
        ok = x0 <= col <= x1 and hi[col] >= 0 and lo[col] <= H - 1
        for k in range(n):
            ok = ok and valid[k, col]
        if ok:
            if first:
                c0c1[0] = col
                first = False
            c0c1[1] = col
        else:
            lo[col] = 0.0
            hi[col] = 0.0
    return lo, hi, c0c1


@njit(**_JIT)
def _end_limits(corners):
    """Columns within 2 px of an end, or beyond: col <= lmax or col >= rmin get the end cut."""
    lmax = max(corners[0, 0, 0], corners[0, 1, 0])
    rmin = min(corners[0, 2, 0], corners[0, 3, 0])
    for k in range(corners.shape[0]):
        lmax = max(lmax, max(corners[k, 0, 0], corners[k, 1, 0]))
        rmin = min(rmin, min(corners[k, 2, 0], corners[k, 3, 0]))
    return lmax + 2.0, rmin - 2.0


@njit(**_JIT)
def _end_slopes(corners):
    """(n, 2): the end lines' dx/dy (left, right) per sub-instant, as Renderer._end_cut has them."""
    n = corners.shape[0]
    out = np.zeros((n, 2))
    for k in range(n):
        for q in range(2):
            xa, ya = corners[k, 2 * q, 0], corners[k, 2 * q, 1]
            xb, yb = corners[k, 2 * q + 1, 0], corners[k, 2 * q + 1, 1]
            out[k, q] = (xb - xa) / (yb - ya) if yb != ya else 0.0
    return out


@njit(**_JIT)
def _end_cut(xa, ya, sl, xc, yc, sr, r32, j32, iw):
    """Renderer._end_cut between the left end line (top corner a, slope sl) and the right one
    (c, sr), float64 (as numpy's type rules make it there)."""
    cut = min(max((float(j32) - (xa + (float(r32) - ya) * sl)) * iw + 0.5, 0.0), 1.0)
    return cut * min(max(((xc + (float(r32) - yc) * sr) - float(j32)) * iw + 0.5, 0.0), 1.0)


@njit(**_JIT)
def _clip01(x):
    return min(max(x, np.float32(0.0)), np.float32(1.0))


@njit(**_JIT)
def _strip_rows(sr0, sr1, lo, K, H, ca, cb, cmin, cmax, wr0, wr1):
    """The beam strip's rows sr0..sr1 in columns [ca, cb) (Renderer._draw_strip: a column's K
    rows from lo): per row (at r - sr0) the first and last column that has it (``cmin``,
    ``cmax``; cmax < cmin: none), per column its rows in the image and the strip (``wr0``,
    ``wr1``; wr1 < wr0: none)."""
    u = np.uint64
    for rr in range(sr1 - sr0 + 1):
        cmin[rr] = cb
        cmax[rr] = ca - 1
    for c in range(ca, cb):               # increasing: the first column to reach a row is its min
        l0 = int(lo[c])
        r0_, r1_ = max(l0, 0, sr0), min(l0 + K - 1, H - 1, sr1)
        # for the rows sr0..sr1, "r0_ <= r <= r1_" is "one of the column's K rows in the image"
        wr0[c], wr1[c] = r0_, r1_
        if r1_ < r0_:
            continue
        for rr in range(u(r0_ - sr0), u(r1_ - sr0 + 1)):
            cmin[rr] = min(cmin[rr], c)
            cmax[rr] = c


@njit(**_JIT)
def _strip_row(lq, sq, r, ca_r, cb_r, Es, V, tone_level, tone_sigma, s32, yw, corners, slopes, Ef, Et,
               lmax, rmin, iw, acf, act, erow, tix, wr0, wr1):
    """Row r of the beam strip in its columns [ca_r, cb_r) (from ``_strip_rows``): where the row
    is one of a column's rows, the tone of the beam over the static scene replaces the row's
    level/sigma in ``lq``/``sq``. Coverage as Renderer._beam_coverage: columns away from the
    ends in vectorised loops, those near or beyond an end with the end cut.

    Indices are unsigned (uint64) in the loops: numba's negative-index wraparound on signed
    indices keeps LLVM from vectorising them (measured 8-13x slower)."""
    if cb_r <= ca_r:
        return
    u = np.uint64
    n = yw.shape[1]
    zero = np.float32(0.0)
    one = np.float32(1.0)
    iw32 = np.float32(iw)
    nt_ = tone_level.size
    nf = np.float32(n)
    e1 = min(cb_r, max(ca_r, int(math.floor(lmax)) + 1))       # [ca_r, e1): c <= lmax
    s2 = max(e1, min(cb_r, int(math.ceil(rmin))))              # [s2, cb_r): c >= rmin
    uca, ucb, ue1, us2 = u(ca_r), u(cb_r), u(e1), u(s2)
    ur = u(r)
    h = np.float32(0.5) - np.float32(r) * iw32
    for c in range(uca, ucb):
        acf[c] = zero
        act[c] = zero
    for k in range(u(n)):
        for c in range(ue1, us2):
            rk = _clip01(yw[u(0), k, c] + h)
            rt = _clip01(yw[u(1), k, c] + h)
            acf[c] += _clip01(yw[u(2), k, c] + h) - rt
            act[c] += max(rt - rk, zero)
        for q in range(2):
            a0, a1 = (uca, ue1) if q == 0 else (us2, ucb)
            for c in range(a0, a1):
                rk = _clip01(yw[u(0), k, c] + h)
                rt = _clip01(yw[u(1), k, c] + h)
                f0 = _clip01(yw[u(2), k, c] + h) - rt
                f1 = max(rt - rk, zero)
                cut = _end_cut(corners[k, u(0), u(0)], corners[k, u(0), u(1)], slopes[k, u(0)],
                               corners[k, u(2), u(0)], corners[k, u(2), u(1)], slopes[k, u(1)],
                               np.float32(r), np.float32(c), iw)
                acf[c] += np.float32(f0 * cut)
                act[c] += np.float32(f1 * cut)
    if n > 1:
        for c in range(uca, ucb):
            acf[c] /= nf
            act[c] /= nf
    for c in range(uca, ucb):
        cf = acf[c]
        ct = act[c]
        v = V[ur, c]
        E = Es[ur, c] * (one - cf - ct)
        E += cf * (Ef[c] * v)
        E += ct * (Et[c] * v)
        erow[c] = E
    # the table entries in a loop of their own (vectorised), the look-ups where the row is one
    # of the column's: ~1.7x faster than both in one loop with the test
    for c in range(uca, ucb):
        tix[c] = _tone_index(erow[c], s32, nt_)
    for c in range(uca, ucb):
        if wr0[c] <= r <= wr1[c]:
            idx = u(tix[c])
            lq[c] = tone_level[idx]
            sq[c] = tone_sigma[idx]


# --- the ball -------------------------------------------------------------------------------
@njit(**_JIT)
def _ball_setup(centres, eye, geo, lamps, lamp_w):
    """Per sub-instant scalars of Renderer._ball_layer: eye->centre (f32), |oc|^2 (f32), the
    radius shrink (f32), lamp and half vectors (f32, [kind, lamp, sub-instant, xyz]), their dots
    with oc (f32), the lamps' weights (f32)."""
    n = centres.shape[0]
    m = lamps.shape[0]
    rad = geo[G_BALL_R]
    f = geo[G_F_PX]
    w = geo[G_RAMP_W]
    oc32 = np.empty((n, 3), np.float32)
    occ = np.empty(n, np.float32)
    shrink = np.empty(n, np.float32)
    lh = np.empty((2, m, n, 3), np.float32)
    ocv = np.empty((2, m, n), np.float32)
    wgt = np.empty((m, n), np.float32)
    for k in range(n):
        o0, o1, o2 = centres[k, 0] - eye[0], centres[k, 1] - eye[1], centres[k, 2] - eye[2]
        oc32[k, 0], oc32[k, 1], oc32[k, 2] = o0, o1, o2
        d2 = o0 * o0 + o1 * o1 + o2 * o2
        occ[k] = d2
        r_px = f * rad / math.sqrt(d2)
        shrink[k] = rad - (w * w / 24.0 / r_px) * (rad / r_px)
        no = math.sqrt(d2)
        v0, v1, v2 = -o0 / no, -o1 / no, -o2 / no
        for L in range(m):
            d0 = lamps[L, 0] - centres[k, 0]
            d1 = lamps[L, 1] - centres[k, 1]
            dd = lamps[L, 2] - centres[k, 2]
            r2 = d0 * d0 + d1 * d1 + dd * dd
            rr = math.sqrt(r2)
            l0, l1, l2 = d0 / rr, d1 / rr, dd / rr
            h0, h1, h2 = l0 + v0, l1 + v1, l2 + v2
            hn = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
            h0, h1, h2 = h0 / hn, h1 / hn, h2 / hn
            lh[0, L, k, 0], lh[0, L, k, 1], lh[0, L, k, 2] = l0, l1, l2
            lh[1, L, k, 0], lh[1, L, k, 1], lh[1, L, k, 2] = h0, h1, h2
            ocv[0, L, k] = l0 * o0 + l1 * o1 + l2 * o2
            ocv[1, L, k] = h0 * o0 + h1 * o1 + h2 * o2
            wgt[L, k] = lamp_w[L] / r2 / geo[G_LAMP_NORM]
    return oc32, occ, shrink, lh, ocv, wgt


@njit(**_JIT)
def _rect_radiance(Es, V, Dx, Dy, Dz, rect, draw_beam, yw, corners, slopes, Ef, Et, iw, centres, eye,
                   geo, lamps, lamp_w, lamp):
    """Radiance of the ball's rectangle: beam faces behind and in front of the ball, the ball
    (Renderer._draw_rect up to the faults; coverage as _beam_coverage with split_top, ball as
    _ball_layer)."""
    x0, y0, x1, y1 = rect[0], rect[1], rect[2], rect[3]
    h_, w_ = y1 - y0 + 1, x1 - x0 + 1
    E = np.empty((h_, w_), np.float32)
    nb = yw.shape[1]
    lmax, rmin = 0.0, 0.0
    if draw_beam:
        lmax, rmin = _end_limits(corners)
    oc32, occ, shrink, lh, ocv, wgt = _ball_setup(centres, eye, geo, lamps, lamp_w)
    n = oc32.shape[0]
    m = wgt.shape[0]
    rad = geo[G_BALL_R]
    one = np.float32(1.0)
    zero = np.float32(0.0)
    iw32 = np.float32(iw)
    fiw = np.float32(geo[G_F_PX] * geo[G_IW])
    rr32 = np.float32(rad * rad)
    inv_r = np.float32(1.0 / rad)
    s = geo[G_SHADING]
    highlight = geo[G_HIGHLIGHT] != 0.0
    shaded = s > 0 or highlight
    k_diff = np.float32(geo[G_BALL_ALB] * s * lamp)
    k_amb = np.float32(geo[G_BALL_ALB] * ((1 - s) + s * geo[G_AMBIENT]))
    k_spec = np.float32(geo[G_SPECULAR] * lamp)
    expo = np.float32(geo[G_SPEC_EXP])
    flat = np.float32(geo[G_BALL_ALB])
    for a in range(h_):
        r = y0 + a
        h = np.float32(0.5) - np.float32(r) * iw32
        for b in range(w_):
            c = x0 + b
            bg = Es[r, c]
            v = V[r, c]
            if draw_beam:
                cut_here = c <= lmax or c >= rmin
                cf = zero
                ctb = zero
                ctf = zero
                for k in range(nb):
                    rk = _clip01(yw[0, k, c] + h)
                    rt = _clip01(yw[1, k, c] + h)
                    f0 = _clip01(yw[2, k, c] + h) - rt
                    rm = _clip01(yw[3, k, c] + h)
                    f1 = max(rm - rk, zero)
                    f2 = max(rt - rm, zero)
                    if cut_here:
                        cut = _end_cut(corners[k, 0, 0], corners[k, 0, 1], slopes[k, 0], corners[k, 2, 0],
                                       corners[k, 2, 1], slopes[k, 1], np.float32(r), np.float32(c), iw)
                        f0 = np.float32(f0 * cut)
                        f1 = np.float32(f1 * cut)
                        f2 = np.float32(f2 * cut)
                    cf += f0
                    ctb += f1
                    ctf += f2
                if nb > 1:
                    nbf = np.float32(nb)
                    cf /= nbf
                    ctb /= nbf
                    ctf /= nbf
                EtV = Et[c] * v
                base = bg * (one - cf - ctb - ctf) + ctb * EtV      # behind the ball
                front = cf * Ef[c] * v + ctf * EtV                  # in front of it
                cover = cf + ctf
            else:
                base = bg
                front = zero
                cover = zero
            e = base
            if n > 0:
                dx, dy, dz = Dx[r, c], Dy[r, c], Dz[r, c]
                cb = zero
                cbE = zero
                for k in range(n):
                    bb = oc32[k, 0] * dx + oc32[k, 1] * dy + oc32[k, 2] * dz
                    q = max(occ[k] - bb * bb, zero)
                    cov = np.sqrt(q) - shrink[k]
                    cov = cov * (fiw / bb)
                    cov = _clip01(np.float32(0.5) - cov)
                    if cov == zero:
                        continue                 # cov * Eb = 0 whatever Eb is
                    if shaded:
                        tt = bb - np.sqrt(max(rr32 - q, zero))
                        diff = zero
                        spec = zero
                        for L in range(m):
                            dl = lh[0, L, k, 0] * dx + lh[0, L, k, 1] * dy + lh[0, L, k, 2] * dz
                            diff += wgt[L, k] * _clip01((dl * tt - ocv[0, L, k]) * inv_r)
                            if highlight:
                                dh = lh[1, L, k, 0] * dx + lh[1, L, k, 1] * dy + lh[1, L, k, 2] * dz
                                nh = _clip01((dh * tt - ocv[1, L, k]) * inv_r)
                                if nh > zero:        # 0 ** expo = 0: skip the power
                                    spec += wgt[L, k] * nh ** expo
                                else:
                                    spec += wgt[L, k] * zero
                        Eb = diff * k_diff
                        Eb += k_amb
                        if highlight:
                            Eb += spec * k_spec
                    else:
                        Eb = flat
                    cb += cov
                    cbE += cov * Eb
                if n > 1:
                    nf = np.float32(n)
                    cb /= nf
                    cbE /= nf
                e = base * (one - cb) + cbE * v * (one - cover)
            E[a, b] = e + front
    return E


# --- one frame ------------------------------------------------------------------------------
@njit(**_JIT)
def _raster(out, level_q, sigma_q, Es, V, tone_level, tone_sigma, mode, key, ztab, bank, bank_off,
            bank_sign, sr0, sr1, cmin, cmax, wr0, wr1, yw, corners, slopes, Ef, Et, lmax, rmin, iw, s32,
            has_rect, x0, y0, x1, y1, E, rows, start, step, done, walk_from):
    """Rows rows[start], rows[start + step], ... of the frame (``frame``'s raster pass; step may be
    negative): per row its normals, its level and sigma (static, the beam strip's or the ball
    rectangle's), the 8-bit output. Its scratch rows are its own, so several can run at once on
    other rows. From the list's index ``walk_from`` on, stop at the first row whose ``done`` flag
    is set, and set each row's flag before drawing it (walkers meeting on a list: each row drawn,
    at worst twice, the same way; see ``_bands``)."""
    H, W = out.shape
    u = np.uint64
    uW = u(W)
    acf = np.empty(W, np.float32)
    act = np.empty(W, np.float32)
    erow = np.empty(W, np.float32)
    tix = np.empty(W, np.int32)
    # --- one raster pass: row normals, row level/sigma (static, strip or rectangle), output
    zb = np.zeros(W + 8, np.int16)
    bits = np.empty(W // 4 + 3, np.uint64)
    lq = np.empty(W, np.uint16)
    sq = np.empty(W, np.uint16)
    nt_ = tone_level.size
    zs, half, sh = np.int32(Z_SCALE), np.int32(HALF), np.int32(SHIFT)
    i0, i255 = np.int32(0), np.int32(255)
    off = u(0)
    ri, st = np.int64(start), np.int64(step)
    while 0 <= ri < rows.size:
        r = rows[ri]
        if ri >= walk_from:
            if done[r] != 0:
                break
            done[r] = 1
        ri += st
        ur = u(r)
        base = r * W
        if mode == NOISE_FRESH:
            g0 = base >> 2
            ng = u(((base + W - 1) >> 2) - g0 + 1)
            gk = key + (u(g0) + u(1)) * _GAMMA
            # the Weyl sequence by addition (the same uint64 values as gk + k * GAMMA): the
            # vectorised loop then multiplies twice per hash, not three times (~12 us a frame)
            for k in range(ng):
                bits[k] = _mix(gk)
                gk += _GAMMA
            for k in range(ng):
                x = bits[k]
                j = u(4) * k
                zb[j] = ztab[x & u(0xFFFF)]
                zb[j + u(1)] = ztab[(x >> u(16)) & u(0xFFFF)]
                zb[j + u(2)] = ztab[(x >> u(32)) & u(0xFFFF)]
                zb[j + u(3)] = ztab[x >> u(48)]
            off = u(base - 4 * g0)
        elif mode == NOISE_BANK:
            b0 = u(bank_off + base)
            if bank_sign > 0:
                for i in range(uW):
                    zb[i] = bank[b0 + i]
            else:
                for i in range(uW):
                    zb[i] = -bank[b0 + i]
        strip_row = sr0 <= r <= sr1
        rect_row = has_rect and y0 <= r <= y1
        if strip_row or rect_row:
            for i in range(uW):
                lq[i] = level_q[ur, i]
                sq[i] = sigma_q[ur, i]
            if strip_row:
                rq = r - sr0
                for q in range(2):
                    _strip_row(lq, sq, r, cmin[q, rq], cmax[q, rq] + 1, Es, V, tone_level, tone_sigma, s32, yw,
                               corners, slopes, Ef, Et, lmax, rmin, iw, acf, act, erow, tix, wr0, wr1)
            if rect_row:
                ua = u(r - y0)
                for b in range(u(x1 - x0 + 1)):
                    idx = u(_tone_index(E[ua, b], s32, nt_))
                    lq[u(x0) + b] = tone_level[idx]
                    sq[u(x0) + b] = tone_sigma[idx]
            for i in range(uW):
                v = np.int32(np.int32(lq[i]) * zs + np.int32(sq[i]) * np.int32(zb[off + i]) + half) >> sh
                out[ur, i] = np.uint8(min(max(np.int32(v), i0), i255))
        else:
            # int32 throughout: numba's default int64 arithmetic halves the vector width here
            for i in range(uW):
                v = np.int32(np.int32(level_q[ur, i]) * zs + np.int32(sigma_q[ur, i]) * np.int32(zb[off + i])
                             + half) >> sh
                out[ur, i] = np.uint8(min(max(np.int32(v), i0), i255))


@njit(**_JIT)
def _prelude(H, W, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top, u_rad,
             lamps, lamp_w, lamp, Es, V, Dx, Dy, Dz, centres, eye, rect_in, stage,
             yw_o, corners_o, slopes_o, Ef_o, Et_o, iv, fv, E_o, cmin, cmax, wr0, wr1):
    """What the raster pass needs before its beam and ball rows, into the given arrays: the
    beam's geometry (edges, end corners and slopes, faces' radiance), the rectangle grown over
    the beam's rows, its radiance (not in stage 2: the caller's), the strip's rows and columns.

    ``iv`` (int64): x0, y0, x1, y1 of the grown rectangle (x0 < 0: none), the strip's first and
    last row (last < first: none); ``fv``: the end limits lmax, rmin; ``E_o``: the rectangle's
    radiance in its first h rows. Returns the strip's first and last row, the grown rectangle,
    lmax and rmin."""
    iw = geo[G_IW]
    for q in range(4):
        iv[q] = rect_in[q]
    has_rect = rect_in[0] >= 0
    lo = np.zeros(1, np.float32)
    ranges = np.zeros(4, np.int64)          # [ca, cb) twice
    K = np.int64(0)        # not a literal: a literal 0 here makes numba compile _strip twice
    sr0, sr1 = np.int64(1), np.int64(0)
    fv[0], fv[1] = 0.0, 0.0
    if draw_beam:
        lo, hi, c0c1 = beam_geometry(angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top, u_rad,
                                     lamps, lamp_w, lamp, W, H, yw_o, corners_o, Ef_o, Et_o)
        fv[0], fv[1] = _end_limits(corners_o)
        slopes_o[:] = _end_slopes(corners_o)
        c0, c1 = c0c1[0], c0c1[1]
        if c1 >= c0:
            if has_rect:
                # the rectangle takes over the beam's rows in its columns
                lmin = lo[iv[0]]
                hmax = hi[iv[0]]
                for c in range(iv[0], iv[2] + 1):
                    lmin = min(lmin, lo[c])
                    hmax = max(hmax, hi[c])
                iv[1] = int(max(0.0, min(float(iv[1]), float(lmin))))
                iv[3] = int(min(float(H - 1), max(float(iv[3]), float(hmax))))
                ranges[0], ranges[1] = c0, max(c0, min(c1 + 1, iv[0]))
                ranges[2], ranges[3] = max(c0, iv[2] + 1), c1 + 1
            else:
                ranges[0], ranges[1] = c0, c1 + 1
            for q in range(2):
                for c in range(ranges[2 * q], ranges[2 * q + 1]):
                    K = max(K, int(hi[c] - lo[c]) + 1)
            sr0, sr1 = H, -1
            for q in range(2):
                for c in range(ranges[2 * q], ranges[2 * q + 1]):
                    l0 = int(lo[c])
                    sr0 = min(sr0, max(l0, 0))
                    sr1 = max(sr1, min(l0 + K - 1, H - 1))
    iv[4], iv[5] = sr0, sr1
    # --- the rectangle's radiance
    if has_rect and stage != 2:
        E = _rect_radiance(Es, V, Dx, Dy, Dz, iv[:4], draw_beam, yw_o, corners_o, slopes_o, Ef_o, Et_o, iw,
                           centres, eye, geo, lamps, lamp_w, lamp)
        E_o[:E.shape[0]] = E
    # --- the strip's rows and columns (its rows are drawn in the raster pass, into the row's
    # level/sigma buffers: no copy of the strip's static rows)
    if sr1 >= sr0:
        for q in range(2):
            _strip_rows(sr0, sr1, lo, K, H, ranges[2 * q], ranges[2 * q + 1], cmin[q], cmax[q], wr0, wr1)
    return sr0, sr1, iv[0], iv[1], iv[2], iv[3], fv[0], fv[1]


@njit(**_JIT)
def _static_guess(H, draw_beam, angles, U, Wc, Zc, m, R, t, cam, geo, rect_in):
    """Rows that will most likely show neither the beam nor the ball, from the beam's end
    corners alone (before its geometry is worked out): outside the rows the corners span, widened
    by twice the beam's apparent height at its ends (its top face, the strip's rows), the ramp
    and ``geo[G_GUESS_PAD]`` rows (an edge bowed by the lens), and outside the ball's rectangle.
    A guess: rows it gets wrong are drawn again (``frame``), so it sets the speed, never the
    frame (a pad < 0: every row guessed static, all of them wrong where beam or ball is, a
    test's way to see those drawn again). How often it is wrong: at beam angles to 0.3 rad, on
    lenses with k1 from -0.35 to 0.4, never (a scratch check of 28 frames); at the tests' random
    states (angles ~N(0, 0.8) rad, rates ~N(0, 1.5) rad/s) in some frames."""
    dyn = np.zeros(H, np.bool_)
    if geo[G_GUESS_PAD] < 0:
        pass
    elif draw_beam:
        ymin, ymax, tall = np.inf, -np.inf, 0.0
        for k in range(angles.size):
            c, s_ = math.cos(angles[k]), math.sin(angles[k])
            ys = np.empty(4)
            for q in range(4):
                i = 4 * m + q
                ys[q] = _project(U[i] * c + Wc[i] * s_, -U[i] * s_ + Wc[i] * c, Zc[i], R, t, cam)[1]
                ymin = min(ymin, ys[q])
                ymax = max(ymax, ys[q])
            tall = max(tall, max(abs(ys[1] - ys[0]), abs(ys[3] - ys[2])))
        if ymin <= ymax:                          # NaN (a corner behind the camera): no guess
            pad = 2.0 * tall + geo[G_RAMP_W] + geo[G_GUESS_PAD]
            a = max(0.0, math.floor(ymin - pad))
            b = min(float(H - 1), math.ceil(ymax + pad))
            for r in range(int(a), int(b) + 1):
                dyn[r] = True
        else:
            dyn[:] = True
    if rect_in[0] >= 0 and geo[G_GUESS_PAD] >= 0:
        for r in range(max(rect_in[1], 0), min(rect_in[3], H - 1) + 1):
            dyn[r] = True
    n = 0
    for r in range(H):
        n += not dyn[r]
    static = np.empty(n, np.int64)
    near = np.empty(H - n, np.int64)
    i_s, i_n = 0, 0
    for r in range(H):
        if dyn[r]:
            near[i_n] = r
            i_n += 1
        else:
            static[i_s] = r
            i_s += 1
    return static, near


@njit(cache=True, nogil=True, boundscheck=False, error_model="numpy", parallel=True)
def _bands(bands, H, W, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top,
           u_rad, lamps, lamp_w, lamp, Es, V, Dx, Dy, Dz, centres, eye, rect_in, stage, yw, corners,
           slopes, Ef, Et, iv, fv, E_o, cmin, cmax, wr0, wr1, out, level_q, sigma_q, tone_level,
           tone_sigma, mode, key, ztab, bank, bank_off, bank_sign, s32, E, static, lead_rows, n_near,
           done):
    """The frame on ``bands`` of numba's threads in one parallel region: thread 0 runs the
    prelude, then draws ``lead_rows``: first the rows the prelude may touch (its first
    ``n_near``: the beam's and the ball's, see ``_static_guess``), then the others bottom up
    until it meets a drawn one; the other threads draw the rows of ``static`` (their static
    level and sigma, the noise) top down, interleaved, until they meet one. A row of ``static``
    that turns out to show the beam or the ball is drawn again by ``frame``. The prelude is
    ~70 us of a ~0.2 ms frame on two threads: run before the raster pass, as it was, the other
    threads waited that long. (The prelude's scalars come back as values: reads of the arrays
    it fills, in this loop's body, came out as if made before it.)"""
    for b in prange(bands):
        none, z, one = np.int64(-1), np.int64(0), np.int64(1)
        if b == 0:
            sr0, sr1, x0, y0, x1, y1, lmax, rmin = _prelude(
                H, W, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top, u_rad,
                lamps, lamp_w, lamp, Es, V, Dx, Dy, Dz, centres, eye, rect_in, stage, yw, corners, slopes,
                Ef, Et, iv, fv, E_o, cmin, cmax, wr0, wr1)
            rows, start, step, walk_from = lead_rows, z, one, n_near
        else:
            # no strip, no rectangle: every listed row static
            sr0, sr1, x0, y0, x1, y1, lmax, rmin = z, none, none, z, z, z, float(z), float(z)
            rows, start, step, walk_from = static, np.int64(b) - one, np.int64(bands) - one, z
        # one call site (typed values, not literals: each site or literal argument would compile
        # _raster once more)
        _raster(out, level_q, sigma_q, Es, V, tone_level, tone_sigma, mode, key, ztab, bank, bank_off,
                bank_sign, sr0, sr1, cmin, cmax, wr0, wr1, yw, corners, slopes, Ef, Et, lmax, rmin,
                geo[G_IW], s32, x0 >= 0, x0, y0, x1, y1, E, rows, start, step, done, walk_from)


@njit(**_JIT)
def frame(out, level_q, sigma_q, Es, V, Dx, Dy, Dz, tone_level, tone_sigma, mode, key, ztab, bank,
          bank_off, bank_sign, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front,
          rad_top, u_rad, lamps, lamp_w, lamp, centres, eye, rect_in, E_in, stage, bands):
    """One frame into ``out`` (Renderer._base_frame_numpy + _draw_dynamic_numpy).

    ``rect_in``: [x0, y0, x1, y1] of the ball's (and faults') rectangle, x0 < 0 for none;
    ``centres``: (n, 3) ball centres at the sub-instants (rig, m; n = 0: no ball). ``stage``
    0: everything; 1: only the rectangle's radiance is computed and returned (the faults are
    added to it outside); 2: the frame with ``E_in`` as the rectangle's radiance.

    On ``bands`` > 1 threads (stage 0 or 2) the prelude (``_prelude``: the beam's geometry, the
    rectangle's radiance) runs beside the drawing of the rows it does not touch (``_bands``),
    and the rows guessed wrong are drawn again here; on one, the prelude then every row in this
    thread (not through the parallel kernel, whose every call goes through numba's pool: with
    its workqueue layer a hand-off to a worker even for one band, bench_loop's one-thread row
    0.66 ms a frame against 0.40; nor, in a child forked after its parent started the pool,
    into a pool that is not there). Prelude and raster pass in the parallel region cost ~13 s
    more compiling than a raster pass alone there (29-30 s against 16 s for this kernel, from
    an empty cache in one process here) for ~30 us a frame (a scratch timing: 186 against
    215 us a frame on two threads).

    Returns
    -------
    rect : (4,) int64
        The rectangle as grown over the beam's rows (x0 < 0: none).
    E : (h, w) float32
        Its radiance (stage 1; else empty).
    """
    H, W = out.shape
    iw = geo[G_IW]
    s32 = np.float32(geo[G_TONE_SCALE])
    nb = angles.size if draw_beam else 1
    wb = W if draw_beam else 1
    yw = np.zeros((4, nb, wb), np.float32)
    corners = np.zeros((nb, 4, 2))
    slopes = np.zeros((nb, 2))
    Ef = np.zeros(wb, np.float32)
    Et = np.zeros(wb, np.float32)
    iv = np.zeros(6, np.int64)
    fv = np.zeros(2)
    has_rect = rect_in[0] >= 0
    E_o = np.empty((H if has_rect else 0, rect_in[2] - rect_in[0] + 1 if has_rect else 0), np.float32)
    cmin = np.empty((2, H), np.int64)
    cmax = np.empty((2, H), np.int64)
    wr0 = np.empty(W, np.int64)
    wr1 = np.empty(W, np.int64)
    E = E_in if stage == 2 else E_o
    done = np.zeros(H, np.uint8)
    if stage == 1 or bands <= 1:
        _prelude(H, W, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top, u_rad,
                 lamps, lamp_w, lamp, Es, V, Dx, Dy, Dz, centres, eye, rect_in, stage, yw, corners, slopes,
                 Ef, Et, iv, fv, E_o, cmin, cmax, wr0, wr1)
        if stage == 1:
            return iv[:4].copy(), E_o[:max(iv[3] - iv[1] + 1, 0)].copy()
        rows = np.arange(H)
    else:
        # the rows the prelude does not touch drawn beside it, the others after it
        static, near = _static_guess(H, draw_beam, angles, U, Wc, Zc, m, R, t, cam, geo, rect_in)
        lead_rows = np.empty(H, np.int64)
        lead_rows[:near.size] = near
        lead_rows[near.size:] = static[::-1]
        _bands(bands, H, W, draw_beam, angles, U, Wc, Zc, m, u_line, R, t, cam, geo, rad_front, rad_top,
               u_rad, lamps, lamp_w, lamp, Es, V, Dx, Dy, Dz, centres, eye, rect_in, stage, yw, corners,
               slopes, Ef, Et, iv, fv, E_o, cmin, cmax, wr0, wr1, out, level_q, sigma_q, tone_level,
               tone_sigma, mode, key, ztab, bank, bank_off, bank_sign, s32, E, static, lead_rows,
               np.int64(near.size), done)
        # rows guessed wrong (drawn static, showing the beam or the ball): drawn again here
        sr0, sr1, y0, y1 = iv[4], iv[5], iv[1], iv[3]
        n = 0
        for r in static:
            n += sr0 <= r <= sr1 or (has_rect and y0 <= r <= y1)
        rows = np.empty(n, np.int64)
        n = 0
        for r in static:
            if sr0 <= r <= sr1 or (has_rect and y0 <= r <= y1):
                rows[n] = r
                n += 1
    x0, y0, x1, y1, sr0, sr1 = iv[0], iv[1], iv[2], iv[3], iv[4], iv[5]
    _raster(out, level_q, sigma_q, Es, V, tone_level, tone_sigma, mode, key, ztab, bank, bank_off,
            bank_sign, sr0, sr1, cmin, cmax, wr0, wr1, yw, corners, slopes, Ef, Et, fv[0], fv[1], iw,
            s32, has_rect, x0, y0, x1, y1, E, rows, np.int64(0), np.int64(1), done, np.int64(rows.size))
    return iv[:4].copy(), np.zeros((0, 0), np.float32)


# --- signatures compiled by KernelSet.load ----------------------------------------------------
def _arr(dtype, ndim):
    return nt.Array(dtype, ndim, "C")


_u8_2, _u16_2, _f32_2 = _arr(nt.uint8, 2), _arr(nt.uint16, 2), _arr(nt.float32, 2)
_u16_1, _i16_1, _f64_1, _f64_2 = _arr(nt.uint16, 1), _arr(nt.int16, 1), _arr(nt.float64, 1), _arr(nt.float64, 2)
_i64_1 = _arr(nt.int64, 1)

SIGNATURES = [
    (frame, [nt.Tuple((_i64_1, _f32_2))(
        _u8_2, _u16_2, _u16_2, _f32_2, _f32_2, _f32_2, _f32_2, _f32_2, _u16_1, _u16_1,
        nt.int64, nt.uint64, _i16_1, _i16_1, nt.int64, nt.int64,
        nt.boolean, _f64_1, _f64_1, _f64_1, _f64_1, nt.int64, _f64_1, _f64_2, _f64_1, _f64_1, _f64_1,
        _f64_2, _f64_2, _f64_1, _f64_2, _f64_1, nt.float64, _f64_2, _f64_1, _i64_1, _f32_2, nt.int64,
        nt.int64)]),
]


#: each listed kernel's compile time, s (one after the other from an empty cache, this project's
#: 2-core machine, `benchmarks/bench_startup.py --per-kernel`): only their order matters, for the first run's pool
#: (``calibration.compiled._schedule``: the longest first; under 0.3 s compiled by every process)
COMPILE_SECONDS = {"frame": 30.4}
