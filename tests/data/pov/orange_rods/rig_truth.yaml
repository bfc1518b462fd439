# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: orange_rods
title: orange ball on two steel rods, beige wall, camera below and rolled
varies: coloured (orange) ball on two metallic rods (lower part hidden by the front rod); pivot off-centre
  (0.30 of 0.70 m); camera 9 deg below looking up, rolled 3 deg; tangential distortion; 720x540
camera:
  image_width: 720
  image_height: 540
  camera_matrix:
  - [660.0, 0.0, 361.7]
  - [0.0, 660.0, 268.1]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.03, 0.01, 0.0004, -0.0003, 0.0]
  rvec_cam_rig: [2.985021792, -0.078165547, -0.006093376]
  t_cam_rig_m: [-0.059917772, 0.003140157, 1.03247276]
  camera_centre_rig_m: [0.06, -0.16, 1.02]
  placed_by:
    position_rig_m: [0.06, -0.16, 1.02]
    looks_at_rig_m: [0.06, 0.0, 0.0]
    roll_deg: 3.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: rods
  length_m: 0.7
  pivot_from_left_m: 0.3
  ball_radius_m: 0.019
  ball_centre_height_m: 0.03078461
  front_face_z_m: 0.017
  rod_radius_m: 0.005
  rod_spacing_m: 0.024
  rod_axes_above_pivot_m: 0.01
  beam_thickness_m: 0.01
  note: rod_spacing_m is centre to centre, in Z (front rod at Z = +spacing/2); end blocks beyond both
    ends; the front rod hides the ball's bottom
level_beam_px:
  axis_left_end_px: [132.617, 280.1366]
  pivot_px: [323.3998, 270.1081]
  axis_right_end_px: [577.9966, 256.7919]
  ball_path_left_end_px: [132.6649, 260.8196]
  ball_path_pivot_px: [322.5649, 250.776]
  ball_path_right_end_px: [575.9885, 237.5841]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 7x5
  square_m: 0.03
  quiet_zone_m: 0.021
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.021
ball:
  look: orange matte ball
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.019
  ball_bgr_median: [68, 141, 251]
  surroundings_bgr_median: [167, 194, 211]
  ball_grey_minus_surroundings: -30.4
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.25, 1.0, 0.8]
  rgb_linear: [1.15, 1.1, 1.0]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-0.8, 0.2, 1.0]
  rgb_linear: [0.45, 0.45, 0.5]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.25
  table_y: -0.24
  table_front_z: 0.1
clutter: false
hand_in_some_frames: false
images:
  board: 8
  teach: 7
  sweep: 6
  track: 16
  noball: 3
  endstop: 2
image_format: 'png, 8-bit grey (monochrome camera: BT.601 luma of the sRGB render)'
provenance:
  tool: tests/data/pov/make_pov_set.py
  povray: POV-Ray 3.7.0.10.unofficial
  date_utc: '2026-12-17T07:02:26+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:54:39+00:00'
    command: python tests/data/pov/make_pov_set.py --only orange_rods --kinds endstop
