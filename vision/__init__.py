"""Camera side of ballbeam: frame sources, ball detection, beam angle, and the synthetic camera.

Data flow (one module per stage, in pipeline order):
``sources`` (any source as an iterator of :class:`vision.types.Frame`) -> ``threshold``
(polarity, adaptive levels) -> ``blobs`` (components, shape gates) -> ``subpixel`` (edge model
along rays, robust circle/ellipse fit) -> ``detector`` (:func:`vision.detector.find_ball`) and
``beam_angle`` -> ``sensor`` (:class:`vision.sensor.BallSensor`: tracking, pixels to metres and
volts through a :class:`calibration.rig.Rig`) -> ``track`` (CSV rows, summary; ``ballbeam
track``), with ``overlay`` and ``plotting`` (lazy matplotlib) beside it.
``vision.synthetic`` renders frames from a plant state with exact ground truth.
"""
