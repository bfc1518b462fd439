# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: ivory_groove
title: ivory matte ping-pong ball in the groove of a dark beam, grey wall, one lamp
varies: bright matte ball; dark grooved beam (ball on two rail edges, bottom hidden by the front rail);
  camera square to the beam; no distortion; one lamp, cast shadows on the wall
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [620.0, 0.0, 318.6]
  - [0.0, 620.0, 242.3]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [0.0, 0.0, 0.0, 0.0, 0.0]
  rvec_cam_rig: [3.141592654, 0.0, 0.0]
  t_cam_rig_m: [-0.01, 0.03, 1.1]
  camera_centre_rig_m: [0.01, 0.03, 1.1]
  placed_by:
    position_rig_m: [0.01, 0.03, 1.1]
    looks_at_rig_m: [0.01, 0.03, 0.0]
    roll_deg: 0.0
  distortion_applied: none (rendered directly)
beam:
  kind: groove
  length_m: 0.8
  pivot_from_left_m: 0.4
  ball_radius_m: 0.02
  ball_centre_height_m: 0.036734994
  front_face_z_m: 0.02
  beam_thickness_m: 0.03
  beam_depth_m: 0.04
  groove_width_m: 0.014
  rail_height_m: 0.006
  contact_line_above_pivot_m: 0.018
  pivot_axis_below_beam_top_m: 0.018
  note: ball rests on the two rails' inner top edges; the front rail hides its bottom
level_beam_px:
  axis_left_end_px: [87.5091, 259.2091]
  pivot_px: [312.9636, 259.2091]
  axis_right_end_px: [538.4182, 259.2091]
  ball_path_left_end_px: [87.5091, 238.5039]
  ball_path_pivot_px: [312.9636, 238.5039]
  ball_path_right_end_px: [538.4182, 238.5039]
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
  look: ivory/white matte ping-pong ball
  polarity: bright
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.02
  ball_bgr_median: [211, 232, 239]
  surroundings_bgr_median: [125, 128, 129]
  ball_grey_minus_surroundings: 103.9
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [-0.55, 0.85, 0.95]
  rgb_linear: [1.35, 1.32, 1.25]
  fade_distance_m: 1.5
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
  date_utc: '2026-12-17T06:58:18+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:53:04+00:00'
    command: python tests/data/pov/make_pov_set.py --only ivory_groove --kinds endstop
