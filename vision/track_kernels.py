"""The tracking path's compiled kernels (numba, nopython, ``cache=True``): the sub-pixel disc fit,
the size check, the beam-edge fit and the pixel-to-metre map, one call each.

What this module is for: the arithmetic of :func:`vision.subpixel.refine_disc`,
:func:`vision.subpixel.profile_radius`, ``vision.beam_angle._fit`` and
:func:`vision.measure.measurement_from_detection` when the compiled kernels are selected
(:mod:`vision.kernels`). Each kernel does what its numpy reference does, in the same order, on
the same samples: the image is sampled as ``cv2.remap`` (OpenCV 5's bilinear kernel: float32
weights, fused multiply-adds, round half to even), lens distortion is removed as
``cv2.undistortPoints`` does it. What differs is only the order of a few float64 sums (BLAS's
against a loop) and the orthonormal bases of the edge model (their own QR here, built on first
use and kept in a cache), which moves results by rounding (~1e-12 px; the tests compare).
Import it only through :data:`vision.kernels.TRACK_KERNELS` (it imports numba). Not for the
method (the reference modules' docstrings) or for the full-frame search (``search_kernels``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt
from numba.extending import intrinsic

from calibration.lens_kernels import distort_normalised
from vision.search_kernels import SIGNATURES as _SEARCH_SIGNATURES
from vision.search_kernels import coarse_levels, label_blobs  # noqa: F401  (re-exported: one kernel set)

# (the GIL is kept: refine_disc updates the edge models' cache, which two threads must not do at once)
_JIT = dict(cache=True, error_model="numpy")
_SQRT1_2 = 0.7071067811865476
_NAN = np.nan
BORDER_CONSTANT, BORDER_REPLICATE = 0, 1
_ROUND32 = np.float32(12582912.0)

# status codes of the kernels' results
FAIL, OK, FALLBACK = 0, 1, 2


@intrinsic
def _fma32(typingctx, a, b, c):
    """a * b + c in float32 with one rounding (what OpenCV's ``v_fma`` does on this CPU)."""
    sig = nt.float32(nt.float32, nt.float32, nt.float32)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


# --- image sampling (cv2.remap, INTER_LINEAR, float32 maps) ---------------------------------
@njit(**_JIT)
def _sample(img, x0, y0, w, h, sx, sy, border):
    """One bilinear sample of the ``w x h`` window at (x0, y0) of ``img`` at window coordinates
    (sx, sy) (float32), as ``cv2.remap`` of that window computes it: 0..255 as float."""
    # floor by truncation (math.floor of a float32 is a libm call here, twice a sample)
    ix = int(sx)
    iy = int(sy)
    if np.float32(ix) > sx:
        ix -= 1
    if np.float32(iy) > sy:
        iy -= 1
    ax = sx - np.float32(ix)
    ay = sy - np.float32(iy)
    if 0 <= ix < w - 1 and 0 <= iy < h - 1:
        p00 = img[y0 + iy, x0 + ix]
        p01 = img[y0 + iy, x0 + ix + 1]
        p10 = img[y0 + iy + 1, x0 + ix]
        p11 = img[y0 + iy + 1, x0 + ix + 1]
    elif border == BORDER_REPLICATE:
        xa = min(max(ix, 0), w - 1)
        xb = min(max(ix + 1, 0), w - 1)
        ya = min(max(iy, 0), h - 1)
        yb = min(max(iy + 1, 0), h - 1)
        p00 = img[y0 + ya, x0 + xa]
        p01 = img[y0 + ya, x0 + xb]
        p10 = img[y0 + yb, x0 + xa]
        p11 = img[y0 + yb, x0 + xb]
    else:   # constant 0 outside
        if ix + 1 > w or ix + 1 < 0 or iy + 1 > h or iy + 1 < 0:
            return 0.0
        in0x, in1x = 0 <= ix < w, 0 <= ix + 1 < w
        in0y, in1y = 0 <= iy < h, 0 <= iy + 1 < h
        p00 = img[y0 + iy, x0 + ix] if (in0x and in0y) else np.uint8(0)
        p01 = img[y0 + iy, x0 + ix + 1] if (in1x and in0y) else np.uint8(0)
        p10 = img[y0 + iy + 1, x0 + ix] if (in0x and in1y) else np.uint8(0)
        p11 = img[y0 + iy + 1, x0 + ix + 1] if (in1x and in1y) else np.uint8(0)
    f00, f01 = np.float32(p00), np.float32(p01)
    f10, f11 = np.float32(p10), np.float32(p11)
    v0 = _fma32(ax, f01 - f00, f00)
    v1 = _fma32(ax, f11 - f10, f10)
    v0 = _fma32(ay, v1 - v0, v0)
    # round half to even (saturate_cast<uchar>): adding and removing 1.5 * 2^23 leaves the
    # nearest integer, ties to even, for |v| < 2^22; the weights keep v within [0, 255]
    # but for rounding, and a negative one saturates to 0
    v = (v0 + _ROUND32) - _ROUND32
    return min(max(float(v), 0.0), 255.0)


@njit(**_JIT)
def _sample_many(img, x0, y0, w, h, mx, my, N, out, wk, border):
    """out[q] = the sample of the ``w x h`` window at (x0, y0) of ``img`` at window coordinates
    (mx[q], my[q]), q < N, with this border: ``_sample``'s numbers, in passes over the samples
    instead of one sample at a time: the cells (as offsets into the image's pixels) and weights
    (vectorised), the four pixels of each (loads), the interpolation and rounding (vectorised);
    a sample outside the window's interior then takes ``_sample`` (a sample inside computes the
    same either way). ``wk``: work arrays (``_sample_work``), at least N long. About 2.5x as
    fast as a ray at a time for the disc fit's ~1 700 samples."""
    IB, INS, AX, AY, P00, P01, P10, P11 = wk
    w1, h1 = np.float32(w - 1), np.float32(h - 1)
    zero = np.float32(0.0)
    if w < 2 or h < 2:
        for q in range(N):
            out[q] = _sample(img, x0, y0, w, h, mx[q], my[q], border)
        return
    stride = img.shape[1]
    flat = img.reshape(img.size)
    base = y0 * stride + x0
    for q in range(N):
        sx, sy = mx[q], my[q]
        ins = (sx >= zero) & (sy >= zero) & (sx < w1) & (sy < h1)
        INS[q] = ins
        sx = sx if ins else zero               # (a cell inside, for the loads; redone below)
        sy = sy if ins else zero
        ix, iy = np.int32(sx), np.int32(sy)    # (non-negative: truncation is the floor)
        AX[q] = sx - np.float32(ix)
        AY[q] = sy - np.float32(iy)
        IB[q] = base + np.int64(iy) * stride + np.int64(ix)
    for q in range(N):
        b = IB[q]
        P00[q], P01[q] = flat[b], flat[b + 1]
        P10[q], P11[q] = flat[b + stride], flat[b + stride + 1]
    for q in range(N):
        ax, ay = AX[q], AY[q]
        f00, f01, f10, f11 = np.float32(P00[q]), np.float32(P01[q]), np.float32(P10[q]), np.float32(P11[q])
        v0 = _fma32(ax, f01 - f00, f00)
        v1 = _fma32(ax, f11 - f10, f10)
        v0 = _fma32(ay, v1 - v0, v0)
        out[q] = max(float((v0 + _ROUND32) - _ROUND32), 0.0)
    for q in range(N):
        if not INS[q]:
            out[q] = _sample(img, x0, y0, w, h, mx[q], my[q], border)


@njit(**_JIT)
def _sample_work(n):
    """Work arrays of ``_sample_many`` for n samples."""
    return (np.empty(n, np.int64), np.empty(n, np.bool_), np.empty(n, np.float32), np.empty(n, np.float32),
            np.empty(n, np.uint8), np.empty(n, np.uint8), np.empty(n, np.uint8), np.empty(n, np.uint8))


@njit(**_JIT)
def sample_rows(img, mx, my, border):
    """``cv2.remap(img, mx, my, INTER_LINEAR, border)`` as float64 (for the tests)."""
    H, W = img.shape
    out = np.empty(mx.shape)
    for i in range(mx.shape[0]):
        for j in range(mx.shape[1]):
            out[i, j] = _sample(img, 0, 0, W, H, mx[i, j], my[i, j], border)
    return out


# --- small statistics -------------------------------------------------------------------------
@njit(**_JIT)
def _select(b, n, k):
    """Partially order b[:n] in place so that b[k] is its k-th smallest and b[:k] the smaller ones
    (Hoare's quickselect; a small kernel compiles in a fraction of np.sort's time)."""
    lo, hi = 0, n - 1
    while lo < hi:
        pivot = b[(lo + hi) // 2]
        i, j = lo, hi
        while i <= j:
            while b[i] < pivot:
                i += 1
            while b[j] > pivot:
                j -= 1
            if i <= j:
                b[i], b[j] = b[j], b[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            break
    return b[k]


@njit(**_JIT)
def _median(a, n):
    """Median of a[:n] (vision.small_arrays.median), float64; a[:n] is reordered."""
    k = n // 2
    hi = _select(a, n, k)
    if n % 2:
        return float(hi)
    lo = a[0]
    for i in range(1, k):       # the largest of the k smaller ones
        lo = max(lo, a[i])
    return 0.5 * float(lo + hi)


@njit(**_JIT)
def _hist_median(hist, n, offset, scale):
    """The median of n values counted in ``hist`` (value ``(bin - offset) * scale``), as
    small_arrays.median gives it (the mean of the middle two for an even n)."""
    k = n // 2
    lo = hi = -1
    acc = 0
    for b in range(hist.size):
        c = hist[b]
        if c == 0:
            continue
        if lo < 0 and acc + c > k - 1:
            lo = b
        if acc + c > k:
            hi = b
            break
        acc += c
    if n % 2:
        return (hi - offset) * scale
    return 0.5 * ((lo - offset) * scale + (hi - offset) * scale)


# --- lens and plane maps (calibration.camera_model, beam_map, silhouette) ---------------------
@njit(**_JIT)
def undistort(u, v, cam):
    """``cv2.undistortPoints(..., P=K, criteria=(COUNT | EPS, 100, 1e-9))`` of one pixel; ``cam``
    = fx, fy, cx, cy, has_distortion, k[0..11] (OpenCV's order, no tilt)."""
    fx, fy, cx, cy = cam[0], cam[1], cam[2], cam[3]
    if cam[4] == 0.0:
        return u, v
    k = cam[5:17]
    ifx, ify = 1.0 / fx, 1.0 / fy
    x = (u - cx) * ifx
    y = (v - cy) * ify
    x0, y0 = x, y
    error = 1.7976931348623157e308
    for _ in range(100):
        if error < 1e-9:
            break
        r2 = x * x + y * y
        icdist = (1 + ((k[7] * r2 + k[6]) * r2 + k[5]) * r2) / (1 + ((k[4] * r2 + k[1]) * r2 + k[0]) * r2)
        if icdist < 0:
            x = (u - cx) * ifx
            y = (v - cy) * ify
            break
        deltaX = 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x) + k[8] * r2 + k[9] * r2 * r2
        deltaY = k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y + k[10] * r2 + k[11] * r2 * r2
        x = (x0 - deltaX) * icdist
        y = (y0 - deltaY) * icdist
        xd, yd = distort_normalised(x, y, k)
        ex = xd * fx + cx - u
        ey = yd * fy + cy - v
        error = math.sqrt(ex * ex + ey * ey)
    return fx * x + cx, fy * y + cy


@njit(**_JIT)
def _homography(H, px, py):
    w = H[2, 0] * px + H[2, 1] * py + H[2, 2]
    return (H[0, 0] * px + H[0, 1] * py + H[0, 2]) / w, (H[1, 0] * px + H[1, 1] * py + H[1, 2]) / w


# --- the edge model's bases (vision.subpixel._bases) ------------------------------------------
@njit(**_JIT)
def _ndtr(a):
    """Standard normal CDF, scipy.special.ndtr's formula."""
    x = a * _SQRT1_2
    z = abs(x)
    if z < _SQRT1_2:
        return 0.5 + 0.5 * math.erf(x)
    y = 0.5 * math.erfc(z)
    return 1.0 - y if x > 0 else y


@njit(**_JIT)
def _model_size(m, e_n):
    return 2 * (m + e_n - 1) + 20 * e_n


@njit(**_JIT)
def _make_bases(out, m, n_in, e_n, step, sigma):
    """The edge model of subpixel._bases (4 levels: ``(1 - S, (1 - S) u, S, S u)``, ``u`` the
    sample's offset from the trial edge) into ``out`` (flat, ``_model_size``):

    * ``g[k], h[k]`` = S(u), S(u) u at ``u = d0 - e_lo + step (k - e_n + 1)`` (k < m + e_n - 1):
      the two columns that vary, by sample minus edge index (every other column is a sum of
      these, 1 and u);
    * per trial edge, ``R^-1`` (4 x 4, of the QR of its design matrix: ``Q^T p = R^-T X^T p``)
      and the row giving the step height from ``Q^T p`` (``R^-1[0] - R^-1[2]``).

    R from modified Gram-Schmidt, twice (orthogonal to rounding for these 4 well-conditioned
    columns); its signs may differ from LAPACK's, which changes neither a residual nor a height.
    """
    d0 = -step * n_in
    e_lo = -step * (e_n // 2)
    L = m + e_n - 1
    for kk in range(L):
        u = (d0 - e_lo) + step * (kk - (e_n - 1))
        S = _ndtr(u / sigma)
        out[kk] = S
        out[L + kk] = S * u
    X = np.empty((m, 4))
    Qc = np.empty((m, 4))
    v = np.empty(m)
    R = np.zeros((4, 4))
    Ri = np.zeros((4, 4))
    base = 2 * L
    for j in range(e_n):
        e = e_lo + step * j
        for t in range(m):
            u = (d0 + step * t) - e
            S = out[t - j + e_n - 1]
            X[t, 0] = 1 - S
            X[t, 1] = (1 - S) * u
            X[t, 2] = S
            X[t, 3] = S * u
        for a_ in range(4):       # (loops, not slice assignments: those bring numba's error
            for c in range(4):    # formatting and a second of compiling)
                R[a_, c] = 0.0
                Ri[a_, c] = 0.0
        for c in range(4):
            for t in range(m):
                v[t] = X[t, c]
            for _ in range(2):
                for cc in range(c):
                    dot = 0.0
                    for t in range(m):
                        dot += Qc[t, cc] * v[t]
                    R[cc, c] += dot
                    for t in range(m):
                        v[t] -= dot * Qc[t, cc]
            nrm = 0.0
            for t in range(m):
                nrm += v[t] * v[t]
            nrm = math.sqrt(nrm)
            R[c, c] = nrm
            for t in range(m):
                Qc[t, c] = v[t] / nrm
        # R^-1, upper triangular, column by column
        for c in range(4):
            for rr in range(c, -1, -1):
                acc = 1.0 if rr == c else 0.0
                for q in range(rr + 1, c + 1):
                    acc -= R[rr, q] * Ri[q, c]
                Ri[rr, c] = acc / R[rr, rr]
        o = base + 20 * j
        for a_ in range(4):
            for c in range(4):
                out[o + 4 * a_ + c] = Ri[a_, c]
            out[o + 16 + a_] = Ri[0, a_] - Ri[2, a_]


@njit(**_JIT)
def _bases(cache, m, n_in, e_n, step, sigma):
    """One edge model (``_make_bases``) from the cache (``new_bases_cache``: keys, slots, pool,
    counters), made and stored on a miss; a full cache starts again empty."""
    keys, slots, pool, state = cache
    ne = state[0]
    for q in range(ne):
        if (keys[q, 0] == m and keys[q, 1] == n_in and keys[q, 2] == e_n
                and keys[q, 4] == step and keys[q, 5] == sigma):
            o = slots[q, 0]
            return pool[o:o + slots[q, 1]]
    size = _model_size(m, e_n)
    if size > pool.size:
        B = np.empty(size)
        _make_bases(B, m, n_in, e_n, step, sigma)
        return B
    if ne >= keys.shape[0] or state[1] + size > pool.size:
        ne = 0
        state[1] = 0
    o = state[1]
    B = pool[o:o + size]
    _make_bases(B, m, n_in, e_n, step, sigma)
    keys[ne, 0], keys[ne, 1], keys[ne, 2], keys[ne, 3], keys[ne, 4], keys[ne, 5] = m, n_in, e_n, 4, step, sigma
    slots[ne, 0], slots[ne, 1] = o, size
    state[0] = ne + 1
    state[1] = o + size
    return B


@njit(fastmath={"contract"}, **_JIT)      # (fused multiply-adds: rounding-level changes only)
def _ray_sums(PT, n, m, d0, step, pp, sp, sdp):
    """Per ray (``PT``: (m, n), a ray per column) the sums of p^2, p and the sample offset times
    p, over the samples in order (``_project``'s; they do not depend on the edge model)."""
    for i in range(n):
        pp[i] = 0.0
        sp[i] = 0.0
        sdp[i] = 0.0
    for t in range(m):
        row = PT[t]
        dt = d0 + step * t
        for i in range(n):
            pp[i] += row[i] * row[i]
            sp[i] += row[i]
            sdp[i] += dt * row[i]


@njit(fastmath={"contract"}, **_JIT)      # (fused multiply-adds: rounding-level changes only)
def _project(PT, n, m, B, e_n, d0, e_lo, step, pp, sp, sdp, A, Bv, resT, zT, sums_done):
    """Residuals of every ray (``PT``: (m, n), a ray per column) on every trial edge, ``resT``
    (e_n, n), and the projections ``Q^T p`` (4 per edge, ``zT``: (4 e_n, n)).

    ``X^T p`` takes two sums per edge (of S p and S u p; the others are sums of p and of the
    sample offset times p, once per ray: ``_ray_sums``, here unless ``sums_done``: the width
    choice projects the same rays on several models), then ``Q^T p = R^-T X^T p``. The loops
    over the rays are innermost: independent sums, vectorised, each summed over the samples in
    order, four samples a pass; two trial edges a pass over the samples (each sample row loaded
    once for both: the loop was bound by its loads and stores), each edge's sums the same
    operations in the same order as one edge at a time."""
    L = m + e_n - 1
    if not sums_done:
        _ray_sums(PT, n, m, d0, step, pp, sp, sdp)
    A2 = np.empty(n)
    B2 = np.empty(n)
    m4 = m - m % 4
    j = 0
    while j + 1 < e_n:
        for i in range(n):
            A[i] = 0.0
            Bv[i] = 0.0
            A2[i] = 0.0
            B2[i] = 0.0
        off = e_n - 1 - j          # (edge j + 1: off - 1)
        for t in range(0, m4, 4):
            g0, g1, g2, g3 = B[t + off], B[t + 1 + off], B[t + 2 + off], B[t + 3 + off]
            h0, h1, h2, h3 = B[L + t + off], B[L + t + 1 + off], B[L + t + 2 + off], B[L + t + 3 + off]
            k0, k1, k2, k3 = B[t - 1 + off], g0, g1, g2
            l0, l1, l2, l3 = B[L + t - 1 + off], h0, h1, h2
            r0, r1, r2, r3 = PT[t], PT[t + 1], PT[t + 2], PT[t + 3]
            for i in range(n):
                p0, p1, p2, p3 = r0[i], r1[i], r2[i], r3[i]
                A[i] = (((A[i] + g0 * p0) + g1 * p1) + g2 * p2) + g3 * p3
                Bv[i] = (((Bv[i] + h0 * p0) + h1 * p1) + h2 * p2) + h3 * p3
                A2[i] = (((A2[i] + k0 * p0) + k1 * p1) + k2 * p2) + k3 * p3
                B2[i] = (((B2[i] + l0 * p0) + l1 * p1) + l2 * p2) + l3 * p3
        for t in range(m4, m):
            g0, h0 = B[t + off], B[L + t + off]
            k0, l0 = B[t - 1 + off], B[L + t - 1 + off]
            r0 = PT[t]
            for i in range(n):
                A[i] += g0 * r0[i]
                Bv[i] += h0 * r0[i]
                A2[i] += k0 * r0[i]
                B2[i] += l0 * r0[i]
        _edge_projections(j, n, e_n, m, B, e_lo, step, pp, sp, sdp, A, Bv, resT, zT)
        _edge_projections(j + 1, n, e_n, m, B, e_lo, step, pp, sp, sdp, A2, B2, resT, zT)
        j += 2
    if j < e_n:
        for i in range(n):
            A[i] = 0.0
            Bv[i] = 0.0
        off = e_n - 1 - j
        for t in range(0, m4, 4):
            g0, g1, g2, g3 = B[t + off], B[t + 1 + off], B[t + 2 + off], B[t + 3 + off]
            h0, h1, h2, h3 = B[L + t + off], B[L + t + 1 + off], B[L + t + 2 + off], B[L + t + 3 + off]
            r0, r1, r2, r3 = PT[t], PT[t + 1], PT[t + 2], PT[t + 3]
            for i in range(n):
                A[i] = (((A[i] + g0 * r0[i]) + g1 * r1[i]) + g2 * r2[i]) + g3 * r3[i]
                Bv[i] = (((Bv[i] + h0 * r0[i]) + h1 * r1[i]) + h2 * r2[i]) + h3 * r3[i]
        for t in range(m4, m):
            g0, h0 = B[t + off], B[L + t + off]
            r0 = PT[t]
            for i in range(n):
                A[i] += g0 * r0[i]
                Bv[i] += h0 * r0[i]
        _edge_projections(j, n, e_n, m, B, e_lo, step, pp, sp, sdp, A, Bv, resT, zT)


@njit(fastmath={"contract"}, **_JIT)      # (fused multiply-adds: rounding-level changes only)
def _edge_projections(j, n, e_n, m, B, e_lo, step, pp, sp, sdp, A, Bv, resT, zT):
    """Trial edge j's projections and residuals from its two sums (``_project``)."""
    e = e_lo + step * j
    o = 2 * (m + e_n - 1) + 20 * j
    r00, r01, r02, r03 = B[o], B[o + 1], B[o + 2], B[o + 3]
    r11, r12, r13 = B[o + 5], B[o + 6], B[o + 7]
    r22, r23, r33 = B[o + 10], B[o + 11], B[o + 15]
    z0r, z1r, z2r, z3r, rr = zT[4 * j], zT[4 * j + 1], zT[4 * j + 2], zT[4 * j + 3], resT[j]
    for i in range(n):
        b0 = sp[i] - A[i]
        b1 = (sdp[i] - e * sp[i]) - Bv[i]
        b2 = A[i]
        b3 = Bv[i]
        z0 = r00 * b0
        z1 = r01 * b0 + r11 * b1
        z2 = r02 * b0 + r12 * b1 + r22 * b2
        z3 = r03 * b0 + r13 * b1 + r23 * b2 + r33 * b3
        z0r[i], z1r[i], z2r[i], z3r[i] = z0, z1, z2, z3
        rr[i] = pp[i] - (z0 * z0 + z1 * z1 + z2 * z2 + z3 * z3)


@njit(**_JIT)
def _best_edges(resT, zT, B, n, m, e_n, step, e_lo, best, height):
    """subpixel._best_edges: the parabola-refined best edge per ray (NaN on the grid's border)
    and the step height at the best grid point."""
    base = 2 * (m + e_n - 1)
    for i in range(n):
        ib = 0
        rb = resT[0, i]
        for j in range(1, e_n):
            if resT[j, i] < rb:
                rb = resT[j, i]
                ib = j
        ic = min(max(ib, 1), e_n - 2)
        r0, r1, r2 = resT[ic - 1, i], resT[ic, i], resT[ic + 1, i]
        den = r0 - 2 * r1 + r2
        sh = 0.5 * (r0 - r2) / den if den > 0 else 0.0
        b = (e_lo + step * ic) + step * min(max(sh, -1.0), 1.0)
        o = base + 20 * ic + 16
        h = 0.0
        for c in range(4):
            h += B[o + c] * zT[4 * ic + c, i]
        best[i] = _NAN if (ib == 0 or ib == e_n - 1) else b
        height[i] = h


# --- weighted least squares of the circle (subpixel._gram, _solve_gram, _inv3_lower_right) ----
@njit(**_JIT)
def _gram(Ae, w, n, k1, G):
    for a in range(k1):
        for b in range(k1):
            s = 0.0
            for i in range(n):
                s += (Ae[i, a] * w[i]) * Ae[i, b]
            G[a, b] = s


@njit(**_JIT)
def _solve_gram(G, k, has_prior, p0, pw, sol):
    """subpixel._solve_gram: closed form for 2 or 3 unknowns, a 1e-9 ridge."""
    if k == 2:
        a, c, d = G[0, 0], G[0, 1], G[1, 1]
        b0, b1 = G[0, 2], G[1, 2]
        if has_prior:
            a += pw
            b0 += pw * p0
        a, d = a + 1e-9, d + 1e-9
        det = a * d - c * c
        sol[0] = (d * b0 - c * b1) / det
        sol[1] = (a * b1 - c * b0) / det
        return
    a, bb, c = G[0, 0], G[0, 1], G[0, 2]
    d, e_ = G[1, 1], G[1, 2]
    f = G[2, 2]
    x, y, z = G[0, 3], G[1, 3], G[2, 3]
    if has_prior:
        a += pw
        x += pw * p0
    a, d, f = a + 1e-9, d + 1e-9, f + 1e-9
    A11, A12, A13 = d * f - e_ * e_, c * e_ - bb * f, bb * e_ - c * d
    A22, A23, A33 = a * f - c * c, bb * c - a * e_, a * d - bb * bb
    det = a * A11 + bb * A12 + c * A13
    sol[0] = (A11 * x + A12 * y + A13 * z) / det
    sol[1] = (A12 * x + A22 * y + A23 * z) / det
    sol[2] = (A13 * x + A23 * y + A33 * z) / det


@njit(**_JIT)
def _residuals(Ae, n, k, sol, res):
    """e - A p: the reference's ``Ae @ [-p..., 1]``."""
    for i in range(n):
        s = 0.0
        for j in range(k):
            s += Ae[i, j] * (-sol[j])
        res[i] = s + Ae[i, k] * 1.0


@njit(**_JIT)
def _wls(Ae, w, n, k, G, sol, res):
    _gram(Ae, w, n, k + 1, G)
    _solve_gram(G, k, False, 0.0, 0.0, sol)
    _residuals(Ae, n, k, sol, res)


@njit(**_JIT)
def _abs_median(res, good, n, buf):
    cnt = 0
    for i in range(n):
        if good[i]:
            buf[cnt] = abs(res[i])
            cnt += 1
    return _median(buf, cnt)


# --- the sub-pixel disc fit (vision.subpixel.refine_disc) -------------------------------------
@njit(**_JIT)
def _sample_disc(img, xa, ya, wc, hc, dx_c, dy_c, r, c, s, rel, m, d0, step, PT, MX, MY, wk):
    """The rays' samples (subpixel._ray_offsets, then cv2.remap of the crop at (xa, ya) with its
    border replicated): ``PT`` (m, n), a ray per column; ``MX``, ``MY`` (float32) and ``wk``
    (``_sample_work``): work arrays of at least m n."""
    n = c.size
    for t in range(m):              # (rays innermost: contiguous, vectorised)
        dt = d0 + step * t
        for i in range(n):
            rad = max(r * rel[i] + dt, 0.0)
            MX[t * n + i] = np.float32(c[i] * rad + dx_c)
            MY[t * n + i] = np.float32(s[i] * rad + dy_c)
    _sample_many(img, xa, ya, wc, hc, MX, MY, m * n, PT.reshape(m * n), wk, BORDER_REPLICATE)


@njit(**_JIT)
def _choose_width(cache, PT, n, m, n_in, e_n, d0, e_lo, step, sigmas, n_narrow, wide_frac, r, w):
    """subpixel._edges_choose: the edge width (of those tried at radius r) whose better half of
    the rays fits best; ``w`` = the work arrays of ``_project``, whose ``resT`` and ``zT`` are
    left holding the winner's residuals and projections."""
    pp, sp_, sdp, Acc, Bcc, resT, zT = w
    hh = max(1, n // 2)
    best_tot = np.inf
    best_q = -1
    rmin = np.empty(n)
    res_q = np.empty((resT.shape[0], n))
    z_q = np.empty((zT.shape[0], n))
    for q in range(sigmas.size):
        if not (q < n_narrow or sigmas[q] <= wide_frac * r):
            continue
        B = _bases(cache, m, n_in, e_n, step, sigmas[q])
        if best_q < 0:
            _ray_sums(PT, n, m, d0, step, pp, sp_, sdp)          # (once: the same rays each time)
        _project(PT, n, m, B, e_n, d0, e_lo, step, pp, sp_, sdp, Acc, Bcc, res_q, z_q, True)
        resT_q = res_q
        for i in range(n):
            rmin[i] = resT_q[0, i]
        for j in range(1, e_n):
            for i in range(n):
                rmin[i] = min(rmin[i], resT_q[j, i])
        tot = 0.0
        if hh < n:
            _select(rmin, n, hh - 1)
            for i in range(hh):
                tot += rmin[i]
        else:
            for i in range(n):
                tot += rmin[i]
        if best_q < 0 or tot < best_tot:
            best_tot, best_q = tot, q
            for j in range(resT.shape[0]):    # (the winner's, so that it need not be projected again)
                for i in range(n):
                    resT[j, i] = res_q[j, i]
            for j in range(zT.shape[0]):
                for i in range(n):
                    zT[j, i] = z_q[j, i]
    return sigmas[best_q]


@njit(**_JIT)
def _circle_fit(e, height, c, s, n, k, min_contrast, min_ray_fraction, with_prior, prior_px, r,
                sol, sol2, res, G, Ae, ah, buf, wts, tw, good):
    """One pass's edges -> the circle's correction (subpixel.refine_disc, step 3): the rays
    weighted by their squared step, Tukey-reweighted twice, outliers dropped, the prior beside.
    ``sol`` gets (dr, dx, dy) (or (dx, dy) for k = 2), ``sol2`` the same without the prior, ``G``
    the last Gram matrix, ``res`` the residuals; ``ah``, ``buf``, ``wts``, ``tw`` (float) and
    ``good`` (bool): work arrays of n (every entry written before it is read). Returns (ok, rays
    used, median contrast)."""
    cnt = 0
    for i in range(n):
        ah[i] = abs(height[i])
        if not math.isnan(e[i]):
            buf[cnt] = ah[i]
            cnt += 1
    need = max(6.0, min_ray_fraction * n)
    if cnt < need:
        return False, 0, 0.0
    con_med = _median(buf, cnt)
    lim = max(min_contrast, min_ray_fraction * con_med)
    cnt = 0
    for i in range(n):
        good[i] = not math.isnan(e[i]) and ah[i] > lim
        cnt += good[i]
    if cnt < need:
        return False, 0, con_med
    for i in range(n):
        if k == 3:
            Ae[i, 0] = 1.0
            Ae[i, 1] = c[i]
            Ae[i, 2] = s[i]
        else:
            Ae[i, 0] = c[i]
            Ae[i, 1] = s[i]
        Ae[i, k] = e[i] if good[i] else 0.0
        wts[i] = ah[i] * ah[i] * good[i]
    _wls(Ae, wts, n, k, G, sol, res)
    for _ in range(2):
        sg = max(1.4826 * _abs_median(res, good, n, buf), 0.05)
        for i in range(n):
            u = res[i] / (4.685 * sg)
            u2 = u * u
            q = 1 - u2          # (squares written out: ``** 2`` is a libm pow call here)
            tw[i] = wts[i] * (q * q if u2 < 1 else 0.0)
        _wls(Ae, tw, n, k, G, sol, res)
    sg = 1.4826 * _abs_median(res, good, n, buf) + 0.01
    lim = max(3.0 * sg, 0.15)
    cnt = 0
    for i in range(n):
        good[i] = good[i] and abs(res[i]) < lim
        cnt += good[i]
    if cnt < need:
        return False, 0, con_med
    for i in range(n):
        wts[i] = ah[i] * ah[i] * good[i]
    _gram(Ae, wts, n, k + 1, G)
    p0 = pw = 0.0
    if with_prior:
        ss = 0.0
        for i in range(n):
            ss += wts[i] * (res[i] * res[i])
        kap = ss / max(cnt - 3, 1)
        p0 = prior_px[0] - r
        q = prior_px[1] * prior_px[0]
        pw = kap / (q * q)
    _solve_gram(G, k, with_prior, p0, pw, sol)
    _residuals(Ae, n, k, sol, res)
    _solve_gram(G, k, False, 0.0, 0.0, sol2)
    # the weights and the rays kept, for the covariance
    for i in range(n):
        e[i] = wts[i]
        height[i] = 1.0 if good[i] else 0.0
    return True, cnt, con_med


@njit(**_JIT)
def _mean(a, n):
    """np.mean of a[:n], n <= 128: numpy's pairwise sum (eight running sums) to the bit."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res / n
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    while i < n - (n % 8):
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res / n


@njit(**_JIT)
def refine_disc(img, x, y, r, c, s, sa, sb, sd, has_shape, half_width, first_extra, iterations, step,
                min_contrast, min_ray_fraction, prior_px, prior_sigma, edge_sigma, sigmas, n_narrow,
                wide_frac, cache):
    """refine_disc's iterations (from its ray set on): (status, x, y, r, cov_xx, cov_xy, cov_yy,
    used, contrast, rms, edge_sigma, r_free); status FAIL (the reference's ``_FAIL``) or OK.

    The rays' relative radii come from the silhouette conic ``[[sa, sb], [sb, sd]]`` when
    ``has_shape`` (subpixel._rays' arithmetic: the same numbers), else are 1 (a circle).

    ``prior_px`` 0 = no radius prior; ``edge_sigma`` NaN = chosen in the first iteration from
    ``sigmas[:n_narrow]`` and those of the rest at most ``wide_frac * r``; no ``final_flat``, no
    ``robust_start`` (the caller falls back to the reference for those).
    """
    nan = _NAN
    H, W = img.shape
    n = c.size
    rel = np.ones(n)
    if has_shape:
        det = sa * sd - sb * sb
        for i in range(n):
            rel[i] = math.sqrt(det / ((sd * c[i] * c[i] - 2.0 * sb * c[i] * s[i]) + sa * s[i] * s[i]))
        rmean = _mean(rel, n)
        for i in range(n):
            rel[i] = rel[i] / rmean
    has_prior = prior_px > 0
    choose_any = math.isnan(edge_sigma)
    sig_e = edge_sigma
    used, con_med, rms, r_free = 0, 0.0, nan, nan
    cxx = cxy = cyy = nan
    fail = (FAIL, nan, nan, nan, nan, nan, nan, 0, 0.0, nan, nan, nan)
    e = np.empty(n)
    height = np.empty(n)
    res = np.empty(n)
    Ae = np.empty((n, 4))
    G = np.empty((4, 4))
    sol = np.zeros(3)
    sol2 = np.zeros(3)
    prior = np.array([prior_px, prior_sigma])
    # work arrays made once per call, not per pass: the samplers' and the samples' (for the
    # first pass's size, grown if a later pass needs more), the projections', the circle fit's
    MX, MY, wk, PTbuf = np.empty(0, np.float32), np.empty(0, np.float32), _sample_work(0), np.empty(0)
    pw_pp, pw_sp, pw_sdp, pw_A, pw_B = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    resbuf, zbuf = np.empty(0), np.empty(0)
    cf_ah, cf_buf, cf_wts, cf_tw, cf_good = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.bool_)
    for it in range(iterations):
        rng_e = half_width + (first_extra if it == 0 and iterations > 1 else 0.0)
        choose = choose_any and it == 0
        if not choose:
            rng_e = max(rng_e, 1.0 * sig_e)     # subpixel._RNG_SIGMAS
        rng_e = min(rng_e, 0.45 * r)
        max_sig = sig_e
        if choose:
            max_sig = 0.0
            for q in range(sigmas.size):
                if q < n_narrow or sigmas[q] <= wide_frac * r:
                    max_sig = max(max_sig, sigmas[q])
        hw = rng_e + 2.0 * max_sig + 0.5                 # subpixel._HWF
        hw_in = min(hw, rng_e + max(0.3 * r, 0.0 if choose else 2.0 * sig_e))
        e_n = int(np.rint(2 * rng_e / step)) + 1
        e_lo = -step * (e_n // 2)
        n_in = int(np.rint(hw_in / step))
        m = n_in + int(np.rint(hw / step)) + 1
        d0 = -step * n_in
        reach = r + hw + 2.0
        xa, xb = max(0, int(x - reach)), min(W, int(math.ceil(x + reach)) + 1)
        ya, yb = max(0, int(y - reach)), min(H, int(math.ceil(y + reach)) + 1)
        if xb - xa < 3 or yb - ya < 3:
            return fail
        if m * n > MX.size:
            MX, MY, wk, PTbuf = np.empty(m * n, np.float32), np.empty(m * n, np.float32), _sample_work(m * n), \
                np.empty(m * n)
        PT = PTbuf[:m * n].reshape((m, n))
        _sample_disc(img, xa, ya, xb - xa, yb - ya, x - xa, y - ya, r, c, s, rel, m, d0, step, PT, MX, MY, wk)
        if e_n * n > resbuf.size:
            resbuf, zbuf = np.empty(e_n * n), np.empty(4 * e_n * n)
        w = (pw_pp, pw_sp, pw_sdp, pw_A, pw_B, resbuf[:e_n * n].reshape((e_n, n)),
             zbuf[:4 * e_n * n].reshape((4 * e_n, n)))
        if choose:
            sig_e = _choose_width(cache, PT, n, m, n_in, e_n, d0, e_lo, step, sigmas, n_narrow, wide_frac, r, w)
        B = _bases(cache, m, n_in, e_n, step, sig_e)
        if not choose:
            _project(PT, n, m, B, e_n, d0, e_lo, step, w[0], w[1], w[2], w[3], w[4], w[5], w[6], False)
        _best_edges(w[5], w[6], B, n, m, e_n, step, e_lo, e, height)
        centre_only = (has_prior and it < iterations - 1
                       and prior_sigma * prior_px <= 0.5 * half_width)
        k = 2 if centre_only else 3
        ok, cnt, con_med = _circle_fit(e, height, c, s, n, k, min_contrast, min_ray_fraction,
                                       has_prior and not centre_only, prior, r, sol, sol2, res, G, Ae,
                                       cf_ah, cf_buf, cf_wts, cf_tw, cf_good)
        if not ok:
            return fail
        last = it == iterations - 1
        if last:
            r_free = r + (sol2[0] if not centre_only else 0.0)
        if centre_only:
            dr, dx, dy = 0.0, sol[0], sol[1]
        else:
            dr, dx, dy = sol[0], sol[1], sol[2]
        if abs(dx) > hw or abs(dy) > hw:
            return fail
        x, y, r = x + dx, y + dy, r + dr
        used = cnt
        if not last:
            continue
        # e, height now hold the weights and the rays kept (_circle_fit)
        ss = 0.0
        sq = 0.0
        for i in range(n):
            ss += e[i] * (res[i] * res[i])
            if height[i] != 0.0:
                sq += res[i] * res[i]
        kappa = ss / max(used - 3, 1)
        # the (x, y) block of the inverse normal matrix (the last pass fits the radius: k = 3)
        a, bb, cc = G[0, 0], G[0, 1], G[0, 2]
        d, e_, f = G[1, 1], G[1, 2], G[2, 2]
        A11, A12, A13 = d * f - e_ * e_, cc * e_ - bb * f, bb * e_ - cc * d
        A22, A23, A33 = a * f - cc * cc, bb * cc - a * e_, a * d - bb * bb
        det = a * A11 + bb * A12 + cc * A13
        if not (abs(det) > 1e-300) or not math.isfinite(det):
            return fail
        cxx, cxy, cyy = kappa * (A22 / det), kappa * (A23 / det), kappa * (A33 / det)
        rms = math.sqrt(sq / used)
    return (OK, x, y, r, cxx, cxy, cyy, used, con_med, rms, sig_e, r_free)


# --- the size check (vision.subpixel.profile_radius) ------------------------------------------
@njit(**_JIT)
def profile_radius(img, x, y, rad, cth, sth, step):
    """profile_radius from its radii and ray directions (the offsets are their products, as
    ``_profile_offsets``' outer products): the radius of the strongest mean |radial derivative|,
    parabola-refined (float32, as the reference); NaN at the ends."""
    H, W = img.shape
    nr, L = cth.size, rad.size
    if L < 5:
        return _NAN
    # (the samples are whole grey levels: their differences and sums are exact in any float type,
    # so the float32 mean is the float64 sum divided, then rounded, as numpy's mean computes it)
    gs = np.zeros(L - 2)
    N = nr * L
    rows = np.empty(N)
    mx = np.empty(N, np.float32)
    my = np.empty(N, np.float32)
    for i in range(nr):
        ci, si = cth[i], sth[i]
        for t in range(L):
            mx[i * L + t] = np.float32(x + ci * rad[t])
            my[i * L + t] = np.float32(y + si * rad[t])
    _sample_many(img, 0, 0, W, H, mx, my, N, rows, _sample_work(N), BORDER_REPLICATE)
    for i in range(nr):            # (the sums in the reference's order: ray after ray)
        for t in range(L - 2):
            gs[t] += abs(rows[i * L + t + 2] - rows[i * L + t])
    g = np.empty(L - 2, np.float32)
    for t in range(L - 2):
        g[t] = np.float32(gs[t] / nr)
    j = 0
    for t in range(1, L - 2):
        if g[t] > g[j]:
            j = t
    if j == 0 or j == L - 3:
        return _NAN
    den = g[j - 1] - np.float32(2) * g[j] + g[j + 1]
    sh = np.float32(0.5) * (g[j - 1] - g[j + 1]) / den if den < 0 else np.float32(0.0)
    return rad[1 + j] + step * min(max(float(sh), -1.0), 1.0)


# --- the beam's edge and angle (vision.beam_angle._fit) ---------------------------------------
@njit(**_JIT)
def _line(X, Y, w, keep, n):
    """beam_angle._line on the kept points: (a, b) of Y = a + b X, weighted."""
    sw64 = 0.0
    for i in range(n):
        if keep[i]:
            sw64 += w[i]
    sx = sy = 0.0
    for i in range(n):
        if keep[i]:
            sx += float(w[i]) * X[i]
            sy += float(w[i]) * Y[i]
    xm, ym = sx / sw64, sy / sw64
    sxx = sxy = 0.0
    for i in range(n):
        if keep[i]:
            xc = X[i] - xm
            sxx += float(w[i]) * (xc * xc)
            sxy += float(w[i]) * (xc * (Y[i] - ym))
    b = sxy / sxx if sxx > 0 else 0.0
    return ym - b * xm, b


@njit(**_JIT)
def beam_fit(img, pts_tab, nrm_tab, grid0, grid_step, angle, t, tm, ex_x, ex_y, ex_r, edge_offset,
             window, min_rows, min_step, min_snr, min_row_snr, cam, Hm, edge_floor):
    """beam_angle._fit at ``angle``: (status, angle, sigma, rows, edge offset); status FAIL
    (NO_ANGLE), OK, or FALLBACK (the angle is outside the geometry table: the caller computes it
    the reference's way)."""
    nan = _NAN
    fail = (FAIL, nan, nan, 0, nan)
    na, S = pts_tab.shape[0], pts_tab.shape[1]
    H, W = img.shape
    M = t.size
    if M < 4:           # fewer than 3 derivative samples: no peak to refine (a margin < 1.5 px)
        return fail
    u1 = (angle - grid0) / grid_step
    if not math.isfinite(u1):
        return (FALLBACK, nan, nan, 0, nan)
    i1 = int(math.floor(u1))
    if not (0 <= i1 < na - 1):
        return (FALLBACK, nan, nan, 0, nan)
    f1 = u1 - i1
    pts = np.empty((S, 2))
    nrm = np.empty((S, 2))      # (the plane's normal at the pivot's scale, beam_angle._geometry)
    nlen = np.empty(S)
    for q in range(S):
        for a in range(2):
            pts[q, a] = pts_tab[i1, q, a] + f1 * (pts_tab[i1 + 1, q, a] - pts_tab[i1, q, a])
            nrm[q, a] = nrm_tab[i1, q, a] + f1 * (nrm_tab[i1 + 1, q, a] - nrm_tab[i1, q, a])
        # (beam_angle._geometry_at: the direction normalised, the length interpolated)
        l0 = math.sqrt(nrm_tab[i1, q, 0] * nrm_tab[i1, q, 0] + nrm_tab[i1, q, 1] * nrm_tab[i1, q, 1])
        l1 = math.sqrt(nrm_tab[i1 + 1, q, 0] * nrm_tab[i1 + 1, q, 0] + nrm_tab[i1 + 1, q, 1] * nrm_tab[i1 + 1, q, 1])
        ln = math.sqrt(nrm[q, 0] * nrm[q, 0] + nrm[q, 1] * nrm[q, 1])
        if abs(l0 - 1.0) < 1e-9 and abs(l1 - 1.0) < 1e-9:       # unit normals (beam_angle._UNIT_TOL)
            nlen[q] = 1.0
            nrm[q, 0] /= ln
            nrm[q, 1] /= ln
        else:
            nlen[q] = l0 * (1.0 - f1) + l1 * f1
            nrm[q, 0] /= ln / nlen[q]
            nrm[q, 1] /= ln / nlen[q]
    # the profiles (beam_angle._profiles): float32 maps, constant 0 outside, rows leaving the image
    # are NaN (a row is inside when both its ends are: rows are straight, the image convex)
    # (a row near the ball, not used, is not sampled: nothing downstream reads an unused row)
    D = np.empty((S, M - 1), np.float32)
    use = np.zeros(S, np.bool_)
    # the used rows' points one after the other (k-th used row at k M), sampled in one batch
    mx = np.empty(S * M, np.float32)
    my = np.empty(S * M, np.float32)
    k = 0
    for q in range(S):
        px, py = np.float32(pts[q, 0]), np.float32(pts[q, 1])
        nx, ny = np.float32(nrm[q, 0]), np.float32(nrm[q, 1])
        o = k * M
        for j in range(M):
            tj = np.float32(t[j])
            mx[o + j] = px + tj * nx
            my[o + j] = py + tj * ny
        inside = True
        for j in (0, M - 1):
            if not (mx[o + j] >= 0 and mx[o + j] <= W - 1 and my[o + j] >= 0 and my[o + j] <= H - 1):
                inside = False
        use[q] = inside
        if inside and ex_r > 0:
            rx, ry = ex_x - pts[q, 0], ex_y - pts[q, 1]
            use[q] = abs(rx * nrm[q, 1] - ry * nrm[q, 0]) / nlen[q] > ex_r
        if not use[q]:
            for j in range(M - 1):
                D[q, j] = np.float32(nan)
            continue
        k += 1
    rows = np.empty(k * M)
    _sample_many(img, 0, 0, W, H, mx, my, k * M, rows, _sample_work(k * M), BORDER_CONSTANT)
    k = 0
    for q in range(S):
        if use[q]:
            o = k * M
            for j in range(M - 1):
                D[q, j] = np.float32(rows[o + j + 1] - rows[o + j])
            k += 1
    n_use = 0
    for q in range(S):
        n_use += use[q]
    if n_use < min_rows:
        return fail
    L = M - 1
    mean_d = np.zeros(L, np.float32)
    for q in range(S):
        if use[q]:
            for j in range(L):
                mean_d[j] += D[q, j]
    nu32 = np.float32(n_use)
    for j in range(L):
        mean_d[j] = mean_d[j] / nu32
        if not math.isnan(edge_offset) and not abs(tm[j] - edge_offset) < window:
            mean_d[j] = mean_d[j] * np.float32(0.0)
    j0 = 0
    for j in range(1, L):
        if abs(mean_d[j]) > abs(mean_d[j0]):
            j0 = j
    sign = np.float32(1.0) if mean_d[j0] >= 0 else np.float32(-1.0)
    lo, hi = max(0, j0 - 6), min(L, j0 + 7)
    nw = hi - lo
    peak = np.empty(S, np.float32)
    off = np.empty(S)
    for q in range(S):
        # argmax over the window (numpy: the first NaN, else the first maximum)
        jj = 0
        best = sign * D[q, lo]
        if not math.isnan(best):
            for j in range(1, nw):
                v = sign * D[q, lo + j]
                if math.isnan(v):
                    jj = j
                    best = v
                    break
                if v > best:
                    best = v
                    jj = j
        jc = min(max(jj, 1), nw - 2)
        peak[q] = best
        ym = sign * D[q, lo + jc - 1]
        y0 = sign * D[q, lo + jc]
        yp = sign * D[q, lo + jc + 1]
        den = ym - np.float32(2) * y0 + yp
        sh = np.float32(0.5) * (ym - yp) / den if den < 0 else np.float32(0.0)
        sh = min(max(sh, np.float32(-0.5)), np.float32(0.5))
        off[q] = tm[lo + jc] + float(sh)
        use[q] = use[q] and jj == jc and math.isfinite(best)
    n_use = 0
    for q in range(S):
        n_use += use[q]
    if n_use < min_rows:
        return fail
    # a real edge: its averaged step above the rows' derivative noise / sqrt(rows). The
    # derivatives are differences of whole grey levels (the profiles are 8-bit), so the two
    # medians come from histograms of their values (of twice the absolute deviations, which
    # are whole or half levels): the reference's medians exactly, in a pass each
    hist = np.zeros(1024, np.int64)
    cnt = 0
    for q in range(S):
        if use[q]:
            for j in range(L):
                hist[int(D[q, j]) + 255] += 1
                cnt += 1
    med = _hist_median(hist, cnt, 255, 1.0)
    for i in range(hist.size):
        hist[i] = 0
    for q in range(S):
        if use[q]:
            for j in range(L):
                hist[int(2.0 * abs(float(D[q, j]) - med))] += 1
    noise = 1.4826 * _hist_median(hist, cnt, 0, 0.5)
    coherent = abs(float(mean_d[j0]))
    if coherent < max(min_step, min_snr * noise / math.sqrt(max(n_use, 1))):
        return fail
    pk = np.empty(n_use)
    cnt = 0
    for q in range(S):
        if use[q]:
            pk[cnt] = peak[q]
            cnt += 1
    med_peak = _median(pk, cnt)
    if med_peak < min_row_snr * noise:
        return fail
    lim = np.float32(0.3 * med_peak)     # (numpy compares a float32 array with a float in float32)
    n_use = 0
    for q in range(S):
        use[q] = use[q] and peak[q] > lim
        n_use += use[q]
    if n_use < min_rows:
        return fail
    # edge points into the plane of the ball's centre, the line fitted there
    X = np.empty(n_use)
    Y = np.empty(n_use)
    w = np.empty(n_use)
    offu = np.empty(n_use)
    cnt = 0
    for q in range(S):
        if use[q]:
            ex = pts[q, 0] + off[q] * nrm[q, 0]
            ey = pts[q, 1] + off[q] * nrm[q, 1]
            ux, uy = undistort(ex, ey, cam)
            X[cnt], Y[cnt] = _homography(Hm, ux, uy)
            rq = noise / float(peak[q])                   # (beam_angle._fit's weights)
            w[cnt] = 1.0 / (rq * rq + edge_floor * edge_floor)
            offu[cnt] = off[q]
            cnt += 1
    n = n_use
    keep = np.empty(n, np.bool_)
    for i in range(n):
        keep[i] = True
    new = np.empty(n, np.bool_)
    a, b_ = _line(X, Y, w, keep, n)
    rbuf = np.empty(n)
    for _ in range(2):
        cnt = 0
        for i in range(n):
            if keep[i]:
                rbuf[cnt] = abs(Y[i] - (a + b_ * X[i]))
                cnt += 1
        mad = 1.4826 * _median(rbuf, cnt) + 1e-5
        lim = max(3 * mad, 2e-4)
        n_new = 0
        same = True
        for i in range(n):
            new[i] = abs(Y[i] - (a + b_ * X[i])) < lim
            n_new += new[i]
            same = same and new[i] == keep[i]
        if n_new < min_rows or same:
            break
        for i in range(n):
            keep[i] = new[i]
        a, b_ = _line(X, Y, w, keep, n)
    nk = 0
    sxk = 0.0
    for i in range(n):
        if keep[i]:
            nk += 1
            sxk += X[i]
    s2 = 0.0
    for i in range(n):
        if keep[i]:
            rr = Y[i] - (a + b_ * X[i])
            s2 += rr * rr
    s2 = s2 / max(nk - 2, 1)
    xmean = sxk / nk
    sxx = 0.0
    cnt = 0
    for i in range(n):
        if keep[i]:
            xc = X[i] - xmean
            sxx += xc * xc
            rbuf[cnt] = offu[i]
            cnt += 1
    sig_b = math.sqrt(s2 / max(sxx, 1e-12))
    return (OK, -math.atan(b_), sig_b / (1 + b_ * b_), nk, _median(rbuf, cnt))


# --- pixels -> metres (vision.measure.measurement_from_detection) ----------------------------
@njit(**_JIT)
def _silhouette_shift(ux, uy, radius_px, cam, pose):
    """calibration.silhouette.silhouette_shift_px; ``pose`` = has_pose, r0, r1, r2, c2, rho."""
    fx, fy, cx, cy = cam[0], cam[1], cam[2], cam[3]
    u0, u1 = (ux - cx) / fx, (uy - cy) / fy
    a2 = -1.0
    if pose[0] != 0.0:
        dz = (pose[1] * u0 + pose[2] * u1 + pose[3]) / math.sqrt(u0 * u0 + u1 * u1 + 1.0)
        if abs(dz) > 1e-9:
            D = -pose[4] / dz
            if D > 0:
                q = pose[5] / D
                a2 = q * q
    if a2 < 0:
        if math.isfinite(radius_px):
            q = radius_px / fx
            a2 = q * q
        else:
            a2 = 0.0
    k = 1.0 - a2 * (1.0 + u0 * u0 + u1 * u1)
    return cx + k * u0 * fx - ux, cy + k * u1 * fy - uy


@njit(**_JIT)
def measure(x, y, radius_px, cxx, cxy, cyy, a, sigma_a, inflation, cam, pose, Hm, beam):
    """The map of measurement_from_detection: (position_m, voltage_V, out_of_range, sigma_m,
    sigma_px along the beam); ``beam`` = pivot_from_left_m, length_m, volts at left, at right."""
    ux0, uy0 = undistort(x, y, cam)
    ux1, uy1 = undistort(x + 0.5, y, cam)
    ux2, uy2 = undistort(x, y + 0.5, cam)
    sx, sy = _silhouette_shift(ux0, uy0, radius_px, cam, pose)
    X0, Y0 = _homography(Hm, ux0 + sx, uy0 + sy)
    X1, Y1 = _homography(Hm, ux1 + sx, uy1 + sy)
    X2, Y2 = _homography(Hm, ux2 + sx, uy2 + sy)
    ca, sa = math.cos(a), math.sin(a)
    piv = beam[0]
    p0 = (X0 * ca - Y0 * sa) + piv
    p1 = (X1 * ca - Y1 * sa) + piv
    p2 = (X2 * ca - Y2 * sa) + piv
    J0, J1 = (p1 - p0) / 0.5, (p2 - p0) / 0.5
    f2 = inflation * inflation
    cxx, cxy, cyy = cxx * f2, cxy * f2, cyy * f2
    var = J0 * J0 * cxx + 2.0 * J0 * J1 * cxy + J1 * J1 * cyy
    dpda = X0 * sa + Y0 * ca
    if math.isfinite(sigma_a):
        q = dpda * sigma_a
        var += q * q
    sigma_m = math.sqrt(max(var, 0.0)) if math.isfinite(var) else _NAN
    nJ = max(math.hypot(J0, J1), 1e-300)
    g0, g1 = J0 / nJ, J1 / nJ
    sig_px = math.sqrt(max(g0 * g0 * cxx + 2.0 * g0 * g1 * cxy + g1 * g1 * cyy, 0.0)) if math.isfinite(cxx) else _NAN
    frac = p0 / beam[1]
    out = frac < 0 or frac > 1
    v = beam[2] + min(max(frac, 0.0), 1.0) * (beam[3] - beam[2])
    return p0, v, out, sigma_m, sig_px


def new_bases_cache(entries: int = 256, pool_values: int = 1 << 20) -> tuple:
    """An empty cache of the edge model's bases for :func:`refine_disc` (8 MB by default: a few
    hundred edge models, of which a run uses a few dozen)."""
    return (np.zeros((entries, 6)), np.zeros((entries, 3), np.int64), np.empty(pool_values),
            np.zeros(2, np.int64))


_u8_2 = nt.Array(nt.uint8, 2, "C")   # (a frame; a view is copied by the caller)
_f32_2 = nt.Array(nt.float32, 2, "C")
_f64_1 = nt.Array(nt.float64, 1, "C")
_f64_1a = nt.Array(nt.float64, 1, "A")
_f64_2 = nt.Array(nt.float64, 2, "C")
_f64_2a = nt.Array(nt.float64, 2, "A")
_f64_3 = nt.Array(nt.float64, 3, "C")
_f64_1r = nt.Array(nt.float64, 1, "C", readonly=True)   # (the reference's cached tables are read-only)
_f64_2r = nt.Array(nt.float64, 2, "C", readonly=True)
_f64, _i64 = nt.float64, nt.int64
_CACHE_T = nt.Tuple((_f64_2, nt.Array(nt.int64, 2, 'C'), _f64_1, nt.Array(nt.int64, 1, 'C')))
_DISC_OUT = nt.Tuple((_i64, _f64, _f64, _f64, _f64, _f64, _f64, _i64, _f64, _f64, _f64, _f64))
_BEAM_OUT = nt.Tuple((_i64, _f64, _f64, _i64, _f64))

_b1 = nt.Array(nt.boolean, 1, "C")
_i64_1 = nt.Array(nt.int64, 1, "C")
_f32_1 = nt.Array(nt.float32, 1, "C")
_F2 = nt.UniTuple(_f64, 2)
_WORK = nt.Tuple((_f64_1, _f64_1, _f64_1, _f64_1, _f64_1, _f64_2, _f64_2))

# The helpers that are called with constant arguments first, with the one signature each is
# called with: compiled once and shared by every kernel (otherwise numba also compiles a variant
# per literal argument, and the first run takes a third longer). The other helpers compile with
# their callers, and the cache keeps them inside them (fewer entries to load at start-up).
SIGNATURES = [      # (sample_rows, for the tests only, compiles on first use)
    (_select, [_f64(_f64_1, _i64, _i64)]),
    (_median, [_f64(_f64_1, _i64)]),
    (_hist_median, [_f64(_i64_1, _i64, _i64, _f64)]),
    (_solve_gram, [nt.void(_f64_2, _i64, nt.boolean, _f64, _f64, _f64_1)]),
    (_line, [_F2(_f64_1, _f64_1, _f64_1, _b1, _i64)]),
    (refine_disc, [_DISC_OUT(_u8_2, _f64, _f64, _f64, _f64_1r, _f64_1r, _f64, _f64, _f64, nt.boolean, _f64, _f64,
                             _i64, _f64, _f64, _f64, _f64, _f64, _f64, _f64_1, _i64, _f64, _CACHE_T)]),
    (profile_radius, [_f64(_u8_2, _f64, _f64, _f64_1, _f64_1r, _f64_1r, _f64)]),
    (measure, [nt.Tuple((_f64, _f64, nt.boolean, _f64, _f64))(
        _f64, _f64, _f64, _f64, _f64, _f64, _f64, _f64, _f64, _f64_1, _f64_1, _f64_2, _f64_1)]),
    (beam_fit, [_BEAM_OUT(_u8_2, _f64_3, _f64_3, _f64, _f64, _f64, _f64_1r, _f64_1r, _f64, _f64, _f64, _f64,
                          _f64, _i64, _f64, _f64, _f64, _f64_1, _f64_2, _f64)]),
] + _SEARCH_SIGNATURES


#: each listed kernel's compile time, s (one after the other from an empty cache, this project's
#: 2-core machine, `benchmarks/bench_startup.py --per-kernel`): only their order matters, for the first run's pool
#: (``calibration.compiled._schedule``: the longest first; under 0.3 s compiled by every process)
COMPILE_SECONDS = {"_select": 0.13, "_median": 0.12, "_hist_median": 0.13, "_solve_gram": 0.28,
                   "_line": 0.23, "refine_disc": 13.4, "profile_radius": 1.6, "measure": 1.3, "beam_fit": 4.6,
                   "coarse_levels": 1.1, "label_blobs": 3.5}
