"""The full-frame search's fast path (``vision.fast_search``) against the detector's general path:
the same kernels with the same arguments, so every Detection equal, field by field, on rendered
frames that exercise its branches (the whole frame, a band with the beam's lines, a gate around a
prediction, no expected radius, a dark ball, motion streaks, a half-hidden ball, clutter, frames
without a ball); and it is the path these searches take (a fast path never taken would pass the
equality trivially)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import vision.detector as det_mod
from vision.detector import find_ball
from vision.kernels import use_kernels
from vision.sensor import BallSensor
from vision.synthetic.faults import ImageFaults
from vision.synthetic.render import Renderer, SceneState, default_rig
from vision.threshold import ball_up
from vision.types import Frame


def _frames(rig, n, seed=11, speed=1.0, faults=None):
    ren = Renderer(rig, rng=np.random.default_rng(seed))
    out = []
    for i in range(n):
        t = 0.05 * i
        img, _ = ren.render(SceneState(t, 0.49 + 0.4 * math.sin(0.6 * t), 0.15 * math.sin(0.9 * t),
                                       velocity_mps=speed * 0.24 * math.cos(0.6 * t),
                                       beam_rate_radps=0.135 * math.cos(0.9 * t)),
                            faults[i % len(faults)] if faults else None)
        out.append(img)
    return out


def _both(monkeypatch, fn):
    """fn() with the fast path and with the general path only; and how often the fast one ran."""
    taken = []
    fast = det_mod.search_fast

    def counting(*a):
        out = fast(*a)
        taken.append(out is not None)
        return out

    monkeypatch.setattr(det_mod, "search_fast", counting)
    with use_kernels("compiled"):
        a = fn()
    monkeypatch.setattr(det_mod, "search_fast", lambda *a: None)
    with use_kernels("compiled"):
        b = fn()
    monkeypatch.setattr(det_mod, "search_fast", fast)
    return a, b, taken


_FAULTS = [None, ImageFaults(occlusion=0.2), ImageFaults(distractor=(300.0, 200.0, 12.0, 230.0)),
           ImageFaults(no_ball=True), ImageFaults(lamp_level=0.5)]


@pytest.mark.parametrize("case", ["full frame", "no radius", "dark ball", "streaks", "faults"])
def test_the_fast_search_gives_the_general_paths_detections(case, monkeypatch):
    rig = default_rig()
    r = BallSensor(rig).radius_px
    st = rig.detection
    invert = case == "dark ball"
    if invert:
        st = replace(st, polarity="dark")
    frames = _frames(rig, 40, speed=6.0 if case == "streaks" else 1.0,
                     faults=_FAULTS if case == "faults" else None)
    if invert:
        frames = [ball_up(f, "dark") for f in frames]
    if case == "no radius":
        st = replace(st, ball_radius_px=0.0)
        r = None

    def run():
        return [find_ball(f, st, radius_px=r) for f in frames]

    fast, general, taken = _both(monkeypatch, run)
    # (NaN fields compare unequal: the reprs compare them as text)
    for a, b in zip(fast, general):
        assert repr(a) == repr(b)
    assert all(taken) and len(taken) == len(frames)
    found = sum(d.status.value == "ok" for d in fast)
    # (the equality is the test; these say that the frames gave the search something to find:
    # without a radius a 40 px beam segment's blobs compete with the ball)
    assert found >= {"no radius": 0.25, "faults": 0.5, "streaks": 0.5}.get(case, 0.9) * len(frames), found


def test_streak_fits_give_the_same_detections(monkeypatch):
    """A ball at 5 m/s (a 20 px streak in the 4 ms exposure), searched without an expected
    radius: the streak fits (detector._refine_streak, called by both paths) pass and are the
    detections."""
    rig = default_rig()
    ren = Renderer(rig, rng=np.random.default_rng(11))
    frames = [ren.render(SceneState(0.05 * i, 0.49 + 0.3 * math.sin(0.03 * i), 0.05,
                                    velocity_mps=5.0 if i % 2 else -5.0))[0] for i in range(30)]
    st = replace(rig.detection, ball_radius_px=0.0)
    streaks = []
    refine_streak = det_mod._refine_streak

    def counting(*a, **kw):
        q, fit = refine_streak(*a, **kw)
        streaks.append(q is not None)
        return q, fit

    monkeypatch.setattr(det_mod, "_refine_streak", counting)
    fast, general, taken = _both(monkeypatch, lambda: [find_ball(f, st) for f in frames])
    for a, b in zip(fast, general):
        assert repr(a) == repr(b)
    assert all(taken)
    assert sum(streaks) >= 10      # (both paths': 5 or more frames each)


def test_the_sensors_searches_take_it_with_the_same_results(monkeypatch):
    """The sensor lost (band, beam lines, radius and shape tables) and gated around a prediction
    (the tracked frame's fit refused: a fast ball)."""
    rig = default_rig()
    frames = _frames(rig, 40, seed=3, speed=3.0)

    def run():
        s = BallSensor(rig)
        out = []
        for i, f in enumerate(frames):
            if i % 3 == 0:
                s.reset()
            out.append(s.measure(Frame(f, 0.05 * i, i)))
        return out

    fast, general, taken = _both(monkeypatch, run)
    for (da, ma), (db, mb) in zip(fast, general):
        assert repr(da) == repr(db)
        assert repr(ma) == repr(mb)
    assert sum(taken) >= len(frames) // 3 and all(taken)


def test_the_fast_search_steps_aside_for_the_reference_and_colour(monkeypatch):
    rig = default_rig()
    img = _frames(rig, 1)[0]
    calls = []
    fast = det_mod.search_fast
    monkeypatch.setattr(det_mod, "search_fast", lambda *a: calls.append(fast(*a)) or calls[-1])
    with use_kernels("numpy"):
        find_ball(img, rig.detection, radius_px=11.0)
    colour = replace(rig.detection, ball_colour_bgr=(40.0, 200.0, 220.0))
    with use_kernels("compiled"):
        find_ball(np.dstack([img] * 3), colour, radius_px=11.0)
    assert calls == [None, None]
