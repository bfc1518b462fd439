"""Calibration: the lens (intrinsics), the beam in the image, pixels to metres to volts.

Data and files: ``camera_model`` (pinhole + OpenCV distortion, ROS camera_info layout),
``rig`` (the rig file: schema, loading with validation, saving), ``validate`` (key-naming
checks), ``beam_map`` (image point -> beam plane -> position from the left end -> volts).

Fitting: ``patterns`` (chessboard, ChArUco, circle grids: model points and detection),
``intrinsics`` (lens calibration with view rejection, hold-out and coverage checks),
``plane_pose`` (a pattern on the beam's front face -> the plane of the ball's centre),
``teach_in`` (ball at known distances and/or end points -> the rig's plane map; pure fits),
``beam_calibration`` (the ball and the pattern found in image files; the whole rig
calibration), ``report`` (text and YAML reports), ``cli`` (``ballbeam calibrate camera|beam``).
"""
