"""The camera as the simulation's sensor: render the true state, measure it with the vision.

Every frame the plant's true state at the frame's mid-exposure (the loop hands it over, and
delivers the result ``latency_s`` later, ``control_loop.simulate``) is rendered by
:class:`vision.synthetic.render.Renderer`, then measured by :class:`vision.sensor.BallSensor`
exactly as a recorded frame would be, and converted to the controller's coordinate
``x' = position_m - pivot_from_left_m`` (:class:`control_loop.sensors.Observation`). The frame
gives two outputs: the ball's position and the beam angle the vision measured in the same
image, each with its own per-frame sigma. The angle is passed on only when it was measured in
this frame (``Measurement.beam_angle_source == "image"``): a remembered, assumed or
ball-implied angle is not an independent measurement. A frame without a ball gives its angle
alone; a lost frame gives neither. Time per stage (render, detect) is accumulated in
``timings_s`` for the benchmark's split.

The camera's rig and the plant describe one rig: :func:`ballbeam.rig_link.check_rig_matches_plant`
refuses a pair that disagrees.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ballbeam.rig_link import camera_rig_for_plant, check_rig_matches_plant
from calibration.compiled import expect
from calibration.rig import Rig
from control_loop.compiled import PLANT_KERNELS
from control_loop.params import PAPER, PlantParams
from control_loop.sensors import Observation
from control_loop.timing import CAMERA_TIMING, CameraTiming
from vision.kernels import TRACK_KERNELS
from vision.sensor import BallSensor
from vision.synthetic.render import KERNELS as RENDER_KERNELS
from vision.synthetic.render import Renderer, SceneState
from vision.types import ANGLE_FROM_IMAGE, Frame

__all__ = ["CameraSensor"]

#: the sigma claimed for a position without one (never expected from the vision), m
_FALLBACK_SIGMA_M = 1e-3


class CameraSensor:
    """Renderer + BallSensor behind the :class:`control_loop.sensors.Sensor` protocol.

    Parameters
    ----------
    rig : calibration.rig.Rig, optional
        The simulated camera. Default: the renderer's camera looking at the plant's beam
        (:func:`ballbeam.rig_link.camera_rig_for_plant`).
    rng : numpy.random.Generator, optional
        Image noise (the renderer's).
    renderer_kwargs : dict
        Extra arguments for ``Renderer``.
    plant : control_loop.params.PlantParams
        The plant the frames show; the rig's beam geometry must match it.
    timing : control_loop.timing.CameraTiming
        Exposure, readout and processing: ``latency_s`` is what the loop delays the frames
        by. The renderer's exposure is this one's (motion blur over the same interval).
    latency_s : float, optional
        A latency measured otherwise, replacing ``timing.latency_s`` (0: the paper's timing).
    """

    def __init__(self, rig: Rig | None = None, rng: np.random.Generator | None = None,
                 renderer_kwargs: dict | None = None, plant: PlantParams = PAPER,
                 timing: CameraTiming = CAMERA_TIMING, latency_s: float | None = None) -> None:
        self.rig = camera_rig_for_plant(plant) if rig is None else rig
        check_rig_matches_plant(self.rig, plant)
        # the renderer's, the vision's and the loop's kernels: on an install's first run they
        # compile in one pool, both cores busy throughout
        expect(RENDER_KERNELS, TRACK_KERNELS, PLANT_KERNELS)
        kwargs = dict(renderer_kwargs or {})
        if rng is not None:
            kwargs.setdefault("rng", rng)
        self.renderer = Renderer(self.rig, **kwargs)
        if abs(self.renderer.photometry.exposure_s - timing.exposure_s) > 1e-12:
            raise ValueError(f"the renderer exposes {self.renderer.photometry.exposure_s} s, the "
                             f"camera's timing says {timing.exposure_s} s")
        self.sensor = BallSensor(self.rig)
        self.pivot_m = float(self.rig.beam.pivot_from_left_m)
        self.timing = timing
        self.latency_s = float(timing.latency_s if latency_s is None else latency_s)
        if not (math.isfinite(self.latency_s) and self.latency_s >= 0):
            raise ValueError(f"camera latency must be finite and >= 0 s, got {self.latency_s!r}")
        self.timings_s = {"render": 0.0, "detect": 0.0}
        self._index = 0

    def measure(self, t_s: float, state: np.ndarray) -> Observation:
        """Render the scene at the true ``state`` (at mid-exposure ``t_s``) and measure it."""
        x, xd, a, ad = (float(v) for v in state[:4])
        t0 = time.perf_counter()
        image, _ = self.renderer.render(SceneState(t_s, x + self.pivot_m, a, xd, ad))
        t1 = time.perf_counter()
        frame = Frame(image=image, t_s=t_s, index=self._index)
        self._index += 1
        _, meas = self.sensor.measure(frame)
        t2 = time.perf_counter()
        self.timings_s["render"] += t1 - t0
        self.timings_s["detect"] += t2 - t1
        angle, angle_sigma = float("nan"), float("nan")
        if (meas.beam_angle_source == ANGLE_FROM_IMAGE and math.isfinite(meas.beam_angle_rad)
                and math.isfinite(meas.beam_angle_sigma_rad) and meas.beam_angle_sigma_rad > 0):
            angle, angle_sigma = float(meas.beam_angle_rad), float(meas.beam_angle_sigma_rad)
        ok = meas.valid and math.isfinite(meas.position_m)
        sigma = (float(meas.sigma_m) if math.isfinite(meas.sigma_m) and meas.sigma_m > 0
                 else _FALLBACK_SIGMA_M)
        z = float(meas.position_m) - self.pivot_m if ok else float("nan")
        return Observation(z, sigma, ok, angle, angle_sigma)
