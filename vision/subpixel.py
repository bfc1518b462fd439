"""Sub-pixel centre of a disc: a step model fitted along rays, then a robust circle fit.

Why this estimator: the information about a disc's position is in its edge (the Cramer-Rao
bound is ``sigma^2 / sum((dI/dx)^2)``, and ``dI/dx`` is large only there). A binary centroid
throws the grey levels away; a grey-level centroid adds the noise of every interior and
background pixel and is biased by a non-uniform background (the beam behind the ball) and by
shading; a mid-level crossing is biased when the ball is shaded towards its limb. Here:

1. ``n`` rays leave the current centre estimate at equal angles; each is sampled (bilinear,
   ``cv2.remap``) every ``step_px`` across the expected edge.
2. Along each ray, a blurred step with a *linear* trend on each side,

       p(d) = (a + b (d - e)) (1 - S(d - e)) + (c + g (d - e)) S(d - e),
       S(u) = Phi(u / sigma_e)   (Gaussian blur of width sigma_e),

   is fitted by least squares: for each trial edge position ``e`` on a grid the four levels are
   linear (precomputed orthonormal bases), the residual is minimised over the grid and refined
   by a parabola. Each ray has its own levels and slopes, so a background that differs around
   the ball (beam below, wall above), shading across and towards the limb of a lit sphere, and
   a contrast that changes sign around the ball (a ball darker than the wall at its bottom) do
   not bias the edge. The edge width ``sigma_e`` is chosen from a few values by the residual.
   Under Gaussian noise this is the maximum-likelihood edge of that model.
3. The edge offsets ``e_k`` are fitted with the linearised circle
   ``e_k = dr + dx cos(theta_k) + dy sin(theta_k)``, weighted by the squared step height,
   with Tukey reweighting and then rejection of outliers (rays crossing the beam's edge, a
   reflection, an occluder). With a radius prior (the rig knows how big the ball looks) the
   first iterations hold the radius and the last one fits it with the prior as a pseudo-
   observation, so a partly hidden disc keeps its centre.
4. Steps 1-3 are repeated around the new centre with a narrower search. Optionally
   (``final_flat``) a last pass fits flat levels only on the rays kept so far: the slopes make
   each edge about twice as noisy (on a uniform disc: 1.5x the CRB flat, 3x with slopes), but a
   shaded sphere biases the flat model by tenths of a pixel, so it is off by default.

The covariance of the centre comes from the fit residuals. Input is a *ball-up* image
(``vision.threshold.ball_up``), though step 2 does not care about the polarity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from vision.kernels import active_kernels
from vision.small_arrays import median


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
        Median step height of the rays used, grey levels.
    rms_px : float
        RMS residual of the edge points, pixels.
    edge_sigma_px : float
        Edge width chosen (Gaussian sigma, pixels).
    radius_free_px : float
        The radius fitted without the prior (tells a ball from a smaller round object).
    """

    x_px: float
    y_px: float
    radius_px: float
    cov_px2: np.ndarray
    rays_used: int
    rays_total: int
    contrast: float
    rms_px: float
    edge_sigma_px: float = math.nan
    radius_free_px: float = math.nan

    @property
    def ok(self) -> bool:
        return math.isfinite(self.x_px)


_FAIL = DiscFit(math.nan, math.nan, math.nan, np.full((2, 2), math.nan), 0, 0, 0.0, math.nan)
_SIGMAS = (0.55, 0.8, 1.15, 1.65, 2.4)
# softer edges a large ball may have (a webcam's defocus and lens, motion blur): tried only when
# the width is at most _WIDE_FRAC of the radius (never on a ball of 13 px radius or less)
_WIDE_SIGMAS = (3.5, 5.0)
_WIDE_FRAC = 0.18
_ROBUST = (0, 1, 2, 3)   # levels and slopes on both sides
_HWF = 2.0
_IN_FRAC = 0.3
_RNG_SIGMAS = 1.0   # once the edge width is known: the edge search reaches at least this many widths
_IN_SIGMAS = 2.0    # ... and the window inside the ball at least this many (a soft edge's inner flank)
_FLAT = (0, 2)           # levels only: more efficient, for the final pass on rays known good


@lru_cache(maxsize=256)
def _bases(m: int, step: float, d0: float, sigma: float, e_lo: float, e_n: int, model: tuple
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal bases of the step model (columns ``model`` of the 4-level one) for each trial edge.

    Returns
    -------
    Q : (M, E * k) float64
        The E bases side by side (one matrix product projects every ray on all of them; in
        float64: the residual is a difference of sums of squares of ~1e6, which float32 rounds
        to a tenth of a grey level squared, enough to move a ray's best grid point on a tie).
    Rdiff : (E, k) float64
        Rows of ``R^-1`` giving the step height (inside minus outside level) from the projections.
    e : (E,) float64
        The trial edges.
    """
    from scipy.special import ndtr     # (on first use: scipy.special is ~0.15 s of a tracker's start-up)

    d = d0 + step * np.arange(m)
    e = e_lo + step * np.arange(e_n)
    u = d[None, :] - e[:, None]
    S = ndtr(u / sigma)
    cols = [1 - S, (1 - S) * u, S, S * u]
    X = np.stack([cols[i] for i in model], axis=-1)            # (E, M, k)
    Q, R = np.linalg.qr(X)
    Rinv = np.linalg.inv(R)
    k = len(model)
    Qcat = np.ascontiguousarray(Q.transpose(1, 0, 2).reshape(m, e_n * k))
    Rdiff = Rinv[:, 0, :] - Rinv[:, model.index(2), :]
    for arr in (Qcat, Rdiff, e):
        arr.setflags(write=False)
    return Qcat, Rdiff, e


def _edges(P: np.ndarray, step: float, d0: float, sigma: float, e_lo: float, e_n: int,
           model: tuple = _ROBUST) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best edge offset, step height (inside minus outside level) and residual per ray."""
    n, m = P.shape
    Q, Rdiff, e = _bases(m, step, round(d0, 6), sigma, round(e_lo, 6), e_n, model)
    PQ = P @ Q
    # squared norms of the projections: the (n, E k) squares summed in blocks of k by a product
    res = np.einsum("ij,ij->i", P, P)[:, None] - np.square(PQ) @ _block_sum(e_n, len(model))
    return _best_edges(res, PQ.reshape(n, e_n, len(model)), Rdiff, e, step)


@lru_cache(maxsize=64)
def _block_sum(e_n: int, k: int) -> np.ndarray:
    """(E k, E) matrix summing consecutive blocks of ``k`` columns, read-only."""
    B = np.kron(np.eye(e_n), np.ones((k, 1)))
    B.setflags(write=False)
    return B


def _best_edges(res: np.ndarray, proj: np.ndarray, Rdiff: np.ndarray, e: np.ndarray, step: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From the residuals (n, E) and projections (n, E, k) on each trial edge's basis: the best
    edge per ray (parabola through the residuals), its step height and its residual."""
    n, e_n = res.shape
    i = res.argmin(axis=1)
    ic = np.minimum(np.maximum(i, 1), e_n - 2)
    # flat indices (one index array, not two: a third of the fancy-indexing overhead)
    f = res.ravel()
    b = ic + e_n * np.arange(n)
    r0, r1, r2 = f[b - 1], f[b], f[b + 1]
    den = r0 - 2 * r1 + r2
    pos = den > 0
    sh = np.where(pos, 0.5 * (r0 - r2) / np.where(pos, den, 1.0), 0.0)
    best = e[ic] + step * np.minimum(np.maximum(sh, -1.0), 1.0)
    # step height at the best grid point: (R^-1 Q^T p)[inside] - (...)[outside]
    height = np.einsum("ij,ij->i", Rdiff[ic], proj.reshape(n * e_n, -1)[b])
    # an optimum on the grid's border is another edge or none: flag with NaN
    best[(i == 0) | (i == e_n - 1)] = np.nan
    return best, height, f[b + (i - ic)]


def _edges_choose(P: np.ndarray, step: float, d0: float, sigmas: tuple, e_lo: float, e_n: int
                  ) -> tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`_edges` for the edge width (of ``sigmas``) whose better half of the rays fits best
    (only the winner's edges are refined).

    One product per width: a single wide one (M x 5 E k) is no faster, and large enough for a
    threaded BLAS to fight over a shared machine's cores (10x slower there).
    """
    n, m = P.shape
    pp = np.einsum("ij,ij->i", P, P)[:, None]
    h = max(1, n // 2)
    best = None
    for sg in sigmas:
        Q, Rdiff, e = _bases(m, step, round(d0, 6), sg, round(e_lo, 6), e_n, _ROBUST)
        proj = (P @ Q).reshape(n, e_n, len(_ROBUST))
        res = pp - np.einsum("ijk,ijk->ij", proj, proj)
        rmin = res.min(axis=1)
        tot = float(np.partition(rmin, h - 1)[:h].sum()) if h < n else float(rmin.sum())
        if best is None or tot < best[0]:
            best = (tot, sg, res, proj, Rdiff, e)
    _, sg, res, proj, Rdiff, e = best
    return sg, _best_edges(res, proj, Rdiff, e, step)


@lru_cache(maxsize=64)
def _sigmas_for(r: float) -> tuple[float, ...]:
    """The edge widths tried for a disc of radius ``r`` (see ``_WIDE_SIGMAS``)."""
    return _SIGMAS + tuple(s for s in _WIDE_SIGMAS if s <= _WIDE_FRAC * r)


@lru_cache(maxsize=64)
def _circle_cached(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_circle`, cached."""
    return _circle(n)


def _circle(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directions (cos, sin) of ``n`` rays and the circle's design matrix (1, cos, sin), read-only."""
    th = np.arange(n) * (2 * math.pi / n)
    c, s = np.cos(th), np.sin(th)
    A = np.column_stack([np.ones(n), c, s])
    for arr in (c, s, A):
        arr.setflags(write=False)
    return c, s, A


@lru_cache(maxsize=4096)
def _rays(n: int, shape_key: bytes | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Ray directions (cos, sin), the circle's design matrix (1, cos, sin), the expected
    silhouette's relative radius along each ray (1 for a circle) and its mean radius, pixels
    (NaN for a circle); read-only, cached (the tracker asks for the same few again and again)."""
    c, s, A = _circle(n)
    if shape_key is not None:
        (a, b), (_, d) = np.frombuffer(shape_key, dtype=np.float64).reshape(2, 2).tolist()
        det = a * d - b * b                     # S^-1 = [[d, -b], [-b, a]] / det
        rk = np.sqrt(det / (d * c * c - 2 * b * c * s + a * s * s))
        rmean = float(rk.mean())
        rel = rk / rmean
        rel.setflags(write=False)
    else:
        rel, rmean = _ones(n), math.nan
    return c, s, A, rel, rmean


@lru_cache(maxsize=64)
def _ones(n: int) -> np.ndarray:
    o = np.ones(n)
    o.setflags(write=False)
    return o


@lru_cache(maxsize=512)     # ~30 kB each: 15 MB at most
def _ray_offsets(n: int, shape_key: bytes | None, r: float, d0: float, step: float, m: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Sample offsets from the centre, (n, m) x and y, pixels: ``m`` samples from ``d0`` every
    ``step`` across the expected silhouette of mean radius ``r`` along each ray."""
    c, s, _, rel, _ = _rays(n, shape_key)
    d = d0 + step * np.arange(m)
    rad = np.maximum(r * rel[:, None] + d[None, :], 0.0)
    ox, oy = c[:, None] * rad, s[:, None] * rad
    ox.setflags(write=False)
    oy.setflags(write=False)
    return ox, oy


def refine_disc(image: np.ndarray, x_px: float, y_px: float, radius_px: float, *,
                half_width_px: float = 1.5, first_extra_px: float = 3.0, iterations: int = 3,
                step_px: float = 0.5, min_contrast: float = 4.0,
                min_ray_fraction: float = 0.3, radius_prior_px: float | None = None,
                radius_prior_sigma: float = 0.03, edge_sigma_px: float | None = None,
                shape_px2: np.ndarray | None = None, final_flat: bool = False,
                flat_half_width_px: float = 1.0, robust_start: bool = False) -> DiscFit:
    """Refine a disc's centre.

    Parameters
    ----------
    image : (H, W) uint8 array
    x_px, y_px, radius_px : float
        Starting estimate (within about ``half_width_px + first_extra_px`` of the truth).
    half_width_px : float
        Half-range searched for each ray's edge in the last iterations, pixels.
    first_extra_px : float
        Extra half-range of the first iteration, for a rough start.
    iterations : int
    step_px : float
        Sample spacing along the rays (and of the edge grid).
    min_contrast : float
        Rays whose step is smaller (grey levels) are not used.
    min_ray_fraction : float
        Fewer usable rays than this fraction of all rays: the fit fails (not a disc).
    radius_prior_px : float, optional
        Expected radius (see the module docstring, step 3).
    radius_prior_sigma : float
        Relative standard deviation of the prior.
    edge_sigma_px : float, optional
        Edge width; default: chosen in the first iteration from a few values.
    shape_px2 : (2, 2) array, optional
        Expected silhouette as an ellipse ``{p: (p - c)^T S^-1 (p - c) = 1}`` (a sphere seen off
        the optical axis is elongated radially by ``1 / cos(theta)``, 8 % at 0.4 rad, and the lens
        squeezes it). The rays then start on this ellipse and ``dr`` scales it; the radius prior is
        its mean radius. Without it the silhouette is a circle.
    final_flat : bool
        After the robust iterations, one more pass on the rays they kept, with flat levels
        (no slopes) and a narrow window: less noise for uniformly bright discs, biased on
        shaded balls (see step 4 of the module docstring).
    flat_half_width_px : float
        Half-range of the edge search in that pass.
    robust_start : bool
        With a radius prior, start from the centre most edge points agree with (pairs of edge
        points 90 and 120 degrees apart each give a centre for the known radius; the one with
        most points within 0.05 r of the circle wins): up to about half the rays may see an
        occluder or the beam instead of the ball. Off by default: on rendered frames with a
        half-hidden ball it also found wrong circles through the occluder's edge (10 px off).

    Returns
    -------
    DiscFit
    """
    kern = active_kernels()
    if (kern is not None and not (final_flat or robust_start) and iterations >= 1 and step_px in _EXACT_STEPS
            and image.dtype == np.uint8 and image.ndim == 2):
        return _refine_disc_compiled(kern, image, x_px, y_px, radius_px, half_width_px, first_extra_px,
                                     iterations, step_px, min_contrast, min_ray_fraction, radius_prior_px,
                                     radius_prior_sigma, edge_sigma_px, shape_px2)
    H, W = image.shape
    x, y, r = float(x_px), float(y_px), max(float(radius_px), 1.5)
    if radius_prior_px is not None and radius_prior_px > 0:
        r = float(radius_prior_px)
    n = int(min(96, max(16, round(2 * math.pi * r))))
    shape_key = None if shape_px2 is None else np.asarray(shape_px2, dtype=np.float64).tobytes()
    c, s, A, rel, rmean = _rays(n, shape_key)
    if shape_px2 is not None and not (radius_prior_px and radius_prior_px > 0):
        r = rmean if not radius_px else r
    cov = np.full((2, 2), math.nan)
    used, con_med, rms = 0, 0.0, math.nan
    sig_e = edge_sigma_px
    prev_good = None
    for it in range(iterations + (1 if final_flat else 0)):
        flat = final_flat and it == iterations
        rng_e = half_width_px + (first_extra_px if it == 0 and iterations > 1 else 0.0)
        if flat:
            rng_e = flat_half_width_px
        # the edge width is chosen in the first iteration (from the rays' residuals)
        choose = edge_sigma_px is None and it == 0
        if not (flat or choose):
            rng_e = max(rng_e, _RNG_SIGMAS * sig_e)   # a soft edge's optimum wanders further
        rng_e = min(rng_e, 0.45 * r)
        sigmas = _sigmas_for(r) if choose else (sig_e,)
        hw = rng_e + (1.5 if flat else _HWF) * max(sigmas) + 0.5
        # inside the ball the window stops short of the middle: a lit sphere's shading curves
        # (a blurred edge of a small ball would otherwise reach across half the ball); once the
        # edge width is known, at least _IN_SIGMAS widths of the inner flank (a soft edge's
        # inner levels are otherwise confounded with the step)
        hw_in = min(hw, rng_e + max(_IN_FRAC * r, 0.0 if choose else _IN_SIGMAS * sig_e))
        e_n = int(round(2 * rng_e / step_px)) + 1
        e_lo = -step_px * (e_n // 2)
        n_in = int(round(hw_in / step_px))
        m = n_in + int(round(hw / step_px)) + 1
        d0 = -step_px * n_in
        reach = r + hw + 2.0
        xa, xb = max(0, int(x - reach)), min(W, int(math.ceil(x + reach)) + 1)
        ya, yb = max(0, int(y - reach)), min(H, int(math.ceil(y + reach)) + 1)
        if xb - xa < 3 or yb - ya < 3:
            return _FAIL
        crop = image[ya:yb, xa:xb]
        ox, oy = _ray_offsets(n, shape_key, r, round(d0, 6), step_px, m)
        mapx = (ox + (x - xa)).astype(np.float32)
        mapy = (oy + (y - ya)).astype(np.float32)
        P = cv2.remap(crop, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        P = P.astype(np.float64)
        if choose:
            sig_e, (e, height, _) = _edges_choose(P, step_px, d0, sigmas, e_lo, e_n)
        else:
            e, height, _ = _edges(P, step_px, d0, sig_e, e_lo, e_n, _FLAT if flat else _ROBUST)
        ah = np.abs(height)
        ok = np.isfinite(e)
        if flat:
            ok &= prev_good
        if np.count_nonzero(ok) < max(6, min_ray_fraction * n):
            return _FAIL
        con_med = float(median(ah[ok]))
        good = ok & (ah > max(min_contrast, min_ray_fraction * con_med))
        if np.count_nonzero(good) < max(6, min_ray_fraction * n):
            return _FAIL
        e[~good] = 0.0
        if it == 0 and radius_prior_px and robust_start:
            # many rays may see something else (an occluder's straight edge, the beam): find the
            # centre that most edge points agree with before any least squares
            shift, inl = _consensus_centre(c, s, r * rel + e, good, r, max(0.6, 0.05 * r))
            if inl is not None and np.count_nonzero(inl) >= max(6, min_ray_fraction * n):
                e = np.where(good, e - (shift[0] * c + shift[1] * s), 0.0)
                x, y = x + shift[0], y + shift[1]
                good = inl
        ah2 = ah * ah
        wts = ah2 * good
        # with a tight prior the first passes hold the radius (a partly hidden disc keeps its
        # centre); a loose one (a told radius, a wide-angle lens) may be off by more than the
        # narrowed edge search: the radius is then fitted in every pass, the prior beside it
        centre_only = (bool(radius_prior_px) and it < iterations - 1 and not flat
                       and radius_prior_sigma * radius_prior_px <= 0.5 * half_width_px)
        # design matrix and observations side by side: one Gram matrix per weighting gives
        # the normal equations of every solve (see _gram)
        k = 2 if centre_only else 3
        Ae = np.empty((n, k + 1))
        Ae[:, :k] = A[:, 3 - k:]
        Ae[:, k] = e
        sol, res = _wls(Ae, wts)
        # outliers: a few Tukey-reweighted passes, then rays beyond 3 robust sigmas are dropped
        for _ in range(2):
            sig = max(1.4826 * float(median(np.abs(res[good]))), 0.05)
            u = res / (4.685 * sig)
            u2 = u * u
            tw = np.where(u2 < 1, (1 - u2) ** 2, 0.0)
            sol, res = _wls(Ae, wts * tw)
        sig = 1.4826 * median(np.abs(res[good])) + 0.01
        good &= np.abs(res) < max(3.0 * sig, 0.15)
        if np.count_nonzero(good) < max(6, min_ray_fraction * n):
            return _FAIL
        wts = ah2 * good
        G = _gram(Ae, wts)
        prior = None
        if radius_prior_px and not centre_only:
            kap = float(wts @ (res * res)) / max(np.count_nonzero(good) - 3, 1)
            prior = (float(radius_prior_px) - r, kap / (radius_prior_sigma * radius_prior_px) ** 2)
        sol = _solve_gram(G, prior)
        res = Ae @ np.array([-v for v in sol] + [1.0])
        last = it == iterations - 1 + (1 if final_flat else 0)
        if last:   # (only the last pass's is returned)
            r_free = r + (_solve_gram(G)[0] if not centre_only else 0.0)
        if centre_only:
            sol = [0.0] + sol
        dr, dx, dy = sol
        if abs(dx) > hw or abs(dy) > hw:
            return _FAIL
        x, y, r = x + dx, y + dy, r + dr
        used = np.count_nonzero(good)
        if final_flat:
            prev_good = good.copy()
        if not last:
            continue  # the covariance is only needed from the last pass
        kappa = float(wts @ (res * res)) / max(used - 3, 1)
        cov = _inv3_lower_right(G if not centre_only else _gram(np.column_stack([A, e]), wts))
        if cov is None:
            return _FAIL
        cov = kappa * cov
        rg = res[good]
        rms = math.sqrt(float(rg @ rg) / len(rg))
    return DiscFit(x, y, r, cov, used, n, con_med, rms, float(sig_e), float(r_free))


# --- the compiled path (vision.kernels) ------------------------------------------------------
#: sample steps whose grids the kernel builds exactly as the reference does (multiples of a power of
#: two: the reference's ``round(d0, 6)`` changes nothing)
_EXACT_STEPS = (0.25, 0.5, 1.0)
_ALL_SIGMAS = np.array(_SIGMAS + _WIDE_SIGMAS)
_BASES_CACHE: list = []


def _refine_disc_compiled(kern, image, x_px, y_px, radius_px, half_width_px, first_extra_px, iterations,
                          step_px, min_contrast, min_ray_fraction, radius_prior_px, radius_prior_sigma,
                          edge_sigma_px, shape_px2) -> DiscFit:
    """:func:`refine_disc` by ``vision.track_kernels.refine_disc`` (the ray set is made here, as
    the reference makes it; the iterations are one kernel call)."""
    x, y, r = float(x_px), float(y_px), max(float(radius_px), 1.5)
    has_prior = radius_prior_px is not None and radius_prior_px > 0
    if has_prior:
        r = float(radius_prior_px)
    n = int(min(96, max(16, round(2 * math.pi * r))))
    c, s, _ = _circle_cached(n)
    sa = sb = sd = 0.0
    if shape_px2 is not None:
        (sa, sb), (_, sd) = np.asarray(shape_px2, dtype=np.float64).tolist()
        if not has_prior and not radius_px:      # (the mean radius: only then the reference's _rays)
            r = _rays(n, np.asarray(shape_px2, dtype=np.float64).tobytes())[4]
    if not _BASES_CACHE:
        _BASES_CACHE.append(kern.new_bases_cache())
    # (the rays' relative radii are made in the kernel: a tracked ball's silhouette conic changes
    # every few frames, and _rays' numpy calls cost more than the rest of this glue)
    out = kern.refine_disc(np.ascontiguousarray(image), x, y, r, c, s, sa, sb, sd, shape_px2 is not None,
                           float(half_width_px), float(first_extra_px), int(iterations),
                           float(step_px), float(min_contrast), float(min_ray_fraction),
                           float(radius_prior_px) if has_prior else 0.0, float(radius_prior_sigma),
                           math.nan if edge_sigma_px is None else float(edge_sigma_px), _ALL_SIGMAS, len(_SIGMAS),
                           _WIDE_FRAC, _BASES_CACHE[0])
    if out[0] != kern.OK:
        return _FAIL
    _, x, y, r, cxx, cxy, cyy, used, con, rms, sig_e, r_free = out
    return DiscFit(x, y, r, np.array([[cxx, cxy], [cxy, cyy]]), used, n, con, rms, sig_e, r_free)


def _consensus_centre(c: np.ndarray, s: np.ndarray, dist: np.ndarray, good: np.ndarray, r: float,
                      tol: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Centre shift most edge points agree with, for a known radius, and its inliers.

    Edge points are ``dist_k * (c_k, s_k)`` around the current centre. Each pair of points a
    quarter and a third of a turn apart gives the centre of the radius-``r`` circle through
    both (the solution nearer the current centre); the candidate with most points within
    ``tol`` of its circle wins.
    """
    n = len(c)
    px, py = dist * c, dist * s
    idx = np.nonzero(good)[0]
    if len(idx) < 6:
        return np.zeros(2), None
    i = np.concatenate([idx, idx])
    j = np.concatenate([(idx + n // 4) % n, (idx + n // 3) % n])
    keep = good[j]
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return np.zeros(2), None
    mx, my = 0.5 * (px[i] + px[j]), 0.5 * (py[i] + py[j])
    dx, dy = px[j] - px[i], py[j] - py[i]
    half = 0.25 * (dx * dx + dy * dy)
    h2 = r * r - half
    ok = (h2 > 0) & (half > 0.25 * r * r * 0.25)
    if not ok.any():
        return np.zeros(2), None
    i, mx, my, dx, dy, half, h2 = i[ok], mx[ok], my[ok], dx[ok], dy[ok], half[ok], h2[ok]
    k = np.sqrt(h2 / (4 * half))
    # two solutions m +/- k * perp(d); take the one nearer the current centre (the origin)
    c1x, c1y = mx - k * dy, my + k * dx
    c2x, c2y = mx + k * dy, my - k * dx
    first = c1x * c1x + c1y * c1y <= c2x * c2x + c2y * c2y
    cx, cy = np.where(first, c1x, c2x), np.where(first, c1y, c2y)
    gx, gy = px[idx], py[idx]
    dd = np.abs(np.hypot(gx[None, :] - cx[:, None], gy[None, :] - cy[:, None]) - r)
    votes = (dd < tol).sum(axis=1)
    b = int(np.argmax(votes))
    inl = np.zeros(n, bool)
    inl[idx[dd[b] < 2 * tol]] = True
    return np.array([cx[b], cy[b]]), inl


def _gram(Ae: np.ndarray, wts: np.ndarray) -> list:
    """``Ae^T diag(wts) Ae`` as nested lists, for ``Ae = [A | e]`` (n, k + 1): the normal matrix
    ``A^T W A`` (first k rows and columns), ``A^T W e`` (last column) and ``e^T W e``."""
    return ((Ae.T * wts) @ Ae).tolist()


def _solve_gram(G: list, prior: tuple[float, float] | None = None) -> list:
    """Weighted least squares from a Gram matrix (:func:`_gram`), plus ``p[0] = prior[0]`` with
    weight ``prior[1]``; k = 2 or 3 unknowns, closed form (np.linalg's overhead dominates at
    this size), a 1e-9 ridge on the diagonal."""
    k = len(G) - 1
    N = [row[:k] for row in G[:k]]
    b = [row[k] for row in G[:k]]
    if prior is not None:
        N[0][0] += prior[1]
        b[0] += prior[1] * prior[0]
    if k == 2:
        a, c, d = N[0][0] + 1e-9, N[0][1], N[1][1] + 1e-9
        det = a * d - c * c
        return [(d * b[0] - c * b[1]) / det, (a * b[1] - c * b[0]) / det]
    if k == 3:
        (a, bb, c), (_, d, e_), (_, _, f) = N
        a, d, f = a + 1e-9, d + 1e-9, f + 1e-9
        x, y, z = b
        A11, A12, A13 = d * f - e_ * e_, c * e_ - bb * f, bb * e_ - c * d
        A22, A23, A33 = a * f - c * c, bb * c - a * e_, a * d - bb * bb
        det = a * A11 + bb * A12 + c * A13
        return [(A11 * x + A12 * y + A13 * z) / det, (A12 * x + A22 * y + A23 * z) / det,
                (A13 * x + A23 * y + A33 * z) / det]
    Nn = np.array(N) + 1e-9 * np.eye(k)
    return np.linalg.solve(Nn, np.array(b)).tolist()


def _wls(Ae: np.ndarray, wts: np.ndarray, prior: tuple[float, float] | None = None
         ) -> tuple[list, np.ndarray]:
    """Weighted least squares of ``A p = e`` with ``Ae = [A | e]`` (plus ``p[0] = prior[0]``
    with weight ``prior[1]``): the solution and the unweighted residuals ``e - A p``."""
    sol = _solve_gram(_gram(Ae, wts), prior)
    return sol, Ae @ np.array([-v for v in sol] + [1.0])


def _inv3_lower_right(G: list) -> np.ndarray | None:
    """The (x, y) block of ``(A^T diag(w) A)^-1`` for the (n, 3) circle design matrix, (2, 2),
    from the Gram matrix of ``[A | e]`` (:func:`_gram`); None when singular (closed form:
    np.linalg.inv's overhead dominates at this size)."""
    (a, bb, c, _), (_, d, e_, _), (_, _, f, _) = G[:3]
    A11, A12, A13 = d * f - e_ * e_, c * e_ - bb * f, bb * e_ - c * d
    A22, A23, A33 = a * f - c * c, bb * c - a * e_, a * d - bb * bb
    det = a * A11 + bb * A12 + c * A13
    if not (abs(det) > 1e-300) or not math.isfinite(det):
        return None
    return np.array([[A22, A23], [A23, A33]]) / det


def profile_radius(image: np.ndarray, x_px: float, y_px: float, r_lo: float, r_hi: float,
                   step_px: float = 0.5, n_rays: int = 32) -> float:
    """Radius of the strongest edge around (x, y) between ``r_lo`` and ``r_hi``, pixels.

    The mean over ``n_rays`` rays of the absolute radial derivative (either sign, so shading
    that reverses the contrast does not cancel out) peaks at the disc's edge; the peak is refined
    by a parabola. A size check that does not lean on a radius prior: a smaller glint or a
    larger blob shows its own radius here. NaN when the peak is at the range's ends.
    """
    kern = active_kernels()
    if kern is not None and image.dtype == np.uint8 and image.ndim == 2:
        # (the offsets made in the kernel from the radii and the directions: a tracked ball's
        # expected radius changes every few frames, a miss of _profile_offsets' cache)
        rad = np.arange(max(float(r_lo), 0.5), float(r_hi) + 1e-9, float(step_px))
        if len(rad) < 5:
            return math.nan
        c, s = _profile_directions(int(n_rays))
        return kern.profile_radius(np.ascontiguousarray(image), float(x_px), float(y_px), rad, c, s, float(step_px))
    rad, ox, oy = _profile_offsets(float(r_lo), float(r_hi), float(step_px), int(n_rays))
    if len(rad) < 5:
        return math.nan
    mapx = (x_px + ox).astype(np.float32)
    mapy = (y_px + oy).astype(np.float32)
    P = cv2.remap(image, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    g = np.abs(P[:, 2:] - P[:, :-2]).mean(axis=0)
    j = int(np.argmax(g))
    if j == 0 or j == len(g) - 1:
        return math.nan
    den = g[j - 1] - 2 * g[j] + g[j + 1]
    sh = 0.5 * (g[j - 1] - g[j + 1]) / den if den < 0 else 0.0
    return float(rad[1 + j] + step_px * min(max(float(sh), -1.0), 1.0))


@lru_cache(maxsize=16)
def _profile_directions(n_rays: int) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of :func:`profile_radius`'s ray angles (as _profile_offsets computes them)."""
    th = np.arange(n_rays) * (2 * math.pi / n_rays)
    c, s = np.cos(th), np.sin(th)
    for a in (c, s):
        a.setflags(write=False)
    return c, s


@lru_cache(maxsize=256)
def _profile_offsets(r_lo: float, r_hi: float, step_px: float, n_rays: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radii and (n_rays, len(radii)) x and y offsets of :func:`profile_radius`'s samples."""
    th = np.arange(n_rays) * (2 * math.pi / n_rays)
    rad = np.arange(max(r_lo, 0.5), r_hi + 1e-9, step_px)
    ox, oy = np.outer(np.cos(th), rad), np.outer(np.sin(th), rad)
    for a in (rad, ox, oy):
        a.setflags(write=False)
    return rad, ox, oy
