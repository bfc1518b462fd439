# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: yellow_far
title: small yellow ball far away on a long light beam, dim low-contrast scene
varies: small ball (15 mm) far from the camera (2.2 m, about 7 px radius); long beam 1.0 m with the pivot
  at 0.60 m; low contrast (yellow ball, light-grey beam and wall), dim warm light; 800x600, long lens,
  mild barrel distortion
camera:
  image_width: 800
  image_height: 600
  camera_matrix:
  - [1050.0, 0.0, 401.9]
  - [0.0, 1050.0, 297.2]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.05, 0.0, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-3.041895922, 0.013272859, -0.000661992]
  t_cam_rig_m: [-0.099996192, 0.000872654, 2.210972637]
  camera_centre_rig_m: [0.1, 0.22, 2.2]
  placed_by:
    position_rig_m: [0.1, 0.22, 2.2]
    looks_at_rig_m: [0.1, 0.0, 0.0]
    roll_deg: 0.5
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 1.0
  pivot_from_left_m: 0.6
  ball_radius_m: 0.015
  ball_centre_height_m: 0.03
  front_face_z_m: 0.015
  beam_thickness_m: 0.015
  beam_depth_m: 0.03
  contact_line_above_pivot_m: 0.015
  pivot_axis_below_beam_top_m: 0.015
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [71.1458, 300.0864]
  pivot_px: [354.4163, 297.6144]
  axis_right_end_px: [544.2347, 295.9579]
  ball_path_left_end_px: [70.583, 285.9667]
  ball_path_pivot_px: [354.2286, 283.4215]
  ball_path_right_end_px: [544.3017, 281.7744]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.03
  quiet_zone_m: 0.021
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.019
ball:
  look: yellow matte ball, low contrast
  polarity: bright
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.015
  ball_bgr_median: [67, 169, 192]
  surroundings_bgr_median: [132, 145, 151]
  ball_grey_minus_surroundings: 19.1
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.6, 1.2, 1.4]
  rgb_linear: [0.8, 0.7, 0.55]
  fade_distance_m: 2.0
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-1.2, 0.8, 1.0]
  rgb_linear: [0.3, 0.3, 0.3]
  fade_distance_m: 2.0
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.22
  table_y: -0.3
  table_front_z: 0.12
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
  date_utc: '2026-12-17T07:11:57+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:55:37+00:00'
    command: python tests/data/pov/make_pov_set.py --only yellow_far --kinds endstop
