"""The ball sensor: frames in, positions from the left end (metres) and volts out.

:class:`BallSensor` is the stateful tracker around :func:`vision.detector.find_ball` and
:func:`vision.beam_angle.measure_beam_angle` that the closed loop and ``ballbeam track`` call
once per frame; the pixels -> metres maps it applies are the pure functions of
:mod:`vision.measure` (with the beam angle, or from the ball's height without one).

Tracking: after a good frame the next search is gated around the predicted position (constant
velocity in pixels); the first try is a direct sub-pixel refinement at the prediction (a few
hundred pixels read), then a gated blob search, then, when the ball is lost, a search of the
whole band around the beam's image. A reflection or a second round object elsewhere in the
band cannot capture the track while the ball is where it is predicted. The common case of a
tracked frame (the angle found near the last one, the ball at the prediction) runs through
:func:`vision.fast_track.track_fast`: the same kernels and gates without the general path's
Python around them, the same results.

Known limits (measured on rendered frames, see ``benchmarks/bench_vision_accuracy.py``): a
ball hidden by more than ~15 % (a finger, a cable) or smeared by motion over more than about
its radius is reported ``no_ball`` rather than measured; under strong blur (sigma 2 px) with
low contrast errors reach ~1 px (the soft edge of a shaded sphere biases the centre), and
at ~3 px of blur one to three frames in ten are missed and a few errors reach ~4 mm. A lit sphere's shading biases
the edge by a few hundredths of a pixel, smoothly along the beam: a teach-in calibration with
the ball at known positions absorbs it, a calibration from the pose alone does not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from calibration.beam_map import beam_fan_px, beam_segment_px
from calibration.rig import Rig
from calibration.silhouette import SilhouetteTable, expected_radius_px
from vision.beam_angle import BeamAngle, BeamAngleParams, measure_beam_angle
from vision.appearance import FitImage, to_grey, uses_colour
from vision.checker import is_chessboard_square
from vision.detector import DetectorParams, find_ball, find_ball_on_line, refine_at
from vision.denoise import along_line_sigma_px, noise_sigma, smoothed, smoothed_along, smoothing_sigma_px
from vision.fast_track import track_fast
from vision.kernels import activate, kernels_for, restore
from vision.measure import measurement_from_detection, measurement_without_angle
from vision.types import ANGLE_FROM_IMAGE, Detection, Frame, Measurement, Status


@dataclass(frozen=True)
class SensorParams:
    """Tuning of the tracker (defaults live here).

    Attributes
    ----------
    detector, beam : DetectorParams, BeamAngleParams
        The sensor's detector refuses a round blob whose disc fit keeps under 0.4 of its rays
        (``DetectorParams.round_min_rays``; the detector's own default, for the teach-in and the
        pixel mode, does not).
    max_coast_frames : int
        Frames without a detection after which the track is lost (full search, no prediction).
    gate_px : float
        Gate radius around the prediction; 0 = ``1.5 * radius + 6`` (grows while coasting).
    sigma_inflation : float
        Factor on the fit's standard deviation. The fit's own figure (from its residuals, which
        include model misfit such as shading) is already ~2x the scatter measured on rendered
        frames at noise 3 (see benchmarks/bench_vision_accuracy.py, column ``sig mm``), so 1.
    overshoot_m : float
        The band searched extends this far beyond the ends (so that ``out_of_range`` is seen).
    max_angle_age_frames : int
        When the beam angle cannot be measured, the last measured one serves for this many
        frames (its sigma growing by ``angle_drift_rad`` a frame); then the position and the
        angle come from the ball's height (:mod:`vision.measure`).
    angle_drift_rad : float
        Assumed drift of the beam angle per frame without a measurement.
    reject_repeated_frames : bool
        A frame identical to the previous one is ``bad_frame`` (a grabber that drops a frame
        delivers the last buffer again; a real sensor's noise never repeats). Turn off for
        noise-free synthetic frames of a still scene.
    max_sigma_without_angle_m : float
        Without any beam angle, a position from the ball's height less certain than this (within
        a few cm of the pivot) is not given: status ``no_angle``.
    wide_colour_factor : float
        On a colour rig, a frame where the ball is not found at the rig's colour tolerance is
        searched again at this many times it (1: not). Measured on the POV rig red_large with
        its frames' tone curve changed after the calibration (gamma 0.6): 0 -> 16 of 16 found at
        the same 0.47 mm, no false ball on its frames without one; the other changes tried
        (half and 1.5x the light, gamma 1.8, noise, blur, JPEG 40, vignetting, a gradient) found
        all 16 before and after.
    denoise_min_noise : float
        A frame whose first look finds no ball, no beam angle or only a weak candidate gets a
        second look on the frame smoothed (:meth:`BallSensor._second_look`) when the frames'
        noise (:func:`vision.denoise.noise_sigma`) is at least this many grey levels (0: never).
        Clean frames estimate 0-1.05 (rendered, webcam JPEG: their median difference is 0 or 1
        level); frames the first look measures are never smoothed.
    noise_every_frames : int
        The noise is estimated on the first frame that needs a second look and again after this
        many such frames (a camera's noise is its gain's; the estimate costs ~0.1 ms).
    noisy_confirm_score : float
        On a noisy frame, a ball found with a score below this stands only if the frame smoothed
        finds it too (see :meth:`BallSensor._second_look`). The POV rig green_clutter at noise 8:
        its pivot block, a dark square the ball's size, fitted as a circle at scores 0.27-0.35 in
        5 of 16 frames (the ball itself 0.76-1.0 on the smoothed frame, 0.35-0.97 on the raw).
    line_confirm_score : float
        With the beam's angle measured, a ball the blob search found with a score below this is
        checked against the search along the ball-centre line, whose answer (scored 0.7 or
        more) wins when it is elsewhere (a radius away or more). The POV rig green_clutter
        through its rendered rig: the pivot's post, where it crosses the beam, fitted at 0.28
        while the ball lay on the line at 0.97.
    checker_below_score : float
        A ball found without a track scoring below this is checked for a chessboard's square
        (:func:`vision.checker.is_chessboard_square`, ~0.55 ms in a scratch timing): POV-Ray's board views under the
        changes of ``bench_robustness.py`` had squares taken at scores 0.31-0.69. Many balls'
        answers score under it too (``bench_vision_speed.py``'s lost path, a cold search every
        frame of our renderer: 1.4 -> 2.0-2.2 ms); a tracked frame is never checked.
    kernels : {"compiled", "numpy"}
        The per-frame arithmetic: the numba kernels (:mod:`vision.kernels`; compiled on the first
        run of an install, ~20 s on a 2-core machine, loaded from numba's cache after that) or the
        numpy reference (the same results to rounding, 3-6x slower).
    """

    detector: DetectorParams = DetectorParams(round_min_rays=0.4)
    beam: BeamAngleParams = BeamAngleParams()
    max_coast_frames: int = 3
    gate_px: float = 0.0
    sigma_inflation: float = 1.0
    overshoot_m: float = 0.05
    max_angle_age_frames: int = 3
    angle_drift_rad: float = 0.01
    reject_repeated_frames: bool = True
    max_sigma_without_angle_m: float = 0.005
    kernels: str = "compiled"
    wide_colour_factor: float = 2.0
    denoise_min_noise: float = 3.0
    noise_every_frames: int = 50
    noisy_confirm_score: float = 0.5
    line_confirm_score: float = 0.5
    checker_below_score: float = 0.8


def _within(det: Detection, segment_px: np.ndarray) -> bool:
    """Whether a detection's centre projects between the ends of an image segment."""
    if det.status is not Status.OK:
        return False
    (xa, ya), (xb, yb) = segment_px
    dx, dy = xb - xa, yb - ya
    t = ((det.x_px - xa) * dx + (det.y_px - ya) * dy) / max(dx * dx + dy * dy, 1e-12)
    return 0.0 <= t <= 1.0


def _same_middle_row(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two images of the same shape have the same middle row (a quick first test for a
    repeated frame: the sensor's noise makes two real frames differ in every row)."""
    r = a.shape[0] // 2
    return a[r].tobytes() == b[r].tobytes()


@dataclass
class _Track:
    xy: np.ndarray | None = None
    v: np.ndarray = field(default_factory=lambda: np.zeros(2))
    radius: float = math.nan
    coast: int = 0
    angle: float | None = None
    angle_sigma: float = math.nan
    edge_offset: float | None = None
    edge_sigma: float | None = None
    contrast: float = 0.0
    last_angle: float | None = None
    angle_age: int = 0


class BallSensor:
    """Stateful ball sensor for one rig: ``measure(frame)`` per frame, in order.

    Parameters
    ----------
    rig : Rig
    params : SensorParams

    Examples
    --------
    >>> sensor = BallSensor(rig)                                    # doctest: +SKIP
    >>> det, meas = sensor.measure(frame)                           # doctest: +SKIP
    >>> meas.position_m, meas.voltage_V, meas.sigma_m, meas.status  # doctest: +SKIP
    """

    def __init__(self, rig: Rig, params: SensorParams = SensorParams()):
        self.rig = rig
        self.params = params
        self.radius_px = float(expected_radius_px(rig))
        self._silhouette = SilhouetteTable(rig, self.radius_px)
        #: expected apparent radius and silhouette conic at an image point (see SilhouetteTable)
        self.radius_at = self._silhouette.radius_at
        self.shape_at = self._silhouette.shape_at
        self.expected_at = self._silhouette.expected_at
        self.expected_terms_at = self._silhouette.expected_terms_at
        self._previous: np.ndarray | None = None
        self._track = _Track()
        self._fan: np.ndarray | None = None
        self._kernels = kernels_for(params.kernels)
        #: the frames' noise as last estimated, grey levels (see SensorParams.denoise_min_noise)
        self.noise_levels = 0.0
        self._noise_age = 0
        #: the detector of the second look on a smoothed frame (see _find_smoothed)
        self._noisy_detector = replace(params.detector, relaxed_circularity=1.0, streak_radius_prior=False)
        (xa, ya), (xb, yb) = beam_segment_px(rig, 0.0, 0.0)
        self._beam_direction = (float(xb - xa), float(yb - ya))

    def reset(self) -> None:
        """Forget the track (the next frame is searched in full), the previous frame and the
        noise estimate."""
        self._track = _Track()
        self._previous = None
        self._noise_age = 0

    @property
    def tracking(self) -> bool:
        """True while the ball's position is predicted from earlier frames."""
        return self._track.xy is not None

    def measure(self, frame: Frame, encoder_angle_rad: float | None = None) -> tuple[Detection, Measurement]:
        """Measure one frame.

        Parameters
        ----------
        frame : Frame
        encoder_angle_rad : float, optional
            The beam angle from an encoder; used when the rig's ``beam_angle_source`` is
            "encoder" (without it, the angle is measured in the image).

        Returns
        -------
        (Detection, Measurement)
        """
        token = activate(self._kernels)     # the chosen kernels, for this frame only
        try:
            return self._measure_frame(frame, encoder_angle_rad)
        finally:
            restore(token)

    def _measure_frame(self, frame: Frame, encoder_angle_rad: float | None) -> tuple[Detection, Measurement]:
        img = frame.image
        t_s = frame.t_s
        if img is None:
            det = Detection(Status.BAD_FRAME, note=frame.error or "no image")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)
        if img.dtype == np.uint16:
            img = (img >> 8).astype(np.uint8)
        cam = self.rig.camera
        if img.shape[:2] != (cam.height_px, cam.width_px):
            det = Detection(Status.WRONG_SIZE, note=f"frame is {img.shape[1]}x{img.shape[0]}, "
                            f"the rig's camera {cam.width_px}x{cam.height_px}")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.WRONG_SIZE)
        if img.dtype != np.uint8:
            det = Detection(Status.BAD_FRAME, note=f"unsupported pixel type {img.dtype}")
            return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)
        # the ball is searched in colour when the rig has a colour model; the beam, in grey
        grey = to_grey(img)
        if not uses_colour(img, self.rig.detection):
            img = grey

        if self.params.reject_repeated_frames:
            prev, self._previous = self._previous, grey
            if prev is not None and prev.shape == grey.shape and _same_middle_row(grey, prev) \
                    and np.array_equal(grey[::8, ::8], prev[::8, ::8]) and np.array_equal(grey, prev):
                det = Detection(Status.BAD_FRAME, note="same image as the previous frame (dropped by the grabber?)")
                return det, Measurement(t_s, math.nan, math.nan, math.nan, Status.BAD_FRAME)
        tr = self._track
        pred = None if tr.xy is None else tr.xy + tr.v * (1 + tr.coast)
        if pred is not None:    # the common case of a tracked frame, or None: the general path
            fast = track_fast(self, img, grey, t_s, encoder_angle_rad, pred)
            if fast is not None:
                return fast
        found, angle, sig_a, angle_source = self._locate(img, grey, encoder_angle_rad, pred)
        if found.status is Status.NO_BALL or not math.isfinite(sig_a) \
                or (found.status is Status.OK and found.score < self.params.noisy_confirm_score):
            found, angle, sig_a, angle_source = self._second_look(img, grey, encoder_angle_rad, pred, found, angle,
                                                                  sig_a, angle_source)
        if math.isfinite(sig_a):
            det, meas = measurement_from_detection(self.rig, found, angle, t_s, sig_a, self.params.sigma_inflation,
                                                   angle_source)
        else:   # no angle at all: the ball's height gives the position and the angle
            det, meas = measurement_without_angle(self.rig, found, t_s, self.params.sigma_inflation,
                                                  self.params.max_sigma_without_angle_m,
                                                  # a centre implying an angle the beam cannot take
                                                  # is not a ball on it (a chessboard's corner)
                                                  max_angle_rad=self.params.beam.max_angle_rad + 0.05,
                                                  plausible_angle_rad=self.params.beam.max_angle_rad)
        self._update(found)
        return det, meas

    # --- steps ------------------------------------------------------------------------------

    def _locate(self, img: np.ndarray, grey: np.ndarray, encoder: float | None, pred
                ) -> tuple[Detection, float, float, str]:
        """The general path's ball and angle: (detection, angle, its sigma, its source)."""
        tr = self._track
        followed = tr.angle is not None          # the angle measured near the last frame's
        angle, sig_a, angle_source = self._angle(grey, encoder, pred)
        found = self._find(img, angle if math.isfinite(sig_a) else None, pred)
        jumped = (found.status is Status.OK and pred is not None
                  and math.hypot(found.x_px - float(pred[0]), found.y_px - float(pred[1])) > 2.0 * self.radius_px)
        if (found.status is Status.NO_BALL or jumped) and followed and angle_source == ANGLE_FROM_IMAGE:
            # no ball on the line of the angle followed from the last frame, or the ball far
            # from where it was: the scene moved more than a frame's worth (dropped frames, a
            # restart), and the edge followed may be another one near the old angle; the angle
            # measured afresh, and if it differs, the ball searched on its line (only then: no
            # cost while tracking)
            fresh = measure_beam_angle(grey, self.rig, None, params=self.params.beam)
            # (on the same edge the two agree to a few mrad)
            if fresh.ok and abs(fresh.angle_rad - angle) > 0.01:
                again = self._find(img, fresh.angle_rad, None)
                if again.status is Status.OK:
                    found, angle, sig_a = again, fresh.angle_rad, fresh.sigma_rad
                    tr.angle, tr.angle_sigma, tr.edge_offset = angle, sig_a, fresh.edge_offset_px
                    tr.last_angle, tr.angle_age = angle, 0
        return found, angle, sig_a, angle_source

    def _second_look(self, img, grey, encoder, pred, found, angle, sig_a, angle_source
                     ) -> tuple[Detection, float, float, str]:
        """A noisy frame's second look (high gain, a dim scene; :mod:`vision.denoise`), when the
        first found no ball, no beam angle or only a weak candidate: the angle on the frame
        smoothed along the beam (its edge keeps its profile across it), the ball on the frame
        itself at that angle, then on the frame smoothed for the ball's size. A weak candidate
        (score below ``noisy_confirm_score``) stands only where the smoothed frame finds the ball
        too; a strong one (at least that score) found there elsewhere replaces it, else no ball.
        A frame without much noise is returned as it was."""
        blur = self._denoise_blur_px(grey)
        if blur <= 0:
            return found, angle, sig_a, angle_source
        angle_note = ""
        if not math.isfinite(sig_a):
            # (along the level beam's image: at 0.2 rad the 3-4 px blur smears the edge across
            # by under a pixel, symmetrically; smoothing again along the angle found did not
            # change the renderer's stress case over 120 frames)
            along = smoothed_along(grey, self._beam_direction, along_line_sigma_px(self.noise_levels))
            a2 = self._angle(along, encoder, pred)
            if math.isfinite(a2[1]):
                angle, sig_a, angle_source = a2
                angle_note = f"beam angle on the frame smoothed along the beam (noise {self.noise_levels:.1f} levels)"
                again = self._find(img, angle, pred)
                if again.status is not Status.NO_BALL:
                    found = again
        if found.status is Status.OK and found.score < self.params.noisy_confirm_score and math.isfinite(sig_a):
            # a weak candidate: stands only where the smoothed frame finds the ball too
            again = self._find_smoothed(img, blur, angle, pred, line_search=True)
            near = again.status is Status.OK and math.hypot(again.x_px - found.x_px,
                                                            again.y_px - found.y_px) <= found.radius_px
            if near:
                pass                                                # confirmed: the sharper fit
            elif again.status is Status.OK and again.score >= self.params.noisy_confirm_score:
                found = replace(again, note=f"found on the frame smoothed by {blur:.1f} px (noise "
                                f"{self.noise_levels:.1f} levels), not at the weak candidate ({found.x_px:.1f}, "
                                f"{found.y_px:.1f})")
            else:
                found = Detection(Status.NO_BALL, note=f"a weak candidate at ({found.x_px:.1f}, {found.y_px:.1f}) "
                                  f"(score {found.score:.2f}) that the frame smoothed by {blur:.1f} px does not "
                                  f"confirm (noise {self.noise_levels:.1f} levels)")
        elif found.status is Status.NO_BALL:
            again = self._find_smoothed(img, blur, angle if math.isfinite(sig_a) else None, pred, line_search=False)
            if again.status is not Status.NO_BALL:
                note = f"found on the frame smoothed by {blur:.1f} px (noise {self.noise_levels:.1f} levels)"
                found = replace(again, note=f"{again.note}; {note}" if again.note else note)
        if angle_note:
            found = replace(found, note=f"{found.note}; {angle_note}" if found.note else angle_note)
        return found, angle, sig_a, angle_source

    def _find_smoothed(self, img: np.ndarray, blur: float, angle: float | None, pred, line_search: bool
                       ) -> Detection:
        """The ball on the frame smoothed by ``blur`` px with the noisy frame's detector: no look
        with the blob gates relaxed (for a partly hidden ball; on noise smoothed into blobs it
        finds outlines that are not there: POV rig yellow_far at noise 8, 2 false balls in 16
        frames with it, none without); ``line_search``: whether the search along the beam's line
        may follow a blob search that found nothing.

        Measured on the POV set's frames with noise 4 and 8 added (``bench_robustness.py``): the
        line search after a weak candidate (to confirm or replace it) finds 10 more balls of 320
        with no more false ones; after a frame without any, 5 more, but 3 more false balls on the
        30 frames without one (smoothing rounds a fixture the ball's size, the steel rig's pivot
        block, into a disc the line search takes), so not there.
        """
        return self._find(smoothed(img, blur), angle, pred, self._noisy_detector, line_search, checker_image=img)

    def _angle(self, img: np.ndarray, encoder: float | None, pred) -> tuple[float, float, str]:
        """This frame's beam angle, its sigma and where it came from (``Measurement.beam_angle_source``);
        sigma NaN when there is none."""
        src = self.rig.detection.beam_angle_source
        tr = self._track
        if src == "level":
            return 0.0, 0.0, "level"
        if src == "encoder" and encoder is not None and math.isfinite(encoder):
            return float(encoder), 0.0, "encoder"
        prior = tr.angle if tr.angle is not None else encoder
        res: BeamAngle = measure_beam_angle(
            img, self.rig, prior, exclude_xy=None if pred is None else (float(pred[0]), float(pred[1])),
            exclude_radius_px=2.0 * self.radius_px + 4, edge_offset_px=tr.edge_offset, params=self.params.beam)
        if not res.ok and prior is not None:
            res = measure_beam_angle(img, self.rig, None, params=self.params.beam)
        beam = self.params.beam
        if not res.ok and beam.faint_min_step < beam.min_step:
            # a faint or defocused edge (BeamAngleParams.faint_min_step)
            res = measure_beam_angle(img, self.rig, None, params=replace(beam, min_step=beam.faint_min_step))
        if res.ok:
            tr.angle, tr.angle_sigma, tr.edge_offset = res.angle_rad, res.sigma_rad, res.edge_offset_px
            tr.last_angle, tr.angle_age = res.angle_rad, 0
            return res.angle_rad, res.sigma_rad, ANGLE_FROM_IMAGE
        tr.angle = None
        tr.edge_offset = None
        if encoder is not None and math.isfinite(encoder):
            return float(encoder), 0.0, "encoder"
        # not measured: a recent angle still serves (the beam moves a few mrad a frame), with
        # a sigma that grows with its age; beyond that the position cannot be trusted
        tr.angle_age += 1
        if tr.last_angle is not None and tr.angle_age <= self.params.max_angle_age_frames:
            return tr.last_angle, self.params.angle_drift_rad * tr.angle_age, "recent"
        return 0.0, math.nan, ""

    def _denoise_blur_px(self, grey: np.ndarray) -> float:
        """The second look's blur for this frame (0: not noisy enough for one); the noise estimated
        as ``SensorParams.noise_every_frames`` says."""
        P = self.params
        if P.denoise_min_noise <= 0:
            return 0.0
        if self._noise_age <= 0:
            self.noise_levels = noise_sigma(grey)
            self._noise_age = P.noise_every_frames
        self._noise_age -= 1
        if self.noise_levels < P.denoise_min_noise:
            return 0.0
        return smoothing_sigma_px(self.noise_levels, self.radius_px)

    def _band(self, angle: float | None) -> np.ndarray:
        """The ball-centre line's image at this angle, or over all angles (None: unknown)."""
        if angle is not None:
            return beam_segment_px(self.rig, angle, self.params.overshoot_m)
        if self._fan is None:
            self._fan = beam_fan_px(self.rig, self.params.beam.max_angle_rad, self.params.overshoot_m,
                                    0.5 * self.rig.detection.search_margin_px)
        return self._fan

    def _find(self, img: np.ndarray, angle: float | None, pred, detector: DetectorParams | None = None,
              line_search: bool = True, checker_image: np.ndarray | None = None) -> Detection:
        """The ball in this frame (``detector``: the sensor's own by default; ``line_search``: the
        search along the beam's line may follow a blob search that found nothing;
        ``checker_image``: the frame the chessboard check samples, ``img`` by default: a smoothed
        frame's caller gives the frame itself, whose corners the smoothing has not rounded)."""
        d = detector or self.params.detector
        det = self._find_with(img, angle, pred, self.rig.detection, d, line_search)
        s = self.rig.detection
        if det.status is Status.NO_BALL and s.ball_colour_bgr is not None and self.params.wide_colour_factor > 1 \
                and uses_colour(img, s):
            # the calibrated colour at its tolerance finds nothing: the light may have changed
            # since the teach-in (another exposure or gamma, a lamp's colour), which moves the
            # ball's chroma; a wider look, as the pixel tracker's told colour is only a hint (the
            # colour gates and the edge fit decide as before)
            wide = replace(s, colour_tolerance=s.colour_tolerance * self.params.wide_colour_factor)
            again = self._find_with(img, angle, pred, wide, d, line_search)
            if again.status is not Status.NO_BALL:
                det = again
        if det.status is Status.OK and pred is None and det.score < self.params.checker_below_score \
                and is_chessboard_square(to_grey(img if checker_image is None else checker_image),
                                         det.x_px, det.y_px, det.radius_px):
            # a search without a track (a track starts from one) whose answer is a calibration
            # board's square (vision.checker): no ball
            return Detection(Status.NO_BALL, note=f"a chessboard's square at ({det.x_px:.1f}, {det.y_px:.1f}) "
                             f"(X-junctions at its corners), not a ball")
        return det

    def _find_with(self, img: np.ndarray, angle: float | None, pred, s, d: DetectorParams, line_search: bool
                   ) -> Detection:
        rig, P = self.rig, self.params
        r = self.radius_px
        margin = s.search_margin_px
        if angle is not None:
            # the beam's angle measured in this frame: the ball's centre lies on the ball-centre
            # line to within the calibration's error, a pixel or two; the rig's margin is for a
            # line whose angle is unknown (the fan of lines)
            margin = min(margin, 2.0 * r + 6.0)
        tr = self._track
        if pred is not None:
            # fast path: refine straight at the prediction
            if tr.coast == 0 and np.hypot(*tr.v) < 0.75 * r:
                px, py = float(pred[0]), float(pred[1])
                det = refine_at(FitImage(img, s), px, py, self.radius_at(px, py), shape_px2=self.shape_at(px, py),
                                edge_sigma_px=tr.edge_sigma, min_contrast=0.5 * tr.contrast, params=d)
                if det is not None:
                    tr.edge_sigma = det.edge_sigma_px
                    return det
            seg = self._band(angle)     # only when the fast path failed
            gate = (P.gate_px or 1.5 * r + 6) * (1 + tr.coast)
            det = find_ball(img, s, radius_px=r, predicted_xy=(float(pred[0]), float(pred[1])),
                            gate_px=gate, beam_segment=seg, beam_margin_px=margin,
                            radius_at=self.radius_at, shape_at=self.shape_at, params=d)
            if det.status is Status.OK:
                return det
        if pred is None:
            seg = self._band(angle)
        m = margin + 2 * r + 2
        x0, y0 = np.floor(seg.reshape(-1, 2).min(axis=0) - m).astype(int)
        x1, y1 = np.ceil(seg.reshape(-1, 2).max(axis=0) + m).astype(int) + 1
        det = find_ball(img, s, radius_px=r, region=(x0, y0, x1, y1), beam_segment=seg,
                        beam_margin_px=margin, radius_at=self.radius_at, shape_at=self.shape_at, params=d)
        weak = det.status is Status.OK and det.score < P.line_confirm_score
        if angle is not None and line_search \
                and (det.status is Status.NO_BALL or weak or not _within(det, beam_segment_px(self.rig, angle))):
            # no blob of the ball, only one beyond the beam's ends (a fixture there) or only a
            # weak one (a square block fitted as a circle): along the ball-centre line at this
            # angle (a ball touching a rod, shaded across the wall's level, or among clutter);
            # the line's answer has a score of at least 0.7: it wins over a weak blob elsewhere
            on_line = find_ball_on_line(img, s, beam_segment_px(self.rig, angle, 0.0), self.radius_at,
                                        shape_at=self.shape_at, params=d)
            if on_line.status is Status.OK and (not weak or math.hypot(on_line.x_px - det.x_px,
                                                                        on_line.y_px - det.y_px) > r):
                return on_line  # (a weak blob the line finds too is the ball: its own fit kept)
        return det

    def _update(self, det: Detection) -> None:
        tr = self._track
        if det.status in (Status.OK, Status.OUT_OF_RANGE):
            xy = np.array([det.x_px, det.y_px])
            if tr.xy is not None:
                v_new = (xy - tr.xy) / (1 + tr.coast)
                tr.v = 0.5 * tr.v + 0.5 * v_new if tr.coast == 0 else v_new
            else:
                tr.v = np.zeros(2)
            tr.xy, tr.radius, tr.coast = xy, det.radius_px, 0
            if math.isfinite(det.contrast):
                tr.contrast = det.contrast
        elif tr.xy is not None:
            tr.coast += 1
            if tr.coast > self.params.max_coast_frames or det.status is Status.AMBIGUOUS:
                self._track = _Track(angle=tr.angle, angle_sigma=tr.angle_sigma, edge_offset=tr.edge_offset,
                                     last_angle=tr.last_angle, angle_age=tr.angle_age)
