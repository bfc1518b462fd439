"""What the ball looks like: the single-channel images the detector and the sub-pixel fit work on.

Two images serve two purposes:

* the **detection image** (:func:`detection_image`): ball bright, everything else dark, for
  finding candidates. For a grey rig it is the grey frame, inverted for a dark ball
  (``polarity``). For a rig with a ball colour (``DetectionSettings.ball_colour_bgr``) it is a
  per-pixel ball likelihood from the colour's chroma (CIE Lab ``a*, b*``: the hue and saturation
  of the ball), brought to the colour's lightness first so that the ball's shading, dark limb
  and lamp level change it little (:func:`chroma_likelihood`): ``255 exp(-d^2 / 2 s^2)``, ``d``
  the chroma distance to the ball's colour and ``s`` the colour tolerance. A specular
  highlight (white: no chroma) is a hole in it, which the blob stage fills.
* the **fit image** (:class:`FitImage`): where the ball's outline is sharpest, for the edge model
  of :mod:`vision.subpixel`. For a colour rig the fit runs on the linear combination of the
  pixel's CIE Lab ``L*, a*, b*`` (floating point) that best separates the ball from its
  surroundings near the candidate (Fisher's discriminant between the pixels inside ``0.6 r``
  and the ring ``1.4 r .. 2.2 r``): lightness where the ball is darker or brighter than the
  wall, chroma where it is not (an orange ball on a beige wall; a green ball before green
  stripes takes both). Lab rather than B, G, R: a ball's shading (its dark limb, away from the
  lamp) scales all three channels, which a combination of B, G, R follows and the chroma does
  not, so an outline fitted on B, G, R is pulled towards the lit side; L* (a cube root)
  compresses that shading too. Measured (``bench_pov.py``, the "true rig" column, the
  detector's own share): orange_rods_colour 0.53 -> 0.43 mm, green_clutter_colour 0.83 ->
  0.55 mm, red_large 0.23 -> 0.15 mm; the real frames (``bench_real_frames.py``) 61 -> 65 of
  79 found. Chroma alone (``a*, b*``) is better still on the POV orange ball (0.26 mm) but loses
  the green ball before green stripes and the webcam's frames (their chroma is coarse and
  noisy: 49 of 79).

Learning a colour from images (:func:`ball_colour`) is for calibration: the median colour
inside the ball where it is known.

Not for: finding the ball (``vision.detector``).
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from calibration.rig import DetectionSettings
from vision.threshold import ball_up

#: the ring of background pixels around a candidate, in radii (inside: up to ``_INNER``)
_INNER, _RING_LO, _RING_HI = 0.6, 1.4, 2.2

#: a floor under the chroma's (a*, b*) variance in the fit's Fisher weights, Lab units^2 (a
#: sigma of 4): a camera's chroma is coarser than its lightness (rebuilt from the Bayer mosaic's
#: neighbours, halved again by 4:2:0 JPEG and video), so a chroma edge is wider and shifted
#: where lightness is not, which the variance inside the flat disc and ring does not show; the
#: floor leans the fit towards L* where the ball's lightness differs too, and leaves it on the
#: chroma where only the chroma does (an orange ball on a beige wall). Measured: the real
#: frames (``bench_real_frames.py``) 65 -> 69 of 79 found, median 1.26 -> 1.03 px (other floors,
#: set by hand in a scratch run of the same frames: 4: 67, 10-25: 69, 36-50: 67, 100: 63); the
#: POV colour rigs' detector share ("true rig",
#: ``bench_pov.py``) orange_rods_colour 0.471 -> 0.448 mm, green_clutter_colour 0.376 -> 0.354,
#: red_large 0.149 -> 0.117
CHROMA_FLOOR = 16.0

#: the largest factor by which :func:`chroma_likelihood` brings a pixel's chroma to the ball
#: colour's lightness (and 1 / it the smallest): 1.5 in ``L* + 16`` spans about 3.4x in linear
#: light either way (a sphere's shaded limb, an exposure or lamp that differs from the teach-in
#: images'); beyond it the chroma of dark pixels is mostly noise. Measured against none
#: (``bench_real_frames.py``, ``bench_pov.py``): real frames 69 -> 72 of 79 (blurred 13 -> 15 of
#: 19), median 1.03 -> 1.09 px; the POV colour rigs' detector share ("true rig")
#: green_clutter_colour 0.365 -> 0.242 mm, red_large 0.118 -> 0.105, orange_rods_colour
#: 0.441 -> 0.438; calibrated with the board: orange_rods_colour 0.307 -> 0.297 mm, red_large
#: 0.176 -> 0.154, green_clutter_colour 13 -> 15 of 16 found, 0.82 -> 1.11 mm (the two balls
#: more it finds are the hard ones). Other caps, set by hand in a scratch run of the same
#: frames: 1.25: 70 of 79; 2: 71, two stills' balls confused
CHROMA_LIGHTNESS_CAP = 1.5


def to_grey(image: np.ndarray) -> np.ndarray:
    """(H, W) uint8 grey of an 8-bit grey, BGR or BGRA image (ITU-R BT.601 luma)."""
    if image.ndim == 3:
        if image.shape[2] == 1:
            return image[..., 0]
        return cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    return image


def is_colour(image: np.ndarray) -> bool:
    """True for a 3- or 4-channel image."""
    return image.ndim == 3 and image.shape[2] in (3, 4)


def _bgr(image: np.ndarray) -> np.ndarray:
    return image[..., :3] if image.shape[2] == 4 else image


def uses_colour(image: np.ndarray, settings: DetectionSettings) -> bool:
    """Whether this image is measured through the rig's colour model."""
    return settings.ball_colour_bgr is not None and is_colour(image)


def chroma_likelihood(image_bgr: np.ndarray, colour_bgr, tolerance: float) -> np.ndarray:
    """Per-pixel ball likelihood from the chroma distance to ``colour_bgr``, (H, W) uint8 0..255.

    The pixel's chroma is first brought to the reference colour's lightness: ``(a*, b*)`` times
    ``(L*_ref + 16) / (L* + 16)``, the factor held within ``1 / CHROMA_LIGHTNESS_CAP ..
    CHROMA_LIGHTNESS_CAP``. A surface lit more or less brightly (the ball's shaded limb, a
    camera's exposure that differs from the reference image's, a dimmer lamp) scales its
    ``a*, b*`` with ``L* + 16`` (both are cube roots of the linear light), so its chroma at the
    reference lightness is what the reference saw; the cap keeps the noisy chroma of dark pixels
    from being amplified into a colour.

    Parameters
    ----------
    image_bgr : (H, W, 3) uint8 array
    colour_bgr : 3 numbers
        The ball's colour as this camera sees it (B, G, R, 0..255).
    tolerance : float
        Chroma distance (CIE Lab ``a*, b*`` units of OpenCV's 8-bit Lab, where the full range is
        256) at which the likelihood falls to ``exp(-1/2)``.
    """
    lab = cv2.cvtColor(_bgr(image_bgr), cv2.COLOR_BGR2LAB)
    ref = cv2.cvtColor(np.uint8([[np.clip(np.rint(colour_bgr), 0, 255)]]), cv2.COLOR_BGR2LAB)[0, 0]
    # 8-bit L is 255 / 100 of L*: (L*_ref + 16) / (L* + 16) = (L_ref + 40.8) / (L + 40.8)
    off = 16.0 * 255.0 / 100.0
    f = cv2.divide(float(ref[0]) + off, cv2.add(lab[..., 0], off, dtype=cv2.CV_32F))
    cap = CHROMA_LIGHTNESS_CAP
    f = cv2.min(cv2.max(f, 1.0 / cap), cap)
    a = cv2.subtract(cv2.multiply(cv2.subtract(lab[..., 1], 128, dtype=cv2.CV_32F), f), float(ref[1]) - 128.0)
    b = cv2.subtract(cv2.multiply(cv2.subtract(lab[..., 2], 128, dtype=cv2.CV_32F), f), float(ref[2]) - 128.0)
    d2 = cv2.add(cv2.multiply(a, a), cv2.multiply(b, b))
    like = cv2.exp(d2 * np.float32(-0.5 / (tolerance * tolerance)))
    return cv2.convertScaleAbs(like, alpha=255.0)


def detection_image(image: np.ndarray, settings: DetectionSettings) -> np.ndarray:
    """The image candidates are searched in: (H, W) uint8, the ball bright (module docstring)."""
    if uses_colour(image, settings):
        return chroma_likelihood(image, settings.ball_colour_bgr, settings.colour_tolerance)
    return ball_up(to_grey(image), settings.polarity)


def detection_image_near(image: np.ndarray, settings: DetectionSettings, box: tuple[int, int, int, int],
                         margin_px: float) -> np.ndarray:
    """:func:`detection_image` where a search in ``box`` (x0, y0, x1, y1) can look: computed
    inside the box grown by ``margin_px`` only, 0 (not the ball) elsewhere, for a colour rig
    (its likelihood, Lab per pixel, costs in proportion to the pixels: a search window is a
    small part of a phone's photo, ``benchmarks/bench_large_images.py``); a grey rig's, as cheap
    either way, whole."""
    if not uses_colour(image, settings):
        return detection_image(image, settings)
    H, W = image.shape[:2]
    m = int(math.ceil(margin_px))
    x0, y0 = max(0, int(box[0]) - m), max(0, int(box[1]) - m)
    x1, y1 = min(W, int(box[2]) + m), min(H, int(box[3]) + m)
    if x1 <= x0 or y1 <= y0 or (x1 - x0) * (y1 - y0) >= 0.8 * H * W:
        return detection_image(image, settings)
    out = np.zeros((H, W), np.uint8)
    out[y0:y1, x0:x1] = chroma_likelihood(image[y0:y1, x0:x1], settings.ball_colour_bgr, settings.colour_tolerance)
    return out


def _disc_masks(shape: tuple[int, int], x: float, y: float, r: float, box: tuple[int, int, int, int]):
    x0, y0, x1, y1 = box
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d2 = (xx - x) ** 2 + (yy - y) ** 2
    return d2 < (_INNER * r) ** 2, (d2 > (_RING_LO * r) ** 2) & (d2 < (_RING_HI * r) ** 2)


def disc_ring_medians(image: np.ndarray, x: float, y: float, r: float, inside_radii: float,
                      ring_radii: tuple[float, float]) -> tuple[float, float] | None:
    """Medians of a single-channel image inside ``inside_radii * r`` of (x, y) and in the ring
    ``ring_radii`` (in radii, both ends included), over the parts inside the image; the ring's
    is NaN when none of it is; None when the disc has no pixel in the image.

    Shared by the detector's colour gate and the chessboard check (:mod:`vision.checker`)."""
    H, W = image.shape[:2]
    m = ring_radii[1] * r + 1
    x0, x1 = max(0, int(x - m)), min(W, int(math.ceil(x + m)) + 1)
    y0, y1 = max(0, int(y - m)), min(H, int(math.ceil(y + m)) + 1)
    if x1 <= x0 or y1 <= y0:
        return None
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d2 = (xx - x) ** 2 + (yy - y) ** 2
    crop = image[y0:y1, x0:x1]
    inside = crop[d2 <= (inside_radii * r) ** 2]
    ring = crop[(d2 >= (ring_radii[0] * r) ** 2) & (d2 <= (ring_radii[1] * r) ** 2)]
    if inside.size == 0:
        return None
    return float(np.median(inside)), (float(np.median(ring)) if ring.size else math.nan)


def _lab(crop_bgr: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32 CIE Lab ``L*`` (0..100), ``a*, b*`` (about -128..127) of a BGR crop:
    floating-point Lab, no 8-bit quantisation of the chroma."""
    return cv2.cvtColor(crop_bgr.astype(np.float32) * np.float32(1.0 / 255.0), cv2.COLOR_BGR2LAB)


def fisher_weights(features: np.ndarray, x: float, y: float, r: float) -> np.ndarray | None:
    """Weights ``w`` (k,) with ``features @ w`` separating the disc at (x, y, r) best from its ring
    (Fisher's criterion), scaled to a unit step (ball minus ring = 1); None when the region is
    too small or the disc and the ring do not differ.

    Parameters
    ----------
    features : (h, w, k) array
        Per-pixel features of a region; (x, y) in its pixel coordinates. With k = 3 they are
        taken to be CIE Lab ``L*, a*, b*`` (:func:`_lab`): the chroma's variance gets
        :data:`CHROMA_FLOOR`.
    """
    H, W = features.shape[:2]
    m = _RING_HI * r + 1
    box = (max(0, int(x - m)), max(0, int(y - m)), min(W, int(math.ceil(x + m)) + 1),
           min(H, int(math.ceil(y + m)) + 1))
    if box[2] - box[0] < 4 or box[3] - box[1] < 4:
        return None
    crop = features[box[1]:box[3], box[0]:box[2]].astype(np.float64)
    inside, ring = _disc_masks(features.shape[:2], x, y, r, box)
    a, b = crop[inside], crop[ring]
    if len(a) < 6 or len(b) < 6:
        return None
    k = crop.shape[2]
    # pooled covariance, plus one unit^2 (a Lab unit) so that a flat feature does not blow up
    Sw = np.cov(a.T).reshape(k, k) + np.cov(b.T).reshape(k, k) + np.eye(k)
    if k == 3:
        Sw[1, 1] += CHROMA_FLOOR
        Sw[2, 2] += CHROMA_FLOOR
    dm = a.mean(axis=0) - b.mean(axis=0)
    w = np.linalg.solve(Sw, dm)
    step = float(w @ dm)
    if not step > 0:
        return None
    return w / step


class FitImage:
    """The image the sub-pixel fit sees around a candidate (module docstring).

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8 array
        The frame as read.
    settings : DetectionSettings
    up : (H, W) uint8 array, optional
        The grey ball-up image when it is already made (grey rigs).
    """

    def __init__(self, image: np.ndarray, settings: DetectionSettings, up: np.ndarray | None = None):
        self.colour = uses_colour(image, settings)
        self.image = image
        self._up = up if (up is not None and not self.colour) else None
        self._settings = settings
        self.weights: np.ndarray | None = None

    def around(self, x: float, y: float, r: float) -> tuple[np.ndarray, int, int]:
        """(image, x0, y0): the fit image of the region around (x, y) with radius ``r``, and the
        region's origin in the frame (pixel (x0, y0) of the frame is (0, 0) of the image).

        For a colour rig the Lab weights are learned at (x, y, r); ``self.weights`` holds
        the ones used (None: the likelihood itself was returned).
        """
        if not self.colour:
            if self._up is None:
                self._up = ball_up(to_grey(self.image), self._settings.polarity)
            return self._up, 0, 0
        H, W = self.image.shape[:2]
        m = 3.0 * r + 8
        x0, y0 = max(0, int(x - m)), max(0, int(y - m))
        x1, y1 = min(W, int(math.ceil(x + m)) + 1), min(H, int(math.ceil(y + m)) + 1)
        crop = _bgr(self.image)[y0:y1, x0:x1]
        feat = _lab(crop)
        w = fisher_weights(feat, x - x0, y - y0, r)
        if w is None:   # no colour contrast to learn from: the likelihood itself
            self.weights = None
            return chroma_likelihood(crop, self._settings.ball_colour_bgr, self._settings.colour_tolerance), x0, y0
        self.weights = w
        # unit step -> 128 grey levels, the ring's level at 64 (room for shading either way)
        p = feat @ (128.0 * w).astype(np.float32)
        ring_level = float(np.median(p[_disc_masks(crop.shape[:2], x - x0, y - y0, r,
                                                   (0, 0, x1 - x0, y1 - y0))[1]]))
        return cv2.convertScaleAbs(p, alpha=1.0, beta=64.0 - ring_level), x0, y0


def ball_colour(images: list[np.ndarray], centres_px: list[tuple[float, float]], radii_px: list[float]
                ) -> tuple[tuple[float, float, float], float]:
    """The ball's colour (median B, G, R inside ``0.6 r`` over the images) and how far its chroma
    stands from the surroundings' (median Lab ``a*, b*`` distance to the ring, OpenCV units).

    Parameters
    ----------
    images : list of (H, W, 3) uint8 arrays
    centres_px, radii_px : where the ball is in each
    """
    inside, dist = [], []
    for img, (x, y), r in zip(images, centres_px, radii_px):
        H, W = img.shape[:2]
        m = _RING_HI * r + 1
        box = (max(0, int(x - m)), max(0, int(y - m)), min(W, int(math.ceil(x + m)) + 1),
               min(H, int(math.ceil(y + m)) + 1))
        crop = _bgr(img)[box[1]:box[3], box[0]:box[2]]
        a, b = _disc_masks(img.shape[:2], x, y, r, box)
        inside.append(crop[a])
        lab = cv2.cvtColor(crop, cv2.COLOR_BGR2LAB).astype(np.float64)
        ca, cb = np.median(lab[a][:, 1:], axis=0), np.median(lab[b][:, 1:], axis=0)
        dist.append(float(np.hypot(*(ca - cb))))
    colour = np.median(np.concatenate(inside), axis=0)
    return (float(colour[0]), float(colour[1]), float(colour[2])), float(np.median(dist))
