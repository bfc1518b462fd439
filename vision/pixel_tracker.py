"""The ball in pixels, frame after frame, without a rig: for footage before any calibration, and
for rigs that are not a beam (a plate).

:class:`PixelTracker` finds the ball in the whole frame, then follows it (a constant-velocity
prediction, a direct sub-pixel fit there, a gated search around it, the whole frame again when
it is lost), and reports a :class:`vision.types.Detection` per frame (pixel centre, radius,
sigma). What it is told is a :class:`calibration.rig.DetectionSettings`: the polarity (or
``auto``: both tried until one finds the ball), the ball's colour as a hint (or none: grey), the
expected radius (or 0: any, then the first good detection's).

A told colour is a hint: a camera's exposure and white balance move a ball's colour, so the
first look uses a wide colour tolerance, the colour is read off the ball found there, and the
search is repeated with that colour and the settings' tolerance; while tracking, the colour
follows the ball's (a running median of good detections' colours).

Not for: positions in metres (``vision.sensor.BallSensor``, which needs a rig).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from calibration.rig import DetectionSettings
from vision.appearance import FitImage, ball_colour, is_colour, to_grey, uses_colour
from vision.checker import is_chessboard_square
from vision.detector import DetectorParams, find_ball, refine_at
from vision.kernels import activate, kernels_for, restore
from vision.types import Detection, Frame, Status

POLARITIES = ("bright", "dark")


@dataclass(frozen=True)
class PixelTrackerParams:
    """Tuning of the pixel-mode tracker (defaults live here).

    Attributes
    ----------
    detector : DetectorParams
        Default: a looser radius tolerance than on a calibrated rig (a told radius is a guess,
        and a wide-angle lens changes the ball's size by a quarter across the frame).
    max_coast_frames : int
        Frames without a detection after which the track is lost (full-frame search).
    gate_px : float
        Gate radius around the prediction; 0 = ``1.5 * radius + 6`` (grows while coasting).
    hint_tolerance : float
        Colour tolerance of the first look with a told colour (Lab a*, b* units).
    min_radius_fraction : float
        Without a told radius, balls smaller than this fraction of the frame's shorter side are
        not searched (JPEG and chroma subsampling leave specks of colour of a few pixels).
    learn_colour : bool
        Without a told colour, on colour frames: once the ball is found in grey, read its colour,
        and when its chroma stands ``min_colour_separation`` or more from its surroundings'
        (an orange ball on a grey wall; not a white ball on a white wall), search by colour
        from then on (``ballbeam track --ball-colour auto``).
    min_colour_separation : float
        Lab a*, b* distance (OpenCV units) between the ball's and the ring's median chroma.
    colour_memory : int
        How many good detections' colours the running colour is the median of.
    kernels : {"compiled", "numpy"}
        The per-frame arithmetic (as ``vision.sensor.SensorParams.kernels``).
    check_chessboard : bool
        A ball found by a search without a track is checked for a chessboard's square
        (:func:`vision.checker.is_chessboard_square`, as the sensor does; every score here, since
        a told radius gives no other gate): OpenCV's own calibration photos (26 real webcam views
        of a chessboard held up in an office, ``tests/data/real_boards/``) had an ``ok`` in 15 of
        26 with no radius told, 13 of them squares; told 15 or 25 px, 18 and 13, 14 and 12 of them
        squares (``benchmarks/bench_real_boards.py``); no labelled ball of the real frames is
        taken for one (``bench_real_frames.py`` as before).
    """

    detector: DetectorParams = DetectorParams(radius_tolerance=0.6, radius_prior_sigma=0.15)
    max_coast_frames: int = 3
    gate_px: float = 0.0
    hint_tolerance: float = 30.0
    colour_memory: int = 15
    min_radius_fraction: float = 0.01
    learn_colour: bool = False
    min_colour_separation: float = 20.0
    kernels: str = "compiled"
    check_chessboard: bool = True


@dataclass
class _State:
    xy: np.ndarray | None = None
    v: np.ndarray = field(default_factory=lambda: np.zeros(2))
    radius: float = math.nan
    coast: int = 0
    contrast: float = 0.0
    edge_sigma: float | None = None
    polarity: str | None = None
    colours: list = field(default_factory=list)


class PixelTracker:
    """Stateful ball finder in pixels: ``measure(frame)`` per frame, in order.

    Parameters
    ----------
    settings : DetectionSettings
        ``polarity`` ("bright", "dark" or "auto"), ``ball_colour_bgr`` (a hint, or None),
        ``ball_radius_px`` (0: unknown), ``min_circularity``.
    params : PixelTrackerParams
    """

    def __init__(self, settings: DetectionSettings = DetectionSettings(polarity="auto"),
                 params: PixelTrackerParams = PixelTrackerParams()):
        if settings.polarity not in POLARITIES + ("auto",):
            raise ValueError(f"polarity: expected bright, dark or auto, got {settings.polarity!r}")
        self.settings = settings
        self.params = params
        self._state = _State()
        self._learned: tuple | None = None   # the colour learned from the first grey detection
        self._kernels = kernels_for(params.kernels)

    def reset(self) -> None:
        """Forget the track (the next frame is searched in full)."""
        self._state = _State()

    @property
    def tracking(self) -> bool:
        return self._state.xy is not None

    def measure(self, frame: Frame) -> Detection:
        """The ball in one frame (``ok`` with the sub-pixel centre, ``no_ball``, ``ambiguous``,
        ``bad_frame``)."""
        token = activate(self._kernels)     # the chosen kernels, for this frame only
        try:
            return self._measure_frame(frame)
        finally:
            restore(token)

    def _measure_frame(self, frame: Frame) -> Detection:
        img = frame.image
        if img is None:
            return Detection(Status.BAD_FRAME, note=frame.error or "no image")
        if img.dtype == np.uint16:
            img = (img >> 8).astype(np.uint8)
        if img.dtype != np.uint8:
            return Detection(Status.BAD_FRAME, note=f"unsupported pixel type {img.dtype}")
        if self._learned is not None and self.settings.ball_colour_bgr is None:
            self.settings = replace(self.settings, ball_colour_bgr=self._learned)
        colour_frame = img
        if not uses_colour(img, self.settings):
            img = to_grey(img)
        self._detector = replace(self.params.detector, min_radius_px=max(
            self.params.detector.min_radius_px, self.params.min_radius_fraction * min(img.shape[:2])))
        st = self._state
        det = None
        if st.xy is not None:
            det = self._follow(img)
        if det is None or det.status is not Status.OK:
            det = self._search(img)
            if det.status is Status.OK and self.params.check_chessboard and is_chessboard_square(
                    to_grey(colour_frame), det.x_px, det.y_px, det.radius_px):
                det = Detection(Status.NO_BALL, note=f"a chessboard's square at ({det.x_px:.1f}, {det.y_px:.1f}) "
                                f"(X-junctions at its corners), not a ball")
        self._update(img, det)
        if (det.status is Status.OK and self.params.learn_colour and self._learned is None
                and self.settings.ball_colour_bgr is None and is_colour(colour_frame)):
            col, sep = ball_colour([colour_frame], [(det.x_px, det.y_px)], [det.radius_px])
            if sep >= self.params.min_colour_separation:
                self._learned = col
        return det

    # --- steps --------------------------------------------------------------------------------
    def _settings(self, polarity: str | None = None, colour=None, tolerance: float | None = None,
                  radius: float | None = None) -> DetectionSettings:
        s, st = self.settings, self._state
        pol = polarity or st.polarity or (s.polarity if s.polarity in POLARITIES else "bright")
        col = colour if colour is not None else (self._colour() if s.ball_colour_bgr is not None else None)
        r = radius if radius is not None else (st.radius if math.isfinite(st.radius) and not s.ball_radius_px
                                                 else s.ball_radius_px)
        return replace(s, polarity=pol, ball_colour_bgr=col, ball_radius_px=float(r),
                       colour_tolerance=tolerance if tolerance is not None else s.colour_tolerance)

    def _colour(self):
        cols = self._state.colours
        if not cols:
            return self.settings.ball_colour_bgr
        return tuple(float(v) for v in np.median(np.asarray(cols), axis=0))

    def _follow(self, img: np.ndarray) -> Detection | None:
        st, P = self._state, self.params
        pred = st.xy + st.v * (1 + st.coast)
        px, py = float(pred[0]), float(pred[1])
        s = self._settings()
        r = st.radius
        if st.coast == 0 and np.hypot(*st.v) < 0.75 * r:
            det = refine_at(FitImage(img, s), px, py, r, edge_sigma_px=st.edge_sigma,
                            min_contrast=0.5 * st.contrast, params=self._detector)
            if det is not None:
                return det
        gate = (P.gate_px or 1.5 * r + 6) * (1 + st.coast)
        return find_ball(img, s, radius_px=r, predicted_xy=(px, py), gate_px=gate, params=self._detector)

    def _search(self, img: np.ndarray) -> Detection:
        s, st, P = self.settings, self._state, self.params
        if uses_colour(img, s) and not st.colours:
            # a told colour is a hint: a wide first look, then the colour the ball has here
            first = find_ball(img, self._settings(tolerance=P.hint_tolerance), params=self._detector)
            if first.status not in (Status.OK, Status.AMBIGUOUS):
                # the wide look can take in a background of a similar hue (a beige wall next
                # to a green ball) and merge it with the ball: the told colour at its own
                # tolerance then
                plain = find_ball(img, self._settings(), params=self._detector)
                if plain.status is not Status.OK:
                    return first
                first = plain
            seen, _ = ball_colour([img], [(first.x_px, first.y_px)], [first.radius_px])
            second = find_ball(img, self._settings(colour=seen), params=self._detector)
            if second.status is not Status.OK:
                return first
            # the colour read inside the ball can miss its darker limb (a smaller circle, off
            # towards the lit side): the fit with the better edge wins
            return first if first.status is Status.OK and first.score > second.score else second
        if st.polarity is None and s.polarity == "auto" and not uses_colour(img, s):
            tries = [find_ball(img, self._settings(polarity=p), params=self._detector) for p in POLARITIES]
            ok = [(d.score, i) for i, d in enumerate(tries) if d.status is Status.OK]
            if ok:
                i = max(ok)[1]
                st.polarity = POLARITIES[i]
                return tries[i]
            return tries[0] if tries[0].status is Status.AMBIGUOUS else tries[1]
        return find_ball(img, self._settings(), params=self._detector)

    def _update(self, img: np.ndarray, det: Detection) -> None:
        st, P = self._state, self.params
        if det.status is Status.OK:
            xy = np.array([det.x_px, det.y_px])
            if st.xy is not None:
                v_new = (xy - st.xy) / (1 + st.coast)
                st.v = 0.5 * st.v + 0.5 * v_new if st.coast == 0 else v_new
            else:
                st.v = np.zeros(2)
            st.xy, st.coast = xy, 0
            st.radius = det.radius_px if not math.isfinite(st.radius) else 0.7 * st.radius + 0.3 * det.radius_px
            st.edge_sigma = det.edge_sigma_px if math.isfinite(det.edge_sigma_px) else None
            if math.isfinite(det.contrast):
                st.contrast = det.contrast
            if uses_colour(img, self.settings):
                col, _ = ball_colour([img], [(det.x_px, det.y_px)], [det.radius_px])
                st.colours = (st.colours + [col])[-P.colour_memory:]
        elif st.xy is not None:
            st.coast += 1
            if st.coast > P.max_coast_frames or det.status is Status.AMBIGUOUS:
                self._state = _State(polarity=st.polarity, colours=st.colours)


__all__ = ["PixelTracker", "PixelTrackerParams", "POLARITIES"]
