"""The full-frame search's compiled kernels (numba, nopython, ``cache=True``): the coarse copy of
the search region with its grey-level histogram, and the connected components above a threshold
with the shape measures of :mod:`vision.blobs`.

What this module is for: ``detector._candidates``' pixel work when the compiled kernels are
selected (:mod:`vision.kernels`), computing what the reference computes with OpenCV:

* the coarse copy is ``cv2.resize(..., INTER_AREA)`` at an integer scale ``s`` (OpenCV's rounding:
  ``(sum + 2) >> 2`` for 2 x 2 blocks, ``sum * (1/s^2)`` in float32, ties to even, otherwise);
* the levels are ``vision.threshold.region_levels``' (median and top-k level of the histogram);
* the components are ``cv2.connectedComponentsWithStats`` (8-connected), numbered as OpenCV
  numbers them (by the first 2 x 2 block, in raster order, that holds a pixel of theirs: the
  order its block-based labelling creates labels in), with its area, box and centroid;
* a component's shape measures are ``vision.blobs._measure``'s: the moments of the component with
  its holes filled (what ``cv2.drawContours`` fills inside the outer contour: the background not
  4-connected to the outside of its box), computed from exact integer sums as ``cv2.moments``
  does; a contour of fewer than 3 points or of zero area (a component of at most 2 pixels, or
  one without 3 pixels in any 2 x 2 window and without holes) takes the reference's other branch.

Both descriptions of OpenCV's results are checked against it on random masks in the tests. Import
this module only through :data:`vision.kernels.TRACK_KERNELS` (it imports numba). Not for the
choice among the components (``vision.detector``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

_JIT = dict(cache=True, nogil=True, error_model="numpy")
_SQRT2_F32 = float(np.sqrt(np.float32(2.0)))     # cv2.arcLength sums float32 step lengths
_MEASURES = 10      # columns of label_blobs' measures, see there


@njit(**_JIT)
def coarse_levels(up, x0, y0, x1, y1, s, area_px, ball_fraction, min_contrast):
    """The coarse copy of ``up[y0:y1, x0:x1]`` at scale ``s`` (detector._candidates) and its
    levels (threshold.region_levels): (sub, threshold, background, ball); ``up`` C-contiguous."""
    w, h = (x1 - x0) // s, (y1 - y0) // s
    sub = np.empty((h, w), np.uint8)
    # (rows sliced at x0 first: an index offset inside the loop keeps it from being vectorised)
    if s == 2:
        for y in range(h):
            ra, rb = up[y0 + 2 * y, x0:], up[y0 + 2 * y + 1, x0:]
            o = sub[y]
            for x in range(w):      # (OpenCV's 2 x 2 average rounds half up)
                xa = 2 * x
                o[x] = (np.uint16(ra[xa]) + np.uint16(ra[xa + 1]) + np.uint16(rb[xa]) + np.uint16(rb[xa + 1])
                        + np.uint16(2)) >> np.uint16(2)
    else:       # (s = 1 too: a whole grey level times 1.0 rounds to itself)
        scale = np.float32(1.0) / np.float32(s * s)
        acc = np.zeros(w, np.int32)
        for y in range(h):
            for x in range(w):
                acc[x] = 0
            for dy in range(s):
                row = up[y0 + s * y + dy, x0:]
                for x in range(w):
                    for dx in range(s):
                        acc[x] += np.int32(row[s * x + dx])
            o = sub[y]
            for x in range(w):
                o[x] = min(max(int(np.rint(np.float32(acc[x]) * scale)), 0), 255)
    # the histogram in four interleaved parts (no chain of dependent increments)
    hq = np.zeros((4, 256), np.int64)
    for y in range(h):
        o = sub[y]
        w4 = w - w % 4
        for x in range(0, w4, 4):
            hq[0, o[x]] += 1
            hq[1, o[x + 1]] += 1
            hq[2, o[x + 2]] += 1
            hq[3, o[x + 3]] += 1
        for x in range(w4, w):
            hq[0, o[x]] += 1
    hist = np.empty(256, np.int64)
    for g in range(256):
        hist[g] = hq[0, g] + hq[1, g] + hq[2, g] + hq[3, g]
    n = h * w
    # region_levels: the median (first level whose cumulative count reaches n / 2) and the level
    # the brightest k pixels reach
    area = area_px if area_px > 0 else 0.002 * n
    k = max(3.0, min(ball_fraction * area, 0.25 * n))
    cum = 0
    bg = ball = -1
    for g in range(256):
        cum += hist[g]
        if bg < 0 and cum >= 0.5 * n:
            bg = g
        if ball < 0 and cum >= n - k:
            ball = g
    if ball - bg < min_contrast:
        return sub, 256, float(bg), float(ball)
    return sub, int(0.5 * (bg + ball)), float(bg), float(ball)


@njit(**_JIT)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(**_JIT)
def label_blobs(sub, thr, min_area, max_area):
    """The 8-connected components of ``sub > thr`` (``vision.threshold.binarize``) whose pixel
    count is within [min_area, max_area], in OpenCV's label order, with their measures.

    Returns
    -------
    (areas (K,) int32, stats (K, 4) int64 (x, y, w, h of the box), measures (K, 10) float64)
        measures: cx, cy, area, circularity, major, minor semi-axis, angle, centroid x, y of the
        pixels (connectedComponentsWithStats'), and 1 when the reference takes its degenerate
        branch (then cx, cy are the pixels' centroid and the shape columns are that branch's
        only for components of at most 2 pixels; the rest score 0 there, as in the reference).
    """
    h, w = sub.shape
    if thr >= 255:
        return np.zeros(0, np.int32), np.zeros((0, 4), np.int64), np.zeros((0, _MEASURES))
    # rows that hold a foreground pixel (a vectorised max per row: most rows have none)
    # and, in those, the span from the first to the last one (the passes below visit only that)
    active = np.zeros(h, np.bool_)
    xlo = np.zeros(h, np.int64)
    xhi = np.zeros(h, np.int64)
    any_fg = False
    t8 = np.uint8(thr)
    # (the max in a loop of its own, without the spans' search in its body: vectorised, 2-3x
    # faster)
    for y in range(h):
        row = sub[y]
        mx = np.uint8(0)
        for x in range(w):
            mx = max(mx, row[x])
        active[y] = mx > t8
    for y in range(h):
        if active[y]:
            row = sub[y]
            any_fg = True
            a = 0
            while row[a] <= t8:
                a += 1
            b = w - 1
            while row[b] <= t8:
                b -= 1
            xlo[y], xhi[y] = a, b + 1
    if not any_fg:
        return np.zeros(0, np.int32), np.zeros((0, 4), np.int64), np.zeros((0, _MEASURES))
    # two-pass labelling with union-find (provisional labels in raster order, roots the smallest)
    # (work arrays for the active rows' band only: a frame-sized one is a fresh mapping each call)
    ya = 0
    while not active[ya]:
        ya += 1
    yb = h - 1
    while not active[yb]:
        yb -= 1
    span = 0
    for y in range(ya, yb + 1):
        span += xhi[y] - xlo[y]
    lab = np.empty((yb - ya + 1, w), np.int32)      # row y of the mask is lab[y - ya]
    parent = np.empty(span + 2, np.int32)
    nl = 0
    prev_active = False
    for y in range(h):
        if not active[y]:
            prev_active = False
            continue
        row = sub[y]
        for x in range(xlo[y], xhi[y]):
            if row[x] <= t8:
                lab[y - ya, x] = -1
                continue
            best = -1
            if x > xlo[y] and row[x - 1] > t8:
                best = lab[y - ya, x - 1]
            if prev_active:
                for dx in (-1, 0, 1):
                    xx = x + dx
                    if xlo[y - 1] <= xx < xhi[y - 1] and sub[y - 1, xx] > t8:
                        q = lab[y - 1 - ya, xx]
                        if best < 0:
                            best = q
                        elif q != best:
                            ra, rb = _root(parent, best), _root(parent, q)
                            if ra != rb:
                                if ra < rb:
                                    parent[rb] = ra
                                else:
                                    parent[ra] = rb
            if best < 0:
                parent[nl] = nl
                best = nl
                nl += 1
            lab[y - ya, x] = best
        prev_active = True
    # final components, numbered as OpenCV numbers them: in the order their first 2 x 2 block
    # comes in a raster scan of blocks (a block holds one component at most: its pixels touch)
    for y in range(h):
        if active[y]:
            for x in range(xlo[y], xhi[y]):
                if sub[y, x] > t8:
                    lab[y - ya, x] = _root(parent, lab[y - ya, x])
    comp = np.empty(nl, np.int64)
    for i in range(nl):
        comp[i] = -1
    nroot = 0
    for yb2 in range(ya - ya % 2, yb + 1, 2):
        r0, r1 = yb2, yb2 + 1
        a0 = active[r0] if r0 >= ya else False
        a1 = active[r1] if r1 <= yb else False
        if not (a0 or a1):
            continue
        lo_ = min(xlo[r0] if a0 else w, xlo[r1] if a1 else w)
        hi_ = max(xhi[r0] if a0 else 0, xhi[r1] if a1 else 0)
        for bx in range(lo_ - lo_ % 2, hi_, 2):
            for yy in (r0, r1):
                if not (yy >= ya and yy <= yb and active[yy]):
                    continue
                for xx in (bx, bx + 1):
                    if xx < w and sub[yy, xx] > t8:
                        rt = lab[yy - ya, xx]
                        if comp[rt] < 0:
                            comp[rt] = nroot
                            nroot += 1
    cnt = np.zeros(nroot, np.int64)
    sx = np.zeros(nroot, np.int64)
    sy = np.zeros(nroot, np.int64)
    bx0 = np.empty(nroot, np.int64)
    by0 = np.empty(nroot, np.int64)
    bx1 = np.empty(nroot, np.int64)
    by1 = np.empty(nroot, np.int64)
    for c in range(nroot):
        bx0[c], by0[c], bx1[c], by1[c] = w, h, -1, -1
    for y in range(h):
        if not active[y]:
            continue
        for x in range(xlo[y], xhi[y]):
            if sub[y, x] > t8:
                c = comp[lab[y - ya, x]]
                lab[y - ya, x] = c
                cnt[c] += 1
                sx[c] += x
                sy[c] += y
                bx0[c] = min(bx0[c], x)
                bx1[c] = max(bx1[c], x)
                by0[c] = min(by0[c], y)
                by1[c] = max(by1[c], y)
    # blobs.find_blobs labels the mask's bounding box from an even origin (ox, oy): OpenCV's
    # centroids are means there, plus the origin
    ox, oy = w, h
    for c in range(nroot):
        ox, oy = min(ox, bx0[c]), min(oy, by0[c])
    ox -= ox % 2
    oy -= oy % 2
    nk = 0
    for c in range(nroot):
        if min_area <= cnt[c] <= max_area:
            nk += 1
    areas = np.empty(nk, np.int32)
    stats = np.empty((nk, 4), np.int64)
    meas = np.zeros((nk, _MEASURES))
    k = 0
    for c in range(nroot):
        if not (min_area <= cnt[c] <= max_area):
            continue
        areas[k] = cnt[c]
        x0, y0 = bx0[c], by0[c]
        bwc, bhc = bx1[c] - x0 + 1, by1[c] - y0 + 1
        stats[k, 0], stats[k, 1], stats[k, 2], stats[k, 3] = x0, y0, bwc, bhc
        cxp = (sx[c] - cnt[c] * ox) / cnt[c] + ox
        cyp = (sy[c] - cnt[c] * oy) / cnt[c] + oy
        _measure(sub, lab, ya, t8, c, x0, y0, bwc, bhc, cnt[c], cxp, cyp, meas[k])
        k += 1
    return areas, stats, meas


@njit(**_JIT)
def _measure(sub, lab, ya, t8, c, x0, y0, bw, bh, count, cxp, cyp, out):
    """blobs._measure of component c (box x0, y0, bw, bh; pixel centroid cxp, cyp as OpenCV
    gives it): into ``out`` (label_blobs' columns)."""
    # the component and its holes: the box's background not 4-connected to its outside
    # (flood from a one-pixel frame around the box)
    W2, H2 = bw + 2, bh + 2
    outside = np.zeros((H2, W2), np.bool_)
    stack = np.empty(W2 * H2, np.int64)
    sp = 0
    for yy in range(H2):
        for xx in range(W2):
            if yy == 0 or xx == 0 or yy == H2 - 1 or xx == W2 - 1:
                outside[yy, xx] = True
                stack[sp] = yy * W2 + xx
                sp += 1
    while sp > 0:
        sp -= 1
        p = stack[sp]
        yy, xx = p // W2, p % W2
        for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            ny, nx = yy + dy, xx + dx
            if 0 < ny < H2 - 1 and 0 < nx < W2 - 1 and not outside[ny, nx]:
                gy, gx = y0 + ny - 1, x0 + nx - 1
                if sub[gy, gx] > t8 and lab[gy - ya, gx] == c:
                    continue
                outside[ny, nx] = True
                stack[sp] = ny * W2 + nx
                sp += 1
    m00 = m10 = m01 = m20 = m11 = m02 = 0
    holes = False
    tri = False
    for yy in range(bh):
        for xx in range(bw):
            if outside[yy + 1, xx + 1]:
                continue
            m00 += 1
            m10 += xx
            m01 += yy
            m20 += xx * xx
            m11 += xx * yy
            m02 += yy * yy
            gy, gx = y0 + yy, x0 + xx
            if not (sub[gy, gx] > t8 and lab[gy - ya, gx] == c):
                holes = True
    if not holes and count > 2:
        # three of its pixels in a 2 x 2 window (a contour around them encloses area)
        for yy in range(bh - 1):
            for xx in range(bw - 1):
                k = 0
                for dy in (0, 1):
                    for dx in (0, 1):
                        qy, qx = y0 + yy + dy, x0 + xx + dx
                        if sub[qy, qx] > t8 and lab[qy - ya, qx] == c:
                            k += 1
                if k >= 3:
                    tri = True
                    break
            if tri:
                break
    if count <= 2 or not (tri or holes):
        # the reference's degenerate branch (a contour of < 3 points or of zero area)
        per = 0.0
        if count == 2:
            per = 2.0 if (bw == 1 or bh == 1) else 2.0 * _SQRT2_F32
        area = max(0.5 * per + math.pi / 4, float(count))
        out[0], out[1], out[2] = cxp, cyp, area
        out[3] = 1.0 if (count <= 4 and bw <= 2 and bh <= 2) else 0.0
        out[4] = out[5] = math.sqrt(area / math.pi)
        out[6] = 0.0
        out[7], out[8], out[9] = cxp, cyp, 1.0
        return
    # cv2.moments of the filled crop (exact integer sums), then blobs._measure's formulas
    f00, f10, f01 = float(m00), float(m10), float(m01)
    inv = 1.0 / f00
    cxm, cym = f10 * inv, f01 * inv
    mu20 = float(m20) - f10 * cxm
    mu11 = float(m11) - f10 * cym
    mu02 = float(m02) - f01 * cym
    cx, cy = f10 / f00 + x0, f01 / f00 + y0
    a, b, d = mu20 / f00, mu11 / f00, mu02 / f00
    tr, det = a + d, max(a * d - b * b, 1e-12)
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    lmax, lmin = tr / 2 + disc, max(tr / 2 - disc, 1e-12)
    area_e = 4 * math.pi * math.sqrt(max(lmin - 1 / 12, 1e-12) * max(lmax - 1 / 12, 1e-12))
    area = max(f00, float(count))
    out[0], out[1], out[2] = cx, cy, area
    out[3] = math.sqrt(lmin / lmax) * min(area, area_e) / max(area, area_e)
    out[4] = 2.0 * math.sqrt(max(lmax - 1 / 12, 1e-12))
    out[5] = 2.0 * math.sqrt(max(lmin - 1 / 12, 1e-12))
    out[6] = 0.5 * math.atan2(2.0 * b, a - d)
    out[7], out[8], out[9] = cxp, cyp, 0.0


_u8_2 = nt.Array(nt.uint8, 2, "C")
_i32_2 = nt.Array(nt.int32, 2, "C")
_f64, _i64 = nt.float64, nt.int64

SIGNATURES = [
    (coarse_levels, [nt.Tuple((_u8_2, _i64, _f64, _f64))(_u8_2, _i64, _i64, _i64, _i64, _i64, _f64, _f64, _f64)]),
    (label_blobs, [nt.Tuple((nt.Array(nt.int32, 1, "C"), nt.Array(nt.int64, 2, "C"), nt.Array(nt.float64, 2, "C")))(
        _u8_2, _i64, _f64, _f64)]),
]
