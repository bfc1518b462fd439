"""Named frame sequences of the synthetic camera: closed-loop square wave, stress set, calibration.

``iter_scenario(name, n_frames, seed)`` yields ``(image, truth)`` pairs, deterministic given the
seed:

* ``"square"``: the paper's experiment, a 0.1 m square-wave reference tracked by the
  pole-placement loop (``control_loop.simulate`` with an ideal sensor, nonlinear plant with
  friction, Ts = 0.05 s, one frame per sample at the sample instant). When that simulation is
  unavailable, a smooth analytic stand-in: second-order step responses (zeta 0.6, 1.6 rad/s)
  plus a 4 mm limit cycle, beam angle from the linear model ``alpha = x'' / 6.592``.
* ``"step"``: the same loop answering one 0.1 m step of the reference (no return).
* ``"stress"``: random states over the beam; every frame one condition from ``STRESS_CASES``
  (dim/off lamps, flicker, high gain noise, long-exposure blur, occlusion, no ball, a bright
  distractor near the beam, dropped/corrupt frame, JPEG). ``truth.frame_fault`` and the
  ``case`` attribute of the generator's :func:`stress_case` say which.
* ``"calibration"``: calibration targets (``TARGETS``; chessboard 9x6, 25 mm, by default) at varied poses
  through the rig's camera; truth is a :class:`vision.synthetic.targets.TargetTruth`.

Not for: the renderer itself (``render``), or writing files (``writer``).
"""
from __future__ import annotations

import warnings
from dataclasses import replace
from typing import TYPE_CHECKING, Iterator

import numpy as np

from calibration.rig import Rig
from vision.synthetic.faults import Faults
from vision.synthetic.photometry import Photometry
from vision.synthetic.render import Renderer, SceneState, default_rig

if TYPE_CHECKING:  # for the annotations only
    from calibration.patterns import PatternSpec

NAMES = ("square", "step", "stress", "calibration")
FRAME_PERIOD_S = 0.05

STRESS_CASES = ("nominal", "dim", "lamps_off", "flicker", "noisy", "blur", "occluded", "no_ball",
                "distractor", "dropped", "corrupt", "jpeg")


# default target of each kind for the "calibration" scenario (OpenCV pattern-size conventions)
TARGETS = {
    "chessboard": dict(cols=9, rows=6, spacing_m=0.025),
    "charuco": dict(cols=7, rows=5, spacing_m=0.04, marker_m=0.03),
    "circles": dict(cols=7, rows=5, spacing_m=0.03),
    "acircles": dict(cols=4, rows=11, spacing_m=0.02),
}


def iter_scenario(name: str, n_frames: int, seed: int, rig: Rig | None = None,
                  pattern: str = "chessboard") -> Iterator[tuple]:
    """Frames of a named scenario.

    Parameters
    ----------
    name : str
        One of ``NAMES``.
    n_frames : int
    seed : int
        Seeds a ``numpy.random.Generator``: same seed, same frames.
    rig : Rig, optional
        Default :func:`default_rig`.
    pattern : str
        "calibration" only: one of ``TARGETS`` (chessboard 9x6 25 mm, charuco 7x5 40/30 mm,
        circles 7x5 30 mm, acircles 4x11 20 mm).

    Yields
    ------
    image : (H, W) uint8 array
    truth : GroundTruth (``TargetTruth`` for "calibration")
    """
    if name not in NAMES:
        raise ValueError(f"unknown scenario {name!r}; expected one of {', '.join(NAMES)}")
    rig = rig if rig is not None else default_rig()
    rng = np.random.default_rng(seed)
    if name in ("square", "step"):
        yield from _square(rig, n_frames, rng, period_s=20.0 if name == "square" else 1e9)
    elif name == "stress":
        yield from _stress(rig, n_frames, rng)
    else:
        from calibration.patterns import PatternSpec

        if pattern not in TARGETS:
            raise ValueError(f"unknown pattern {pattern!r}; expected one of {', '.join(TARGETS)}")
        yield from _calibration(rig, n_frames, rng, PatternSpec(pattern, **TARGETS[pattern]))


# --- square wave ------------------------------------------------------------------------------
def square_states(n_frames: int, rng: np.random.Generator, pivot_m: float, period_s: float = 20.0
                  ) -> tuple[np.ndarray, str]:
    """(n, 5) array of t_s, position_m, angle, velocity, rate; and where it came from."""
    duration = max(n_frames, 2) * FRAME_PERIOD_S
    try:
        from control_loop.controllers import build_controller
        from control_loop.scenarios import square_wave
        from control_loop.simulate import IdealSensor, simulate

        log = simulate(build_controller("pole-placement"),
                       square_wave(duration_s=duration + 1e-9, period_s=period_s),
                       IdealSensor(5e-4, rng), rng)
        st = np.asarray(log.state)[:n_frames]
        t = np.asarray(log.t_s)[:n_frames]
        if len(st) == n_frames and np.all(np.isfinite(st)):
            out = np.column_stack([t, st[:, 0] + pivot_m, st[:, 2], st[:, 1], st[:, 3]])
            return out, "control_loop.simulate (pole placement, ideal sensor)"
        why = f"{len(st)} states for {n_frames} frames, or non-finite ones"
    except Exception as exc:  # the closed loop is someone else's module: fall back, say so
        why = f"it failed: {exc!r}"
    warnings.warn(f"square scenario: control_loop.simulate not used ({why}); frames follow the "
                  "analytic stand-in", RuntimeWarning, stacklevel=2)
    return _analytic_square(n_frames, pivot_m, period_s=period_s), "analytic"


def _analytic_square(n_frames: int, pivot_m: float, amplitude_m: float = 0.1,
                     period_s: float = 20.0) -> np.ndarray:
    t = np.arange(n_frames) * FRAME_PERIOD_S
    z, wn = 0.6, 1.6
    wd = wn * np.sqrt(1 - z * z)
    half = period_s / 2

    def step(tau):  # unit step response and its first two derivatives
        tau = np.maximum(tau, 0.0)
        e = np.exp(-z * wn * tau)
        y = 1 - e * (np.cos(wd * tau) + z / np.sqrt(1 - z * z) * np.sin(wd * tau))
        yd = e * wn / np.sqrt(1 - z * z) * np.sin(wd * tau)
        ydd = wn / np.sqrt(1 - z * z) * e * (wd * np.cos(wd * tau) - z * wn * np.sin(wd * tau))
        return y, yd, ydd

    x = np.zeros_like(t)
    xd = np.zeros_like(t)
    xdd = np.zeros_like(t)
    k = 0
    level = 0.0
    while k * half <= t[-1] + half:
        target = amplitude_m if k % 2 == 0 else -amplitude_m
        y, yd, ydd = step(t - k * half)
        on = t >= k * half
        x += on * (target - level) * y
        xd += on * (target - level) * yd
        xdd += on * (target - level) * ydd
        level = target
        k += 1
    w = 2 * np.pi * 0.8
    x += 0.004 * np.sin(w * t)
    xd += 0.004 * w * np.cos(w * t)
    xdd -= 0.004 * w * w * np.sin(w * t)
    a = xdd / 6.592
    ad = np.gradient(a, FRAME_PERIOD_S)
    return np.column_stack([t, x + pivot_m, a, xd, ad])


def _square(rig: Rig, n: int, rng: np.random.Generator, period_s: float = 20.0):
    r = Renderer(rig, Photometry(), rng=rng, silhouette_truth=True)
    states, _ = square_states(n, rng, rig.beam.pivot_from_left_m, period_s)
    for t, p, a, v, w in states:
        yield r.render(SceneState(float(t), float(p), float(a), float(v), float(w)))


# --- stress ---------------------------------------------------------------------------------
def stress_case(k: int, rng: np.random.Generator, truth_xy: tuple[float, float] | None = None) -> tuple[str, Faults]:
    """The condition of stress frame ``k`` (cycled) and its faults, details drawn from ``rng``."""
    case = STRESS_CASES[k % len(STRESS_CASES)]
    if case == "dim":
        return case, Faults(lamp_level=float(rng.uniform(0.25, 0.6)))
    if case == "lamps_off":
        return case, Faults(lamp_level=0.0)
    if case == "flicker":
        return case, Faults(flicker_depth=float(rng.uniform(0.3, 0.9)))
    if case == "occluded":
        return case, Faults(occlusion=float(rng.uniform(0.15, 0.7)),
                            occluder_from=str(rng.choice(["top", "left", "right"])))
    if case == "no_ball":
        return case, Faults(no_ball=True)
    if case == "distractor":
        x, y = truth_xy if truth_xy is not None else (320.0, 200.0)
        dx = float(rng.choice([-1, 1]) * rng.uniform(40, 160))
        return case, Faults(distractor=(x + dx, y + float(rng.uniform(-6, 3)),
                                        float(rng.uniform(5, 12)), float(rng.uniform(0.6, 1.4))))
    if case == "noisy":  # a dark scene pushed by gain (the renderer's photometry is noisy)
        return case, Faults(lamp_level=float(rng.uniform(0.25, 0.4)))
    if case == "dropped":
        return case, Faults(frame="dropped")
    if case == "corrupt":
        return case, Faults(frame="corrupt")
    if case == "jpeg":
        return case, Faults(jpeg_quality=int(rng.integers(15, 60)))
    return case, Faults()


def _stress(rig: Rig, n: int, rng: np.random.Generator):
    base = Photometry()
    normal = Renderer(rig, base, rng=rng, silhouette_truth=True)
    renderers = {
        "normal": normal,
        # a dark scene pushed by gain: fewer electrons, more read noise
        "noisy": normal.with_photometry(replace(base, gain=base.gain * 3.0,
                                                electrons_at_unit=base.electrons_at_unit / 3.0,
                                                read_noise_e=20.0)),
        "blur": normal.with_photometry(replace(base, exposure_s=0.03)),
    }
    L = rig.beam.length_m
    for k in range(n):
        state = SceneState(
            t_s=k * FRAME_PERIOD_S,
            position_m=float(rng.uniform(0.05 * L, 0.95 * L)),
            beam_angle_rad=float(rng.uniform(-0.15, 0.15)),
            velocity_mps=float(rng.normal(0.0, 0.3)),
            beam_rate_radps=float(rng.normal(0.0, 0.4)),
        )
        case = STRESS_CASES[k % len(STRESS_CASES)]
        r = renderers["noisy" if case == "noisy" else "blur" if case == "blur" else "normal"]
        if case == "blur":
            state = replace(state, velocity_mps=float(rng.choice([-1, 1]) * rng.uniform(0.4, 1.0)))
        xy = None
        if case == "distractor":
            from calibration.beam_map import plane_to_image, position_to_plane

            xy = tuple(plane_to_image(rig, position_to_plane(rig, [state.position_m], state.beam_angle_rad))[0])
        _, faults = stress_case(k, rng, xy)
        yield r.render(state, faults)


# --- calibration ----------------------------------------------------------------------------
def calibration_poses(n: int, rng: np.random.Generator, spec: PatternSpec | None
                      ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Varied target poses: 0.45-0.9 m away, tilted up to ~35 deg, spread over the image."""
    from vision.synthetic.targets import pose_facing

    poses = []
    for _ in range(n):
        z = float(rng.uniform(0.45, 0.9))
        centre = [float(rng.uniform(-0.18, 0.18)) * z, float(rng.uniform(-0.12, 0.12)) * z, z]
        poses.append(pose_facing(centre, float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.6)),
                                 float(rng.uniform(-0.3, 0.3)), spec))
    return poses


def _calibration(rig: Rig, n: int, rng: np.random.Generator, spec=None):
    from calibration.patterns import PatternSpec
    from vision.synthetic.targets import render_target, target_truth

    spec = spec if spec is not None else PatternSpec("chessboard", 9, 6, 0.025)
    for k, (rv, tv) in enumerate(calibration_poses(n, rng, spec)):
        img, obj, ip = render_target(rig.camera, spec, rv, tv, rng=rng)
        yield img, target_truth(rig.camera, spec, rv, tv, ip, t_s=k * FRAME_PERIOD_S)
