"""The sensor on rendered frames unlike the default ones: other cameras, poses, ball sizes and
polarity, JPEG, colour, soft and faint edges (vision.synthetic; truth exact).

Each case measures a handful of frames from a cold start (full search, beam angle from the
image) at positions spread over the beam and angles of +/- 0.15 rad, and checks that every
frame where the ball is in view is measured, within a stated tolerance. The tolerances are
about twice what was measured on these 8 frames when the test was written (the comments give
the measured RMS / max), so a regression of the estimator shows while the scatter with the
seed (the same cases over 12 other frames moved the RMS by up to ~2x) does not.
"""
from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from calibration.rig import PlaneMap
from vision.sensor import BallSensor
from vision.synthetic import render
from vision.synthetic.scene import SceneParams, look_at_pose
from vision.synthetic.sequences import iter_sequence
from vision.types import Frame, Status

ANGLES = (-0.15, 0.0, 0.15)


def posed_rig(eye, target=(0.0, -0.05, 0.0), roll_deg=0.0, width=640, height=480, polarity="bright"):
    """The default rig's camera and beam seen from another pose; ball radius from the geometry."""
    r = render.default_rig(width, height)
    rvec, tvec = look_at_pose(eye, target, np.deg2rad(roll_deg))
    return replace(r, plane=PlaneMap.from_pose(r.camera, rvec, tvec, source="test"),
                   detection=replace(r.detection, ball_radius_px=0.0, polarity=polarity))


def measure(rig, n=8, photometry=render.Photometry(), scene=SceneParams(), faults=render.ImageFaults(),
            colour=False, positions=(0.08, 0.92), seed=1, post=None):
    """Errors (m) and statuses of ``n`` cold-start measurements of rendered frames."""
    ren = render.Renderer(rig, photometry, rng=np.random.default_rng(seed), scene=scene)
    rng = np.random.default_rng(seed + 1)
    sensor = BallSensor(rig)
    errs, stats = [], []
    for i in range(n):
        p = float(rng.uniform(*positions))
        img, _gt = ren.render(render.SceneState(0.05 * i, p, ANGLES[i % 3]), faults)
        if post is not None:
            img = post(img, rng)
        if colour:   # a colour camera: the scene a little warmer in red than blue (no channel clips)
            img = np.clip(np.stack([0.8 * img, 1.0 * img, 0.9 * img], axis=-1), 0, 255).astype(np.uint8)
        sensor.reset()
        _, m = sensor.measure(Frame(img, 0.05 * i, i))
        stats.append(m.status)
        errs.append(m.position_m - p)
    return np.array(errs), stats


def _rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


@pytest.mark.parametrize("quality, rms_mm, max_mm", [(60, 0.35, 0.9), (30, 0.6, 1.5)])
def test_jpeg_artefacts(quality, rms_mm, max_mm):
    # measured 0.16 / 0.28 mm at quality 60 and at 30 (0.32 / 0.73 mm over 12 other frames):
    # 8x8 blocking moves the edge by tenths of a pixel; the same frames raw give 0.05 / 0.07 mm
    e, st = measure(render.default_rig(), faults=render.ImageFaults(jpeg_quality=quality))
    assert all(s is Status.OK for s in st)
    assert _rms(e) < rms_mm * 1e-3 and np.abs(e).max() < max_mm * 1e-3


def test_colour_frames_measure_as_grey():
    # BGR frames are converted with OpenCV's luma weights: the same edge, the same errors as the
    # grey frames to the channels' rounding (measured 0.048 and 0.047 mm RMS)
    e_grey, _ = measure(render.default_rig())
    e_col, st = measure(render.default_rig(), colour=True)
    assert all(s is Status.OK for s in st)
    assert _rms(e_col) < 0.15e-3 and abs(_rms(e_col) - _rms(e_grey)) < 0.05e-3


def test_dark_ball_with_dark_polarity():
    # a dark (steel-like) ball, albedo 0.03 with its specular highlight, on a pale wall: the
    # ball-up image is the inverted frame (measured 0.03 / 0.05 mm)
    base = render.default_rig()
    rig = replace(base, detection=replace(base.detection, polarity="dark"))
    scene = SceneParams(ball_albedo=0.03, wall_albedo=0.9)
    e, st = measure(rig, scene=scene)
    assert all(s is Status.OK for s in st)
    assert _rms(e) < 0.15e-3 and np.abs(e).max() < 0.35e-3
    # and without the ball, nothing is reported
    _, st = measure(rig, n=4, scene=scene, faults=render.ImageFaults(no_ball=True))
    assert not any(s is Status.OK for s in st)


@pytest.mark.parametrize("eye, roll, rms_mm", [((0.25, 0.35, 1.0), 4.0, 0.35), ((-0.2, 0.0, 1.5), -3.0, 0.35)])
def test_camera_not_square_to_the_beam(eye, roll, rms_mm):
    # the camera 250 mm right and 350 mm above the beam looking down at ~20 deg, rolled 4 deg
    # (ball 13 px), or left, level and further (ball 10 px): measured 0.11 / 0.23 mm and
    # 0.14 / 0.28 mm (the silhouette's ellipse and the lit side change with the view)
    rig = posed_rig(eye, roll_deg=roll)
    e, st = measure(rig)
    assert all(s is Status.OK for s in st)
    assert _rms(e) < rms_mm * 1e-3 and np.abs(e).max() < 3 * rms_mm * 1e-3


@pytest.mark.parametrize("size, rms_mm", [((1280, 960), 0.1), ((320, 240), 0.6)])
def test_other_ball_sizes_in_pixels(size, rms_mm):
    # the same scene at twice and half the resolution: ball radius 23 px and 5.7 px; measured
    # 0.025 mm and 0.16 mm RMS (0.26 mm over 12 other frames; the edge's information grows with
    # the circumference, and a pixel is 3 mm at 320 px across)
    e, st = measure(render.default_rig(*size))
    assert all(s is Status.OK for s in st)
    assert _rms(e) < rms_mm * 1e-3


def test_close_camera_ball_out_of_view_is_not_measured():
    # 0.75 m away the image covers the middle 0.64 m of the beam: a ball in view is measured
    # (ball 20 px, measured 0.04 mm RMS), one beyond the image's edge is not reported
    rig = posed_rig((0.0, 0.05, 0.75), roll_deg=0.8)
    e, st = measure(rig, positions=(0.25, 0.75))
    assert all(s is Status.OK for s in st) and _rms(e) < 0.15e-3
    _, st = measure(rig, n=3, positions=(0.02, 0.08))
    assert not any(s is Status.OK for s in st)


def test_faint_soft_and_noisy_frames():
    # gain 0.35 with a 1.2 px lens blur (measured 0.25 / 0.59 mm), and a sensor with a tenth of
    # the light (shot noise x3, measured 0.19 / 0.31 mm): no frame missed
    e, st = measure(render.default_rig(), photometry=render.Photometry(gain=0.35, psf_sigma_px=1.2))
    assert all(s is Status.OK for s in st) and _rms(e) < 0.5e-3
    e, st = measure(render.default_rig(), photometry=render.Photometry(electrons_at_unit=600.0, read_noise_e=20.0))
    assert all(s is Status.OK for s in st) and _rms(e) < 0.4e-3


def _blur_noise(img, rng, blur=2.0, noise=6.0):
    f = cv2.GaussianBlur(img.astype(np.float32), (0, 0), blur)
    return np.clip(np.round(f + rng.normal(0.0, noise, f.shape)), 0, 255).astype(np.uint8)


def test_blurred_noisy_low_contrast_frames_are_measured():
    # the benchmark's hardest case: Gaussian blur sigma 2 px, noise 6 grey levels, gain 0.5. The
    # beam's edge is often too weak for its angle, then the ball's height gives the position
    # (vision.measure); the soft shaded edge biases the centre by up to ~0.6 px (1 mm).
    # Measured 0.74 / 1.3 mm (the benchmark's 10 frames: 0.85 / 1.5 mm).
    e, st = measure(render.default_rig(), photometry=render.Photometry(gain=0.5, psf_sigma_px=0.5),
                    post=_blur_noise)
    assert all(s is Status.OK for s in st)
    assert _rms(e) < 1.6e-3 and np.abs(e).max() < 3.5e-3
    # the same treatment of frames without the ball: nothing reported
    _, st = measure(render.default_rig(), n=4, photometry=render.Photometry(gain=0.5),
                    faults=render.ImageFaults(no_ball=True), post=_blur_noise)
    assert not any(s is Status.OK for s in st)


@pytest.mark.parametrize("edge_bias_coeff, z_range", [(0.0, (0.4, 2.5)), (0.8, (0.4, 1.6))])
def test_tracking_through_blurred_noisy_frames_of_a_moving_beam(edge_bias_coeff, z_range):
    # 30 frames of the ball rolling and the beam swinging (+/- 0.2 rad) under the benchmark's
    # hardest degradation: the beam's angle is measured in 4 frames of 30, the ball in all; before
    # the position from the ball's height (vision.measure): 3 ok, 19 no_angle, 8 no_ball.
    # Measured: 30/30 ok, 0.9 mm RMS. Error / sigma RMS 0.9 with the soft-edge bias counted
    # (edge_bias_coeff 0.8: sigma honest to ~10 %); without it (the default, sigma = the random
    # part) the bias shows: measured 1.7.
    from dataclasses import replace as _replace

    from vision.sensor import SensorParams

    rig = render.default_rig()
    ren = render.Renderer(rig, render.Photometry(noise=False, gain=0.5), rng=np.random.default_rng(7))
    rng = np.random.default_rng(2)
    sp = SensorParams()
    sensor = BallSensor(rig, _replace(sp, detector=_replace(sp.detector, edge_bias_coeff=edge_bias_coeff)))
    errs, z = [], []
    for i in range(30):
        t = 0.04 * i
        p, v = 0.49 + 0.35 * np.sin(1.5 * t), 0.35 * 1.5 * np.cos(1.5 * t)
        a, w = 0.2 * np.sin(2.3 * t), 0.2 * 2.3 * np.cos(2.3 * t)
        img, _ = ren.render(render.SceneState(t, float(p), float(a), velocity_mps=float(v), beam_rate_radps=float(w)))
        _, m = sensor.measure(Frame(_blur_noise(img, rng), t, i))
        assert m.status is Status.OK
        errs.append(m.position_m - p)
        z.append((m.position_m - p) / m.sigma_m)
    assert _rms(errs) < 1.5e-3 and z_range[0] < _rms(z) < z_range[1]


def test_heavy_blur_most_frames_and_no_false_ball():
    # blur sigma 3 px (edge ~3.1 px wide, a quarter of the radius) and noise 3: beyond what the
    # sub-pixel fit's edge widths cover (2.4 px); measured 6-7 of 8 frames ok over three seeds,
    # 0.7-1.1 mm RMS, 2.4 mm max. What must not happen: a ball reported in frames without one
    # (the size check's score is looser on soft edges).
    blur3 = lambda im, rng: _blur_noise(im, rng, 3.0, 3.0)   # noqa: E731
    e, st = measure(render.default_rig(), post=blur3)
    ok = np.array([s is Status.OK for s in st])
    assert ok.sum() >= 5 and _rms(e[ok]) < 2e-3 and np.abs(e[ok]).max() < 5e-3
    _, st = measure(render.default_rig(), n=6, faults=render.ImageFaults(no_ball=True), post=blur3)
    assert not any(s is Status.OK for s in st)


def test_a_chessboard_in_view_gives_no_ball_at_an_angle_the_beam_cannot_take():
    # issue 12 item 3: a field of a chessboard fits a circle of the ball's size, and with no beam
    # in view its height was turned into a beam angle of -0.49 rad (3 views, seed 0, frame 2). A
    # position is only given where the implied angle is within the beam's range (0.35 rad,
    # +0.05 for the implied angle's own error); what is left ok must be inside that range.
    rig = render.default_rig()
    n_ok = 0
    for n in (3, 12):                          # (the views depend on how many are asked for)
        s = BallSensor(rig)                    # one sensor through the views, as `track` runs
        for k, (img, _truth) in enumerate(iter_sequence("calibration", n, 0, rig)):
            _, m = s.measure(Frame(img, 0.05 * k, k))
            if m.status is Status.OK:
                n_ok += 1
                assert abs(m.beam_angle_rad) <= s.params.beam.max_angle_rad + 0.05
    assert n_ok <= 2      # (1 of 15 today: a field beside the board's edge, taken for the beam)


def test_the_line_search_reaches_a_ball_past_a_textured_patch_on_the_line():
    """A pattern lying on the ball-centre line (a poster's hexagons, a board) lights a run of
    peaks a radius apart, each stronger than a faint ball's: the search refines at most two of
    them within three radii, so the ball further along is still refined (POV-Ray green_clutter
    with the board, frames 7 and 12: both missed with six refinements spent on the poster)."""
    from calibration.rig import DetectionSettings
    from vision.detector import find_ball_on_line

    H, W, r = 200, 640, 9.0
    img = np.full((H, W), 190, np.uint8)
    y = 100.0
    for k in range(7):                       # a patch of squares 2r wide, 0.4r apart, 16 r long
        x0 = int(400 + 2.4 * r * k)
        img[int(y - r):int(y + r), x0:x0 + int(2 * r)] = 0 if k % 2 == 0 else 255
    yy, xx = np.mgrid[0:H, 0:W]
    ball = np.clip(r + 0.5 - np.hypot(xx - 80.3, yy - y), 0.0, 1.0)     # a disc 40 levels darker
    img = np.rint(img - 40.0 * ball).astype(np.uint8)
    s = DetectionSettings(polarity="dark", ball_radius_px=r)
    det = find_ball_on_line(img, s, np.array([[20.0, y], [620.0, y]]), lambda x, y: r)
    assert det.status is Status.OK
    # (a clean synthetic disc: its fit is good to a few hundredths of a pixel)
    assert abs(det.x_px - 80.3) < 0.2 and abs(det.y_px - y) < 0.2
