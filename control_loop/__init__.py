"""Plant model, linear design, estimation, controllers and the sampled-data closed loop.

Apart from the other packages: imports nothing of ours and knows no pixels. A sensor is anything
whose ``measure(t_s, state)`` returns a :class:`control_loop.sensors.Observation`; the camera in
the loop (renderer + vision) is composed above, in ``ballbeam.camera_loop``.

One module per topic: ``params`` (the plant's parameters), ``lagrange`` / ``newton`` /
``friction`` (the models), ``linearize`` / ``paper`` / ``design`` (the paper's linear model and
design report), ``kalman`` (estimation), ``controllers`` and ``ltr`` / ``ltr_report`` (state
feedback, LQG/LTR), ``sensors`` (readings, the ideal sensor, the encoder), ``references`` (the
paper's experiments), ``simulate`` (the sampled-data loop), ``metrics``, ``plotting``;
``compiled`` / ``plant_kernels`` / ``filter_kernels``: the plant's RK4 sample and the filter's
update and predict compiled (numba, loaded when a simulation first needs them; the Python and
filterpy code stays the reference).
"""
