"""The camera as the simulation's sensor: render the true state, measure it with the vision.

The one module of ``control_loop`` that imports ``vision``: every frame is rendered by
``vision.synthetic.render.Renderer`` from the plant's true state, then measured by
``vision.sensor.BallSensor`` exactly as a recorded frame would be, and converted to the
controller's coordinate ``x' = position_m - pivot_from_left_m``. Time per stage (render,
detect) is accumulated in ``timings_s`` for the benchmark's split.
"""
from __future__ import annotations

import time

import numpy as np

from control_loop.simulate import SensorReading, encoder_reading

__all__ = ["CameraSensor"]


class CameraSensor:
    """Renderer + BallSensor behind the ``control_loop.simulate.Sensor`` protocol.

    Parameters
    ----------
    rig : calibration.rig.Rig, optional
        Default: the renderer's ``default_rig()`` (VGA, 640 x 480).
    rng : numpy.random.Generator, optional
        Passed to the renderer when it takes one (image noise).
    use_encoder : bool
        Give the vision the encoder's beam angle for its position mapping (otherwise the
        vision measures the angle in the image).
    encoder_sigma_rad : float
        Noise of the beam-angle encoder reading returned beside the position (see
        ``control_loop.simulate.encoder_reading``); used only by two-output estimators.
    renderer_kwargs : dict
        Extra arguments for ``Renderer``.
    """

    def __init__(self, rig=None, rng: np.random.Generator | None = None,
                 use_encoder: bool = False, renderer_kwargs: dict | None = None,
                 encoder_sigma_rad: float = 0.5e-3) -> None:
        from vision.sensor import BallSensor
        from vision.synthetic.render import Renderer, default_rig

        self.rig = default_rig() if rig is None else rig
        kwargs = dict(renderer_kwargs or {})
        if rng is not None:
            kwargs.setdefault("rng", rng)
        try:
            self.renderer = Renderer(self.rig, **kwargs)
        except TypeError:
            kwargs.pop("rng", None)
            self.renderer = Renderer(self.rig, **kwargs)
        self.sensor = BallSensor(self.rig)
        self.pivot_m = float(self.rig.beam.pivot_from_left_m)
        self.use_encoder = use_encoder
        self.encoder_sigma_rad = float(encoder_sigma_rad)
        self._enc_rng = rng if rng is not None else np.random.default_rng(0)
        self.timings_s = {"render": 0.0, "detect": 0.0}
        self._index = 0

    def measure(self, t_s: float, state: np.ndarray) -> SensorReading:
        """Render the scene at the true ``state`` and measure the frame."""
        from vision.synthetic.render import SceneState
        from vision.types import Frame

        x, xd, a, ad = (float(v) for v in state[:4])
        t0 = time.perf_counter()
        out = self.renderer.render(SceneState(t_s, x + self.pivot_m, a, xd, ad))
        image = out[0] if isinstance(out, tuple) else out
        t1 = time.perf_counter()
        frame = Frame(image=image, t_s=t_s, index=self._index)
        self._index += 1
        enc, enc_sigma = encoder_reading(a, self.encoder_sigma_rad, self._enc_rng)
        _, meas = self.sensor.measure(frame, encoder_angle_rad=enc if self.use_encoder else None)
        t2 = time.perf_counter()
        self.timings_s["render"] += t1 - t0
        self.timings_s["detect"] += t2 - t1
        if not meas.valid or not np.isfinite(meas.position_m):
            return SensorReading(float("nan"), float(meas.sigma_m) if np.isfinite(meas.sigma_m)
                                 else 1e-3, False, enc, enc_sigma)
        sigma = float(meas.sigma_m) if np.isfinite(meas.sigma_m) and meas.sigma_m > 0 else 1e-3
        return SensorReading(float(meas.position_m) - self.pivot_m, sigma, True, enc, enc_sigma)
