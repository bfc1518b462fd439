"""Vision (floor 2): images -> Detection -> Measurement. Imports ``calibration`` only.

Data flow (one module per stage, in pipeline order):
``sources`` (recorded and live frames as an iterator of :class:`vision.types.Frame`) ->
``threshold`` (polarity, adaptive levels) -> ``blobs`` (components, shape gates) -> ``subpixel``
(edge model along rays, robust circle/ellipse fit) -> ``detector``
(:func:`vision.detector.find_ball`) and ``beam_angle`` -> ``measure`` (the pure map of a
detection and a beam angle, or the ball's height alone, to a :class:`vision.types.Measurement`
through a :class:`calibration.rig.Rig`) -> ``sensor`` (:class:`vision.sensor.BallSensor`: the
tracker, one frame after another) -> ``track`` (CSV rows, summary), with ``overlay`` and
``plotting`` (lazy matplotlib) beside it. ``types``: the plain data that crosses the borders.

The per-frame arithmetic has a compiled twin (numba, loaded when a sensor is built): ``kernels``
(the choice, ``SensorParams.kernels``), ``track_kernels`` (sub-pixel fit, size check, beam edge,
pixels -> metres) and ``search_kernels`` (coarse copy, levels, components); the numpy code above
stays the reference they are tested against.

``vision.synthetic``, beside it on the same floor, renders given states as frames with exact
ground truth.
"""
