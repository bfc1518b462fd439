"""Sub-pixel centre of a disc: edge points along rays, then a weighted circle fit.

Why this estimator: the information about a disc's position is in its edge (the Cramer-Rao
bound is ``sigma^2 / sum((dI/dx)^2)``, and ``dI/dx`` is non-zero only there). A binary centroid
throws the grey levels away, and a grey-level centroid adds the noise of every interior and
background pixel and is biased by a non-uniform background (the beam behind the ball). Here:

1. ``n`` rays leave the current centre estimate at equal angles; each is sampled (bilinear,
   ``cv2.remap``) at steps of ``step_px`` from ``r - w - 1`` to ``r + w + 1``.
2. Each ray has its *own* inner and outer level (mean of its first and last pixel of samples,
   smoothed over a few neighbouring rays), so a background that differs around the ball (beam
   below, backdrop above) or shading on the ball does not bias the edge; the contrast may even
   change sign around the ball (a ball lit from above is darker than the wall at its bottom). The edge offset along the ray is the integral of the normalised
   profile ``clip((p - outer) / (inner - outer), 0, 1)`` across the window: for any symmetric blur
   it is the position of the edge, and it uses every sample of the ramp.
3. The edge offsets ``e_k`` are fitted by weighted least squares with the linearised circle
   ``e_k = dr + dx cos(theta_k) + dy sin(theta_k)`` (weights ``contrast_k^2``, since the noise of
   an edge position is ``sigma / contrast``). Rays with little contrast (occluded by the beam,
   ball against a background of its own brightness) and outliers (a reflection or the beam's edge
   inside the window) are dropped, then the fit is refitted.
4. Steps 1-3 are repeated around the new centre with a narrower window.

The covariance of the centre comes from the fit residuals, so it grows with noise, blur and
occlusion. Input is a *ball-up* image (see ``vision.threshold.ball_up``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class DiscFit:
    """Result of :func:`refine_disc`, in image pixels.

    Attributes
    ----------
    x_px, y_px, radius_px : float
        Refined centre and edge radius (NaN when the fit failed).
    cov_px2 : (2, 2) float array
        Covariance of (x, y), pixels^2, from the fit residuals.
    rays_used, rays_total : int
    contrast : float
        Median edge step of the rays (grey levels across 1 px).
    rms_px : float
        RMS residual of the edge points, pixels.
    """

    x_px: float
    y_px: float
    radius_px: float
    cov_px2: np.ndarray
    rays_used: int
    rays_total: int
    contrast: float
    rms_px: float

    @property
    def ok(self) -> bool:
        return math.isfinite(self.x_px)


_FAIL = DiscFit(math.nan, math.nan, math.nan, np.full((2, 2), math.nan), 0, 0, 0.0, math.nan)


def refine_disc(image: np.ndarray, x_px: float, y_px: float, radius_px: float, *,
                half_width_px: float = 2.5, first_extra_px: float = 1.5, iterations: int = 2,
                step_px: float = 0.5, min_contrast: float = 4.0,
                min_ray_fraction: float = 0.35) -> DiscFit:
    """Refine a disc's centre in a ball-up image.

    Parameters
    ----------
    image : (H, W) uint8 array
        Ball-up image (the ball brighter than its surroundings).
    x_px, y_px, radius_px : float
        Starting estimate (within about ``half_width_px + first_extra_px`` of the truth).
    half_width_px : float
        Half-width of the edge window of the last iteration (cover the blur: about 2 sigma + 1).
    first_extra_px : float
        Extra half-width of the first iteration, for a rough start.
    iterations : int
    step_px : float
        Sample spacing along the rays.
    min_contrast : float
        Rays whose edge step (grey levels over 1 px) is smaller are not used.
    min_ray_fraction : float
        Fewer usable rays than this fraction of all rays: the fit fails (not a disc).

    Returns
    -------
    DiscFit
    """
    H, W = image.shape
    x, y, r = float(x_px), float(y_px), max(float(radius_px), 1.5)
    n = int(min(128, max(16, round(2 * math.pi * r))))
    th = np.arange(n) * (2 * math.pi / n)
    c, s = np.cos(th), np.sin(th)
    A = np.column_stack([np.ones(n), c, s])
    cov = np.full((2, 2), math.nan)
    used, con_med, rms = 0, 0.0, math.nan
    edge_sd = 1.0  # edge width (sigma of the derivative), pixels; measured below
    for it in range(iterations):
        w = max(half_width_px, 2.5 * edge_sd + 0.5) + (first_extra_px if it == 0 and iterations > 1 else 0.0)
        d = np.arange(-w - 1.0, w + 1.0 + 1e-9, step_px)
        reach = r + w + 2.0
        xa, xb = max(0, int(x - reach)), min(W, int(math.ceil(x + reach)) + 1)
        ya, yb = max(0, int(y - reach)), min(H, int(math.ceil(y + reach)) + 1)
        if xb - xa < 3 or yb - ya < 3:
            return _FAIL
        crop = image[ya:yb, xa:xb]
        rad = r + d
        mapx = (x - xa + np.outer(c, rad)).astype(np.float32)
        mapy = (y - ya + np.outer(s, rad)).astype(np.float32)
        P = cv2.remap(crop, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        P = P.astype(np.float32)
        # derivative across 1 px (central difference of the half-pixel samples), at d[h:-h]
        h = max(1, int(round(0.5 / step_px)))
        G = P[:, :-2 * h] - P[:, 2 * h:]          # > 0 where the profile falls outward
        dg = d[h:len(d) - h]
        # the ball's edge is the strongest step along the ray, of either sign (a shaded ball
        # can be darker than its background on one side)
        jp = np.argmax(np.abs(G), axis=1)
        sign = np.sign(G[np.arange(n), jp])
        Gs = G * sign[:, None]
        peak = Gs[np.arange(n), jp]
        k = max(2, int(math.ceil((2.0 * edge_sd + 0.5) / step_px)))
        idx = np.clip(jp[:, None] + np.arange(-k, k + 1)[None, :], 0, len(dg) - 1)
        win = np.take_along_axis(Gs, idx, axis=1)
        # derivative centroid around the peak; the 15 % floor keeps the tails' noise out
        wgt = np.maximum(win - 0.15 * peak[:, None], 0.0)
        sw = wgt.sum(axis=1)
        e = (wgt * dg[idx]).sum(axis=1) / np.maximum(sw, 1e-6)
        con_med = float(np.median(peak))
        good = (peak > max(min_contrast, min_ray_fraction * con_med)) & (sw > 0)
        # a peak on the window's border is another edge, not this one
        good &= (jp >= k // 2) & (jp <= len(dg) - 1 - k // 2)
        if good.sum() < max(6, min_ray_fraction * n):
            return _FAIL
        wts = np.where(good, peak * peak, 0.0)
        sol, res = _wls(A, e, wts)
        # drop outliers (beam edge or a reflection inside the window) and refit
        sig = 1.4826 * np.median(np.abs(res[good])) + 0.02
        good &= np.abs(res) < max(3.0 * sig, 0.3)
        if good.sum() < max(6, min_ray_fraction * n):
            return _FAIL
        wts = np.where(good, peak * peak, 0.0)
        sol, res = _wls(A, e, wts)
        dr, dx, dy = sol
        if abs(dx) > w + 1 or abs(dy) > w + 1:
            return _FAIL
        x, y, r = x + dx, y + dy, r + dr
        used = int(good.sum())
        # edge width: second moment of the rays' derivative around their edges
        gm = wgt[good]
        dd = dg[idx[good]] - e[good][:, None]
        sd = math.sqrt(max(float((gm * dd * dd).sum() / max(gm.sum(), 1e-6)), 0.0))
        edge_sd = min(max(1.3 * sd, 0.6), 4.0)  # the 15 % floor trims the tails: undo roughly
        # noise model var(e_k) = kappa / peak_k^2; kappa from the weighted residuals
        kappa = float((wts * res * res).sum()) / max(used - 3, 1)
        Aw = A[good] * np.sqrt(wts[good])[:, None]
        try:
            cov3 = kappa * np.linalg.inv(Aw.T @ Aw)
        except np.linalg.LinAlgError:
            return _FAIL
        cov = cov3[1:, 1:]
        rms = float(np.sqrt(np.mean(res[good] ** 2)))
    return DiscFit(x, y, r, cov, used, n, con_med, rms)


def _wls(A: np.ndarray, e: np.ndarray, wts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least squares solution of ``A p = e`` and the residuals ``e - A p``."""
    Aw = A * wts[:, None]
    sol = np.linalg.solve(Aw.T @ A + 1e-9 * np.eye(3), Aw.T @ e)
    return sol, e - A @ sol


def _smooth_circular(v: np.ndarray, k: int) -> np.ndarray:
    """Circular moving average of ``v`` over ``2 k + 1`` neighbours."""
    if k <= 0:
        return v
    ext = np.concatenate([v[-k:], v, v[:k]])
    cs = np.concatenate([[0.0], np.cumsum(ext)])
    return ((cs[2 * k + 1:] - cs[:-2 * k - 1]) / (2 * k + 1)).astype(v.dtype)
