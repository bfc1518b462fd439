"""Calibration: the lens (intrinsics), the beam in the image, pixels to metres to volts.

``camera_model`` (pinhole + OpenCV distortion, ROS camera_info files), ``rig`` (the rig file:
schema, loading with validation, saving), ``beam_map`` (image point -> beam plane -> position
from the left end -> volts). Fitting lives in ``intrinsics`` and ``teach_in``.
"""
