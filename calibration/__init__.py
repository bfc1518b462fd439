"""Calibration (floor 1): the rig as data, its files, every map between pixels, the plane, positions
and volts, and fitting a new camera and rig. Imports no other package of ours.

Data and files: ``camera_model`` (pinhole + OpenCV distortion, ROS camera_info layout), ``rig``
(the rig's types), ``rig_file`` (reading with validation, writing readable YAML), ``validate``
(key-naming checks), ``provenance`` (tool, version, date, command line of a file), ``compiled``
(numba kernel modules loaded and compiled on first use: shared by the renderer and the vision).

Maps: ``beam_map`` (distorted pixels <-> the plane of the ball's centre <-> position from the left
end <-> volts; the beam's lines in the image), ``silhouette`` (the sphere's image: perspective
shift of its centre, its apparent size and shape).

Fitting: ``patterns`` (chessboard, ChArUco, circle grids: model points and detection),
``intrinsics`` (lens calibration with view rejection, hold-out and coverage checks),
``plane_pose`` (a pattern on the beam's front face -> the plane of the ball's centre),
``teach_in`` (ball at known distances and/or end points -> the rig's plane map; pure fits of
pixel points), ``report`` (text and YAML reports). Finding the ball in teach-in images needs the
vision: that composition is ``ballbeam.calibrate_rig``.
"""
