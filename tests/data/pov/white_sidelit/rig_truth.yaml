# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: white_sidelit
title: white ball on a black beam before a dark wall, one hard lamp low on the right
varies: bright matte ball on a black flat beam before a dark grey wall; one hard lamp low on the right
  and no fill, so the ball's left half lies in its own shadow near the wall's level (the outline shows
  on one side); camera 20 deg above looking down, yawed -5 deg; pincushion distortion (k1 > 0); 640x480
  mono
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [640.0, 0.0, 317.2]
  - [0.0, 640.0, 243.5]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [0.05, -0.01, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-2.790121736, -0.021480037, 0.121819346]
  t_cam_rig_m: [-0.019923894, 0.018197672, 1.058478395]
  camera_centre_rig_m: [0.105995, 0.379121, 0.982923]
  placed_by:
    position_rig_m: [0.105995, 0.379121, 0.982923]
    looks_at_rig_m: [0.02, 0.02, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 0.8
  pivot_from_left_m: 0.4
  ball_radius_m: 0.02
  ball_centre_height_m: 0.032
  front_face_z_m: 0.02
  beam_thickness_m: 0.02
  beam_depth_m: 0.04
  contact_line_above_pivot_m: 0.012
  pivot_axis_below_beam_top_m: 0.012
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [70.0606, 247.2059]
  pivot_px: [305.1528, 254.5034]
  axis_right_end_px: [554.9742, 262.4195]
  ball_path_left_end_px: [67.5166, 229.2996]
  ball_path_pivot_px: [305.027, 236.2462]
  ball_path_right_end_px: [557.5623, 243.5325]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.025
  quiet_zone_m: 0.0175
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.024
ball:
  look: white matte ball lit from one side (its left half in shadow)
  polarity: bright
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.02
  ball_bgr_median: [255, 255, 255]
  surroundings_bgr_median: [99, 99, 100]
  ball_grey_minus_surroundings: 155.7
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [1.3, 0.35, 0.5]
  rgb_linear: [1.9, 1.85, 1.75]
  fade_distance_m: 2.5
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.2
  table_y: -0.26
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
  date_utc: '2026-12-17T18:11:36+00:00'
  command: python tests/data/pov/make_pov_set.py --only white_sidelit
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:55:24+00:00'
    command: python tests/data/pov/make_pov_set.py --only white_sidelit --kinds endstop
