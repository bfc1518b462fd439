"""Plant model, linear design, estimation, controllers and the sampled-data closed loop.

Knows nothing of pixels: a sensor is anything that returns a measurement with ``position_m``,
``sigma_m`` and ``valid``. The camera-in-the-loop sensor (renderer + vision) is composed in
``control_loop.camera_sensor``, the one module here that imports ``vision``.
"""
