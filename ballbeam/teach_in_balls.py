"""The ball in a set of teach-in images, and what it looks like there (learned, not assumed).

One image alone can hold several round things (a bolt head on the pivot, a knob, a lamp's
reflection, a printed mark); a set of teach-in images tells the ball from them: the ball is the
round thing that moves from image to image and keeps its size. For each appearance tried -
grey with the ball brighter than its surroundings, grey darker, and, on colour images, the
ball's colour - every image's candidates are found (:func:`vision.detector.find_candidates`),
candidates at the same place in most images are dropped as fixtures, and each image's candidate
is chosen whose radius agrees with the others'. The appearance that finds the ball in the most
images, with the best fits, wins; its polarity and colour go into the rig file.

The colour is seeded from where the images differ (the ball moved there; on colour images the
difference is taken in colour, so a ball that is barely darker than the wall in grey still
shows), then read off the balls found.

Not for: fitting the rig (``calibration.teach_in``, ``calibration.rig_pose``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import cv2
import numpy as np

from calibration.rig import DetectionSettings
from calibration.validate import CalibrationError
from vision.appearance import FitImage, ball_colour, is_colour, to_grey
from vision.blobs import find_blobs
from vision.detector import DetectorParams, find_ball, find_candidates, refine_at
from vision.types import Detection, Status

#: a candidate within this many radii of a candidate in most other images is a fixture
STATIC_RADII = 0.5
#: the chosen balls' radii agree within this fraction of their median
RADIUS_AGREEMENT = 0.25


@dataclass(frozen=True)
class TeachInBalls:
    """The ball found in each teach-in image and the appearance that found it.

    Attributes
    ----------
    detections : tuple of Detection or None
        One per image, in order; None where the ball was not found (the caller may look again
        where it expects it, e.g. on a tilted beam, or refuse).
    settings : DetectionSettings
        With the learned polarity and, when it separates the ball, its colour.
    notes : tuple of str
        How the appearance was chosen, for the report.
    """

    detections: tuple
    settings: DetectionSettings
    notes: tuple


def grey_contrast(grey: np.ndarray, d: Detection) -> float:
    """Median grey inside 0.6 r of a detection minus the median in its ring 1.4 r .. 2.2 r."""
    H, W = grey.shape
    m = 2.2 * d.radius_px + 1
    x0, y0 = max(0, int(d.x_px - m)), max(0, int(d.y_px - m))
    x1, y1 = min(W, int(math.ceil(d.x_px + m)) + 1), min(H, int(math.ceil(d.y_px + m)) + 1)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    r2 = (xx - d.x_px) ** 2 + (yy - d.y_px) ** 2
    crop = grey[y0:y1, x0:x1]
    inside = crop[r2 <= (0.6 * d.radius_px) ** 2]
    ring = crop[(r2 >= (1.4 * d.radius_px) ** 2) & (r2 <= (2.2 * d.radius_px) ** 2)]
    if inside.size == 0 or ring.size == 0:
        return 0.0
    return float(np.median(inside)) - float(np.median(ring))


#: images with a longer side than this are compared at a size reduced by a whole factor to at
#: most this (:func:`moving_regions`: its per-pixel medians were half of a 4000 x 3000 teach-in's
#: time; ``benchmarks/bench_large_images.py`` times the calibration with and without)
MOVING_MAX_SIDE_PX = 1280
#: the relative sigma of a difference blob's radius as the edge fit's prior at it, where the fit
#: held to it as to a rig's predicted radius (``DetectorParams.radius_prior_sigma``, 2 %) fails:
#: the blob holds the ball's shadow and blur too (POV-Ray's green_clutter: 6-9 % over the ball's
#: radius), and on a ball larger than ~15 px that puts its edges outside the fit's last search
#: range (green_clutter at twice its size, a scratch trace: 45 of 96 rays, refused; 3 of 5 level
#: balls taken elsewhere and the calibration refused; now 4 found, 12 of 16 frames at 0.53 mm,
#: ``bench_pov.py --data`` on ``benchmarks/transformed_rigs.py``'s ``double``). Only as the
#: second try: as the first, in a scratch run over the set at its own size, the calibrations'
#: centres moved by tenths of a pixel, and two rigs' frames flipped to a look-alike (steel_rods
#: with its end stops, green_clutter with its board: one frame each, 132 and 304 mm off)
HINT_RADIUS_SIGMA = 0.1


def moving_regions(images: Sequence[np.ndarray], min_diff: float = 20.0, max_regions: int = 3
                   ) -> list[list[tuple[float, float, float]]]:
    """Where each image differs from the per-pixel median of the others: (x, y, radius) of the
    round difference blobs of ball-like size, roundest first (at most ``max_regions``; none with
    fewer than two images or where nothing moved).

    The difference is the largest over the colour channels (colour images) or grey. A ball's
    shadow moves with it and is round too, often with more contrast than a low-contrast ball:
    every round blob is kept, and the candidates near them compete on their fits.
    """
    if len(images) < 2:
        return [[] for _ in images]
    k = math.ceil(max(images[0].shape[:2]) / MOVING_MAX_SIDE_PX)
    if k > 1:
        # a large image's difference at a reduced size (a ball's blob stays tens of pixels
        # wide), the blobs scaled back
        h, w = images[0].shape[0] // k, images[0].shape[1] // k
        small = [cv2.resize(np.asarray(im), (w, h), interpolation=cv2.INTER_AREA) for im in images]
        return [[((x + 0.5) * k - 0.5, (y + 0.5) * k - 0.5, r * k) for x, y, r in hints]
                for hints in moving_regions(small, min_diff, max_regions)]
    stack = np.stack([np.asarray(im, np.int16) for im in images])
    # how alike two images are away from the ball: the median difference over a coarse grid
    coarse = stack[:, ::8, ::8].reshape(len(images), -1).astype(np.float32)
    out = []
    for i in range(len(images)):
        others = [k for k in range(len(images)) if k != i]
        if len(others) > 3:
            # the others most like this image (the beam at the same angle): where the beam is
            # tilted in some, the median of all is partly the beam's, and the ball's change there
            # merges with the beam's into a blob that is not round (POV steel_rods with two
            # end-stop images: its first teach-in ball lost its hint, and its shadow's won)
            gap = np.abs(coarse[others] - coarse[i])
            dist = np.median(gap, axis=1) + gap.mean(axis=1)
            keep = max(2, (len(others) + 1) // 2)
            others = [others[j] for j in np.argsort(dist, kind="stable")[:keep]]
        others = np.median(stack[others], axis=0)
        d = np.abs(stack[i] - others)
        if d.ndim == 3:
            d = d.max(axis=2)
        mask = (cv2.GaussianBlur(d.astype(np.float32), (5, 5), 0) > min_diff).astype(np.uint8) * 255
        H, W = mask.shape
        blobs = [b for b in find_blobs(mask, 12.0, math.pi * (0.2 * min(H, W)) ** 2) if b.circularity > 0.4]
        blobs.sort(key=lambda b: -b.circularity * min(1.0, b.area_px / 200.0))
        out.append([(b.x_px, b.y_px, b.radius_px) for b in blobs[:max_regions]])
    return out


def _candidates(image: np.ndarray, s: DetectionSettings, hints, beam_segment, params: DetectorParams
                ) -> list[Detection]:
    """The image's candidates: the whole image's, and those of a window around each place where
    it changed (``hints``: (x, y, radius) each; a ball of low contrast, or among many round
    things, stands out there: the threshold adapts to the window, and the window's radius is the
    changed blob's)."""
    out = find_candidates(image, s, radius_px=s.ball_radius_px or None, beam_segment=beam_segment, params=params)
    for x, y, r in hints:
        m = 3.0 * r + 10.0
        local = find_candidates(image, s, radius_px=s.ball_radius_px or r, beam_segment=beam_segment,
                                region=(int(x - m), int(y - m), int(x + m) + 1, int(y + m) + 1), params=params)
        # and the edge fit straight at the changed blob: it needs no blob of its own, so a ball
        # whose shading crosses the wall's level, or that touches a rod as dark as itself, is found
        fit_image = FitImage(image, s)
        at = refine_at(fit_image, x, y, s.ball_radius_px or r, max_shift_px=max(3.0, r), params=params)
        if at is None and not s.ball_radius_px:
            # the blob's radius as a looser prior (HINT_RADIUS_SIGMA: a large ball)
            at = refine_at(fit_image, x, y, r, max_shift_px=max(3.0, r), params=params,
                           radius_prior_sigma=HINT_RADIUS_SIGMA)
        for d in local + ([at] if at is not None else []):
            if not any(math.hypot(d.x_px - c.x_px, d.y_px - c.y_px) < 0.5 * d.radius_px for c in out):
                out.append(d)
    return out


def refit(images: list[np.ndarray], s: DetectionSettings, chosen: list, radius_at, params: DetectorParams
          = DetectorParams()) -> list:
    """The balls fitted again as the run-time sensor will fit them: in a window around each, with
    the radius the rig expects there as the prior (``radius_at(x, y)``; the first fits knew no
    radius, and on a ball whose bottom the beam hides the free radius is short of the outline's,
    which biases the centre by tenths of a pixel). A refit that moves by half a radius or more
    is not the same ball: the first fit stays."""
    out = []
    for im, d in zip(images, chosen):
        if d is None:
            out.append(None)
            continue
        r = float(radius_at(d.x_px, d.y_px))
        img = im if s.ball_colour_bgr is not None else to_grey(im)
        m = 3.0 * r + 10.0
        again = find_ball(img, s, radius_px=r, region=(int(d.x_px - m), int(d.y_px - m), int(d.x_px + m) + 1,
                                                      int(d.y_px + m) + 1), radius_at=radius_at, params=params)
        close = again.status is Status.OK and math.hypot(again.x_px - d.x_px, again.y_px - d.y_px) < 0.5 * r
        out.append(again if close else d)
    return out


def find_near(image: np.ndarray, settings: DetectionSettings, x_px: float, y_px: float, radius_px: float,
              params: DetectorParams = DetectorParams()) -> Detection | None:
    """The ball near where it is expected: the best candidate within two radii (the local window's
    candidates and the edge fit straight there), or None."""
    img = image if settings.ball_colour_bgr is not None else to_grey(image)
    cands = _candidates(img, settings, [(x_px, y_px, radius_px)], None, params)
    near = [d for d in cands if math.hypot(d.x_px - x_px, d.y_px - y_px) < 2.0 * radius_px
            and abs(d.radius_px / radius_px - 1.0) <= RADIUS_AGREEMENT]
    return max(near, key=lambda d: d.score) if near else None


def _static(cands: list[list[Detection]], i: int, d: Detection) -> bool:
    """Whether candidate ``d`` of image ``i`` sits where most other images have one too."""
    others = [k for k in range(len(cands)) if k != i]
    if len(others) < 2:
        return False
    hits = sum(any(math.hypot(c.x_px - d.x_px, c.y_px - d.y_px) < STATIC_RADII * d.radius_px for c in cands[k])
               for k in others)
    return hits > 0.5 * len(others)


def _choose(cands: list[list[Detection]], hints) -> tuple[list[Detection | None], float]:
    """Per image the candidate that is not a fixture and agrees in size with the others; the
    summed quality of the choices."""
    live = [[d for d in cs if not _static(cands, i, d)] for i, cs in enumerate(cands)]
    for i, hs in enumerate(hints):   # near where the image changed: preferred
        def near(d, hs=hs) -> bool:
            return any(math.hypot(d.x_px - h[0], d.y_px - h[1]) < max(h[2], d.radius_px) for h in hs)
        live[i] = sorted(live[i], key=lambda d: -(d.score * (1.5 if near(d) else 1.0)))
    tops = [cs[0].radius_px for cs in live if cs]
    if not tops:
        return [None] * len(cands), 0.0
    r_med = float(np.median(tops))
    chosen = []
    for cs in live:
        ok = [d for d in cs if abs(d.radius_px / r_med - 1.0) <= RADIUS_AGREEMENT]
        chosen.append(ok[0] if ok else None)
    return chosen, float(sum(d.score for d in chosen if d is not None))


def find_teach_in_balls(images: Sequence[tuple[str, np.ndarray]], settings: DetectionSettings = DetectionSettings(),
                        *, polarity: str = "auto", colour="auto", beam_segment: np.ndarray | None = None,
                        consistent=None, params: DetectorParams = DetectorParams()) -> TeachInBalls:
    """Find the ball in every teach-in image and learn its appearance (module docstring).

    Parameters
    ----------
    images : sequence of (name, image)
        Grey or BGR images of the same camera, the ball in a different place in each.
    settings : DetectionSettings
        Expected radius (0: unknown) and the other detection settings to keep.
    polarity : {"auto", "bright", "dark"}
    colour : "auto", None or (B, G, R)
        "auto": learn it on colour images when it separates the ball from its surroundings
        better than grey does; None: grey only; a colour: use it (as a hint, re-read).
    beam_segment : (2, 2) array, optional
        The beam's ends in the image (``--left``/``--right``), to search near.
    consistent : callable, optional
        ``consistent(detections) -> int``: how many of one appearance's detections (None where
        not found) agree with the rig's geometry (the caller's: on one level line, positions in
        order). The appearance with the most consistent detections wins; without it, the most
        found.

    Raises
    ------
    CalibrationError
        An image without the ball, naming it.
    """
    names = [n for n, _ in images]
    imgs = [im for _, im in images]
    hints = moving_regions(imgs)
    trials: list[tuple[str, DetectionSettings]] = []
    for pol in (("bright", "dark") if polarity == "auto" else (polarity,)):
        trials.append((f"grey, ball {pol}er than its surroundings", replace(settings, polarity=pol, ball_colour_bgr=None)))
    colour_images = all(is_colour(im) for im in imgs)
    if colour_images and colour is not None:
        seed = colour if colour != "auto" else _seed_colour(imgs, hints)
        if seed is not None:
            trials.append(("colour", replace(settings, ball_colour_bgr=tuple(float(v) for v in seed),
                                             polarity=settings.polarity if polarity == "auto" else polarity)))
    results = []
    for what, s in trials:
        frames = imgs if s.ball_colour_bgr is not None else [to_grey(im) for im in imgs]
        cands = [_candidates(im, s, h, beam_segment, params) for im, h in zip(frames, hints)]
        chosen, total = _choose(cands, hints)
        if s.ball_colour_bgr is not None and any(d is not None for d in chosen):
            # the colour as these images show it, read off the balls found with the seed
            found = [(im, d) for im, d in zip(imgs, chosen) if d is not None]
            col, _ = ball_colour([im for im, _ in found], [(d.x_px, d.y_px) for _, d in found],
                                 [d.radius_px for _, d in found])
            s = replace(s, ball_colour_bgr=tuple(round(v, 1) for v in col))
            cands = [_candidates(im, s, h, beam_segment, params) for im, h in zip(imgs, hints)]
            chosen, total = _choose(cands, hints)
        n = sum(d is not None for d in chosen)
        if consistent is not None and n:
            n = int(consistent(chosen))
        results.append((n, total, what, s, chosen))
    if colour == "auto" and colour_images:
        # colour only where it is needed or clearly better: grey's sharper full-resolution
        # outline wins a tie (within 10 % of the quality, the same images found)
        best_grey = max((r for r in results if r[3].ball_colour_bgr is None), key=lambda r: (r[0], r[1]))
        col = [r for r in results if r[3].ball_colour_bgr is not None]
        if col and (col[0][0] > best_grey[0] or (col[0][0] == best_grey[0] and col[0][1] > 1.1 * best_grey[1])):
            best = col[0]
        else:
            best = best_grey
    else:
        best = max(results, key=lambda r: (r[0], r[1]))
    for other in results:
        # a highlight on the ball, or its pupil-like dark core, moves with the ball too and is
        # as consistent: when another appearance finds a disc around it in nearly as many
        # images, that disc is the ball
        if other is not best and other[0] >= best[0] - 1 and _encloses(other[4], best[4]):
            best = other
    n, total, what, s, chosen = best
    if polarity == "auto" and any(d is not None for d in chosen):
        # the edge fit sees the ball whatever its polarity: the polarity the run-time blob
        # search needs is the sign of the balls' own contrast in grey
        c = float(np.median([grey_contrast(to_grey(im), d) for im, d in zip(imgs, chosen) if d is not None]))
        pol = "bright" if c > 0 else "dark"
        if pol != s.polarity:
            s = replace(s, polarity=pol)
            what = what.replace(f"ball {'dark' if pol == 'bright' else 'bright'}er", f"ball {pol}er")
    notes = [f"ball appearance: {what} (found in {n} of {len(imgs)} teach-in images; "
             + "; ".join(f"{w}: {k}" for k, _, w, _, _ in results if w != what) + " with the others)"]
    if s.ball_colour_bgr is not None:
        notes.append(f"ball colour as this camera shows it: B, G, R = {', '.join(f'{v:.0f}' for v in s.ball_colour_bgr)}")
    if n < min(2, len(imgs)):
        missing = [name for name, d in zip(names, chosen) if d is None]
        raise CalibrationError(f"teach-in image {missing[0]}: ball not found (tried {', '.join(w for w, _ in trials)}; "
                               "is the ball in view, and in a different place in each image?)")
    radii = [d.radius_px for d in chosen if d is not None]
    notes.append(f"ball radius in the teach-in images: {min(radii):.1f}-{max(radii):.1f} px")
    return TeachInBalls(tuple(chosen), s, tuple(notes))


def _encloses(big: Sequence, small: Sequence) -> bool:
    """Whether the detections ``big`` hold ``small``'s in most images where both have one: the
    small centre inside the big disc, its radius under 0.6 of the big one."""
    pairs = [(b, m) for b, m in zip(big, small) if b is not None and m is not None]
    if not pairs:
        return False
    inside = sum(math.hypot(b.x_px - m.x_px, b.y_px - m.y_px) < b.radius_px and m.radius_px < 0.6 * b.radius_px
                 for b, m in pairs)
    return inside >= 0.7 * len(pairs)


def _seed_colour(images: list[np.ndarray], hints) -> tuple[float, float, float] | None:
    """The median colour where the images changed (the ball), or None when its chroma does not
    stand out of its surroundings (then grey serves)."""
    best = (None, -math.inf)
    for k in range(max((len(hs) for hs in hints), default=0)):
        # the k-th changed region of each image (the roundest may be the ball's shadow): the
        # one whose colour stands out most is the ball's
        found = [(im, hs[k]) for im, hs in zip(images, hints) if len(hs) > k]
        col, sep = ball_colour([im for im, _ in found], [(h[0], h[1]) for _, h in found], [h[2] for _, h in found])
        if sep > best[1]:
            best = (col, sep)
    return best[0] if best[1] >= 12.0 else None
