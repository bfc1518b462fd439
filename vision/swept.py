"""Sub-pixel centre of a ball swept along a known direction during the exposure (motion blur).

A ball rolling along the beam moves along the ball-centre line's image; in an exposure of ``T``
it covers ``L = v T`` pixels, and the camera records the average of the disc over that sweep: a
stadium whose ends along the motion are ramps ``L`` long and whose sides are the disc's top and
bottom, blurred hardly at all. The disc fit (:mod:`vision.subpixel`) models every ray's edge as a
blurred step of one width: on a sweep of more than about half a radius the rays along the motion
do not fit it, fewer than half the rays are left, and the fit is refused although the rays across
the motion still see a sharp edge. Here the step of each ray is the sweep's own profile.

The model, exact for a uniform disc of radius ``r`` swept over ``[-L/2, L/2]`` along ``u`` and
centred at the mid-exposure position: a point at ``a`` along ``u`` and ``b`` across it from the
centre is covered for the fraction

    C(a, b) = |[a - w, a + w] & [-L/2, L/2]| / L,     w = sqrt(r^2 - b^2)

of the exposure (1 inside, 0 outside the disc when ``L = 0``). Along ray ``k`` (direction at
angle ``phi_k`` from ``u``) the profile of the ball's share is ``C(t cos phi_k, t sin phi_k)``,
blurred by the optics (a Gaussian of width ``sigma_o`` along the ray). Each ray is fitted, as in
the disc fit, with its own inside and outside levels and slopes around that shape shifted by a
trial offset ``e_k`` (grid, then a parabola); the offsets are fitted with the linearised circle
``e_k = dr + dx cos(theta_k) + dy sin(theta_k)`` with a radius prior, Tukey weights and outlier
rejection, and the whole is repeated around the new centre. The sweep's length is the median
of the rays along the motion's own best lengths (a grid of them in the first pass, a tenth of a
radius either way after), the optics' width the one of a few whose rays fit best together. The
start is first moved along the motion to the middle of the ends' half-level points (the fit's
edge search reaches a few pixels; a start half a sweep off would otherwise stay there).

The centre is the mid-exposure position whatever ``L``: the half-level points of a swept straight
edge stay where the edge was at mid-exposure (the sweep is symmetric), and the model carries the
disc's curvature. A shaded ball is handled as in the disc fit, by the per-ray slopes.

This is a fallback, in numpy (it runs where the disc fit failed, not on every frame): 33, 45
and 76 ms a fit on balls of 7, 10 and 15 px radius (a scratch timing on the frames
``tests/vision/test_swept.py`` draws, this machine; not a benchmark).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vision.subpixel import _FAIL as _DISC_FAIL
from vision.subpixel import DiscFit, _gram, _inv3_lower_right, _solve_gram, _wls
from vision.small_arrays import median

#: sweep lengths tried in the first pass, in radii (0: a sharp disc)
SWEEP_RADII = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75)
#: optics' edge widths tried with them, pixels (as the disc fit's: a defocused ball's soft edge all
#: round is the optics', not a sweep; the widest only where it is at most _WIDE_FRAC of the
#: radius, a ball of 20 px radius or more)
OPTICS_SIGMAS = (0.55, 0.8, 1.15, 1.65, 2.4)
_WIDE_OPTICS_SIGMAS = (3.5,)
_WIDE_FRAC = 0.18
#: the first pass's windows are sized for edges up to this wide (wider ones still fit, on fewer
#: samples; sized for the widest, the rays reach further into what is around the ball: POV-Ray's
#: orange_rods swept 10 px lost 3 of 16 balls to the rods so)
_WINDOW_SIGMA = 1.65
_SIGMA_FIRST = 0.8


@dataclass(frozen=True)
class SweptFit:
    """Result of :func:`refine_swept_disc`.

    Attributes
    ----------
    disc : DiscFit
        Centre (mid-exposure), radius, covariance, rays used, contrast, RMS of the edge points
        (each scaled by its ray's edge width to the optics' alone: comparable with a disc fit's),
        the optics' edge width; NaN centre when the fit failed.
    sweep_px : float
        Length of the sweep along the direction, pixels (0: no motion blur seen).
    brighter_share : float
        The share of the rays used on which the inside is the brighter side (the input is
        ball-up: near 1 for a ball, whose shading may cross the background's level on a few
        rays; near a half for a pattern of dark and light patches, such as a chessboard's
        corner, which the sweep's ramps and free levels can fit too).
    sign_sectors : int
        Around the outline, the number of sectors in which the inside is the brighter (or the
        darker) side, single rays of the other sign not counted: 1 or 2 for a ball (its shading
        may cross the background's level on one side), 4 on a chessboard's corner.
    """

    disc: DiscFit
    sweep_px: float
    brighter_share: float = math.nan
    sign_sectors: int = 0

    @property
    def ok(self) -> bool:
        return self.disc.ok


def swept_coverage(a: np.ndarray, b: np.ndarray, radius_px: float, sweep_px: float) -> np.ndarray:
    """Fraction of the exposure a disc of ``radius_px`` swept ``sweep_px`` along ``a`` covers the
    point ``(a, b)`` (relative to the mid-exposure centre, pixels).

    Parameters
    ----------
    a, b : array
        Coordinates along and across the motion.
    radius_px, sweep_px : float

    Returns
    -------
    array of float in [0, 1]
    """
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    w2 = radius_px * radius_px - b * b
    if sweep_px <= 1e-6:
        return (a * a <= w2).astype(np.float64)
    w = np.sqrt(np.maximum(w2, 0.0))
    h = 0.5 * sweep_px
    length = np.minimum(a + w, h) - np.maximum(a - w, -h)
    return np.where(w2 > 0, np.clip(length, 0.0, None) / sweep_px, 0.0)


def _shapes(cphi: np.ndarray, sphi: np.ndarray, r: float, sweep: float, sigma: float, t: np.ndarray
            ) -> np.ndarray:
    """The ball's share along each ray at distances ``t`` (a regular grid), blurred by ``sigma``
    along the ray: (n, len(t))."""
    step = float(t[1] - t[0])
    pad = int(math.ceil(3.0 * sigma / step)) + 1
    tt = t[0] + step * np.arange(-pad, len(t) + pad)
    # sampled finely (4 per step) so the disc's edge is not aliased, then averaged back
    f = 4
    tf = tt[:, None] + step * (np.arange(f) - 0.5 * (f - 1)) / f
    C = swept_coverage(cphi[:, None, None] * tf[None], sphi[:, None, None] * tf[None], r, sweep).mean(axis=2)
    k = np.exp(-0.5 * (step * np.arange(-pad, pad + 1) / sigma) ** 2)
    k /= k.sum()
    return cv2.filter2D(C, -1, k[None, :], borderType=cv2.BORDER_REPLICATE)[:, pad:pad + len(t)]


def _ray_fit(P: np.ndarray, shape: np.ndarray, d: np.ndarray, e: np.ndarray, j0: int, step: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per ray: the best trial offset (parabola-refined), the step height at it and its residual.

    ``shape[k, j0 + q - i]`` is the ball's share at sample ``q`` for trial offset ``e[i]`` (the
    shape grid runs in the samples' step)."""
    n, m = P.shape
    E = len(e)
    idx = j0 + np.arange(m)[None, :] - np.arange(E)[:, None]            # (E, m)
    C = shape[:, idx]                                                    # (n, E, m)
    # the normal equations of the columns [C, C u, 1 - C, (1 - C) u], u = d - e, from sums of
    # C and C^2 against 1, d, d^2 (one product each) expanded in e
    D = np.stack([np.ones(m), d, d * d], axis=1)                          # (m, 3)
    c0, c1, c2 = np.moveaxis(C @ D, -1, 0)
    q0, q1, q2 = np.moveaxis((C * C) @ D, -1, 0)
    ee = e[None, :]
    sc0, sc1, sc2 = c0, c1 - ee * c0, c2 - 2 * ee * c1 + ee * ee * c0     # sum C u^k
    sq0, sq1, sq2 = q0, q1 - ee * q0, q2 - 2 * ee * q1 + ee * ee * q0     # sum C^2 u^k
    su1 = (d.sum() - m * e)[None, :]
    su2 = ((d * d).sum() - 2 * e * d.sum() + m * e * e)[None, :]
    G = np.empty((n, E, 4, 4))
    G[..., 0, 0], G[..., 0, 1], G[..., 1, 1] = sq0, sq1, sq2
    G[..., 0, 2], G[..., 0, 3] = sc0 - sq0, sc1 - sq1
    G[..., 1, 2], G[..., 1, 3] = sc1 - sq1, sc2 - sq2
    G[..., 2, 2], G[..., 2, 3] = m - 2 * sc0 + sq0, su1 - 2 * sc1 + sq1
    G[..., 3, 3] = su2 - 2 * sc2 + sq2
    for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        G[..., j, i] = G[..., i, j]
    G += 1e-9 * np.eye(4)
    cp0, cp1 = np.moveaxis((C * P[:, None, :]) @ D[:, :2], -1, 0)
    p0 = P.sum(axis=1)[:, None]
    p1 = (P @ d)[:, None]
    b = np.empty((n, E, 4))
    b[..., 0] = cp0
    b[..., 1] = cp1 - ee * cp0
    b[..., 2] = p0 - cp0
    b[..., 3] = (p1 - ee * p0) - (cp1 - ee * cp0)
    sol = np.linalg.solve(G, b[..., None])[..., 0]
    res = np.einsum("nm,nm->n", P, P)[:, None] - np.einsum("nei,nei->ne", b, sol)
    i = res.argmin(axis=1)
    ic = np.clip(i, 1, E - 2)
    k = np.arange(n)
    r0, r1, r2 = res[k, ic - 1], res[k, ic], res[k, ic + 1]
    den = r0 - 2 * r1 + r2
    sh = np.where(den > 0, 0.5 * (r0 - r2) / np.where(den > 0, den, 1.0), 0.0)
    best = e[ic] + step * np.clip(sh, -1.0, 1.0)
    height = sol[k, ic, 0] - sol[k, ic, 2]
    best[(i == 0) | (i == E - 1)] = np.nan
    return best, height, res[k, i]


def _sign_sectors(positive: np.ndarray) -> int:
    """The number of runs of equal values around a cyclic sequence of booleans, a run of one
    (a single ray of the other sign: noise) merged into its neighbours."""
    v = np.asarray(positive, bool)
    n = len(v)
    if n < 3:
        return 1
    # a lone value between two of the other is noise
    lone = (v != np.roll(v, 1)) & (v != np.roll(v, -1)) & (np.roll(v, 1) == np.roll(v, -1))
    v = np.where(lone, ~v, v)
    changes = int(np.count_nonzero(v != np.roll(v, 1)))
    return max(changes, 1)


def _parabola_min(xs: list, ys: list, j: int) -> float:
    """The minimum of the parabola through the grid point ``j`` and its neighbours (``xs[j]`` at an
    end of the grid or where a neighbour is not finite), kept between the neighbours."""
    if not (0 < j < len(xs) - 1) or not all(math.isfinite(v) for v in ys[j - 1:j + 2]):
        return float(xs[j])
    (x0, x1, x2), (y0, y1, y2) = xs[j - 1:j + 2], ys[j - 1:j + 2]
    # (an uneven grid: the vertex of the parabola through the three points)
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    if den == 0:
        return float(xs[j])
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    if not a > 0:
        return float(xs[j])
    return float(min(max(-b / (2 * a), x0), x2))


def _along_centre(image: np.ndarray, x: float, y: float, r: float, ux: float, uy: float,
                  reach_radii: float) -> float | None:
    """The offset along the motion of the middle between the two ends' half-level points, from
    the profile along the motion through ``(x, y)`` (averaged over a band a third of a radius
    either side): a swept disc's profile there crosses half-way between its plateau and the
    background at ``+/- r`` from its centre whatever the sweep (the sweep's ramps are symmetric
    about the disc's edges), so the middle is the centre's along-motion position however far
    along the start is; None when either end has no crossing."""
    step = 0.5
    a = step * np.arange(-int(reach_radii * r / step), int(reach_radii * r / step) + 1)
    b = np.linspace(-r / 3.0, r / 3.0, 5)
    mx = x + a[None, :] * ux - b[:, None] * uy
    my = y + a[None, :] * uy + b[:, None] * ux
    # (sampled from a crop around the profile, in float: the frame may be the whole image)
    H, W = image.shape[:2]
    xa, ya = max(0, int(mx.min()) - 1), max(0, int(my.min()) - 1)
    xb, yb = min(W, int(math.ceil(mx.max())) + 2), min(H, int(math.ceil(my.max())) + 2)
    if xb - xa < 2 or yb - ya < 2:
        return None
    crop = image[ya:yb, xa:xb].astype(np.float32)
    p = cv2.remap(crop, (mx - xa).astype(np.float32), (my - ya).astype(np.float32), cv2.INTER_LINEAR,
                  borderMode=cv2.BORDER_REPLICATE).mean(axis=0)
    mid = np.abs(a) <= 0.25 * r
    far = np.abs(a) >= (reach_radii - 0.3) * r
    if not (mid.any() and far.any()):
        return None
    top = float(np.max(p[mid]))
    ends = []
    for side in (1, -1):
        sel = far & (np.sign(a) == side)
        out = float(np.median(p[sel]))
        half = 0.5 * (top + out)
        if not top - out > 0:
            return None
        # walking outward from the plateau's highest point on this side of the middle
        idx = np.nonzero(np.sign(a) == side)[0]
        idx = idx if side > 0 else idx[::-1]
        if not len(idx):
            return None
        k = int(np.argmax(p[idx][: max(1, int(0.25 * r / step))]))
        found = None
        for j in range(k, len(idx) - 1):
            i0, i1 = idx[j], idx[j + 1]
            if p[i0] >= half > p[i1]:
                found = a[i0] + (a[i1] - a[i0]) * (p[i0] - half) / (p[i0] - p[i1])
                break
        if found is None:
            return None
        ends.append(found)
    return 0.5 * (ends[0] + ends[1])


def refine_swept_disc(image: np.ndarray, x_px: float, y_px: float, radius_px: float,
                      direction: tuple[float, float], *, first_range_px: float | None = None,
                      half_width_px: float = 1.5, iterations: int = 3, step_px: float = 0.5,
                      min_contrast: float = 4.0, radius_prior_sigma: float = 0.1,
                      max_sweep_radii: float = SWEEP_RADII[-1]) -> SweptFit:
    """Refine the centre of a disc swept along ``direction`` (module docstring).

    Parameters
    ----------
    image : (H, W) array
        A ball-up image (the disc fit's input: :class:`vision.appearance.FitImage`).
    x_px, y_px : float
        Starting centre (within ``first_range_px`` of the mid-exposure centre).
    radius_px : float
        Expected radius (the prior).
    direction : (float, float)
        The motion's direction in the image (need not be unit length; its sign does not matter).
    first_range_px : float, optional
        Half-range of the first pass's edge search; default ``max(3, 0.4 * radius_px)``.
    half_width_px : float
        Half-range of the later passes.
    iterations : int
    step_px : float
        Sample spacing along the rays.
    min_contrast : float
        Rays with a smaller step (grey levels) are not used.
    radius_prior_sigma : float
        Relative standard deviation of the radius prior.
    max_sweep_radii : float
        Longest sweep tried, in radii.

    Returns
    -------
    SweptFit
    """
    fail = SweptFit(_DISC_FAIL, math.nan)
    ux, uy = float(direction[0]), float(direction[1])
    nu = math.hypot(ux, uy)
    if not (nu > 0 and radius_px > 2.0 and iterations >= 1):
        return fail
    ux, uy = ux / nu, uy / nu
    H, W = image.shape[:2]
    r0 = float(radius_px)
    x, y, r = float(x_px), float(y_px), r0
    n = int(min(96, max(24, round(2 * math.pi * r))))
    th = np.arange(n) * (2 * math.pi / n)
    c, s = np.cos(th), np.sin(th)
    A = np.column_stack([np.ones(n), c, s])
    cphi, sphi = c * ux + s * uy, -c * uy + s * ux        # ray direction along / across the motion
    sweeps = [q * r0 for q in SWEEP_RADII if q <= max_sweep_radii]
    optics = OPTICS_SIGMAS + tuple(sg for sg in _WIDE_OPTICS_SIGMAS if sg <= _WIDE_FRAC * r0)
    sweep, sig_o = math.nan, math.nan
    rng0 = max(3.0, 0.4 * r0) if first_range_px is None else float(first_range_px)
    # along the motion the start may be off by up to half the sweep (the peak of a score made for
    # discs): moved to the middle of the ends' half-level points first
    shift = _along_centre(image, x, y, r0, ux, uy, 1.0 + 0.5 * max(sweeps) / r0 + 0.35)
    if shift is not None and abs(shift) <= 0.75 * r0:
        x, y = x + shift * ux, y + shift * uy
    for it in range(iterations):
        choose = it == 0
        # (a ramp's optimum wanders further than a step's)
        rng_e = min(rng0 if choose else max(half_width_px, 0.2 * sweep), 0.45 * r)
        L_max = max(sweeps) if choose else sweep
        s_max = min(max(optics), _WINDOW_SIGMA) if choose else sig_o
        reach_out = 0.5 * L_max + rng_e + 2.5 * s_max + 1.0
        reach_in = min(0.85 * r, 0.5 * L_max + rng_e + max(0.3 * r, 2.5 * s_max))
        n_in, n_out = int(round(reach_in / step_px)), int(round(reach_out / step_px))
        d = step_px * np.arange(-n_in, n_out + 1)
        m = len(d)
        E = int(round(2 * rng_e / step_px)) + 1
        e = step_px * (np.arange(E) - E // 2)
        # the shape grid: sample q at trial offset i sits at t = r + d[q] - e[i], index q - i + E - 1
        t = r + d[0] - e[-1] + step_px * np.arange(m + E - 1)
        j0 = E - 1
        if not (0 <= x < W and 0 <= y < H):
            return fail
        rad = r + d
        reach = r + reach_out + 2.0
        xa, xb = max(0, int(x - reach)), min(W, int(math.ceil(x + reach)) + 1)
        ya, yb = max(0, int(y - reach)), min(H, int(math.ceil(y + reach)) + 1)
        crop = image[ya:yb, xa:xb].astype(np.float32)
        mapx = (x + c[:, None] * rad[None, :]).astype(np.float32)
        mapy = (y + s[:, None] * rad[None, :]).astype(np.float32)
        P = cv2.remap(crop, mapx - xa, mapy - ya, cv2.INTER_LINEAR,
                      borderMode=cv2.BORDER_REPLICATE).astype(np.float64)
        inside = ((mapx >= 0) & (mapx <= W - 1) & (mapy >= 0) & (mapy <= H - 1)).all(axis=1)

        def fit_at(sg: float, L: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return _ray_fit(P, _shapes(cphi, sphi, r, L, sg, t), d, e, j0, step_px)

        def total(sg: float, L: float) -> float:
            # (every ray's best residual, whether its optimum is inside the search or not: a ray
            # the model does not fit has its best on the search's border)
            rk = fit_at(sg, L)[2]
            return float(np.sort(np.where(inside, rk, np.inf))[: max(6, int(0.8 * n))].sum())

        def length(sg: float, Ls: list) -> float:
            # the sweep's length as the rays along the motion see it: each ray's best of ``Ls``
            # (a parabola through its residuals), their median (a ray crossing a rod or the beam
            # is one vote, not a residual that outweighs the rest)
            R = np.stack([fit_at(sg, L)[2] for L in Ls])              # (len(Ls), n)
            j = np.argmin(R, axis=0)
            per_ray = np.array([_parabola_min(Ls, R[:, k].tolist(), int(j[k])) for k in np.nonzero(along)[0]])
            return float(np.median(per_ray)) if len(per_ray) else 0.0

        # the sweep's length is told by the rays along the motion (across it the edge hardly
        # changes), the optics' width by all
        along = inside & (np.abs(cphi) >= 0.5)
        if choose:
            # the length on a grid at a middling optics width, then the width, then the length
            # again on the grid at that width
            sweep = length(_SIGMA_FIRST, sweeps)
            sig_o = min(optics, key=lambda sg: total(sg, sweep))
            sweep = length(sig_o, sweeps)
        else:
            # the length again between its neighbours a tenth of a radius either way
            dL = 0.1 * r0
            sweep = length(sig_o, [max(sweep - dL, 0.0) + k * dL for k in range(3)])
        e_k, h_k, _ = fit_at(sig_o, sweep)
        ah = np.abs(h_k)
        ok = inside & np.isfinite(e_k)
        if np.count_nonzero(ok) < max(8, 0.3 * n):
            return fail
        con = float(median(ah[ok]))
        good = ok & (ah > max(min_contrast, 0.3 * con))
        if np.count_nonzero(good) < max(8, 0.3 * n):
            return fail
        ek = np.where(good, e_k, 0.0)
        # rays along the motion see a ramp L long: their offsets are noisier
        sig_k = np.sqrt(sig_o ** 2 + (sweep * cphi) ** 2 / 12.0)
        wts = ah * ah * (sig_o / sig_k) * good
        # the first passes hold the radius (the sweep's length and the radius trade off where the
        # ball's shading meets the ramps); the last fits it with the prior beside it
        last = it == iterations - 1
        Ae = np.column_stack([A if last else A[:, 1:], ek])
        sol, res = _wls(Ae, wts)
        for _ in range(2):
            sg = max(1.4826 * float(median(np.abs(res[good]))), 0.05)
            u2 = (res / (4.685 * sg)) ** 2
            sol, res = _wls(Ae, wts * np.where(u2 < 1, (1 - u2) ** 2, 0.0))
        sg = 1.4826 * float(median(np.abs(res[good]))) + 0.01
        good &= np.abs(res) < max(3.0 * sg, 0.15)
        if np.count_nonzero(good) < max(8, 0.3 * n):
            return fail
        wts = wts * good
        G = _gram(Ae, wts)
        if last:
            kap = float(wts @ (res * res)) / max(np.count_nonzero(good) - 3, 1)
            sol = _solve_gram(G, (r0 - r, kap / (radius_prior_sigma * r0) ** 2))
        else:
            sol = [0.0] + _solve_gram(G)
        dr, dx, dy = sol
        if abs(dx) > reach_out or abs(dy) > reach_out:
            return fail
        x, y, r = x + dx, y + dy, r + dr
        if not r > 2.0:
            return fail
    res = Ae @ np.array([-v for v in sol] + [1.0])
    used = int(np.count_nonzero(good))
    kappa = float(wts @ (res * res)) / max(used - 3, 1)
    cov = _inv3_lower_right(G)
    if cov is None:
        return fail
    # (each point scaled to a sharp edge's noise: a ramp's offset is noisier by sig_k / sig_o)
    rg = (res * (sig_o / sig_k))[good]
    rms = math.sqrt(float(rg @ rg) / len(rg))
    fit = DiscFit(x, y, r, kappa * cov, used, n, con, rms, float(sig_o))
    return SweptFit(fit, float(sweep), float(np.count_nonzero(good & (h_k > 0)) / max(used, 1)),
                    _sign_sectors(h_k[good] > 0))
