# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: chrome_channel
title: chrome ball in an aluminium U-channel, yawed camera, strong barrel distortion
varies: reflective (chrome) ball partly hidden by the channel walls; camera yawed 25 deg and 8 deg above;
  barrel distortion k1 = -0.2 (applied after tracing); closed coloured room (reflections); small ball
  16 mm
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [520.0, 0.0, 326.0]
  - [0.0, 520.0, 239.0]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.2, 0.05, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-2.93370806, -0.045479519, 0.650387419]
  t_cam_rig_m: [0.0, 0.019805361, 0.752783462]
  camera_centre_rig_m: [0.313879, 0.12438, 0.673116]
  placed_by:
    position_rig_m: [0.313879, 0.12438, 0.673116]
    looks_at_rig_m: [0.0, 0.02, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: channel
  length_m: 0.6
  pivot_from_left_m: 0.3
  ball_radius_m: 0.016
  ball_centre_height_m: 0.032
  front_face_z_m: 0.021
  channel_inner_width_m: 0.036
  channel_wall_thickness_m: 0.003
  channel_base_thickness_m: 0.004
  channel_wall_height_m: 0.014
  beam_thickness_m: 0.018000000000000002
  contact_line_above_pivot_m: 0.016
  note: ball rolls on the channel floor; the front wall hides its lower part
level_beam_px:
  axis_left_end_px: [168.043, 240.255]
  pivot_px: [326.0, 252.679]
  axis_right_end_px: [543.1909, 268.9159]
  ball_path_left_end_px: [167.3031, 221.765]
  ball_path_pivot_px: [326.0, 230.743]
  ball_path_right_end_px: [544.7761, 243.6363]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.02
  quiet_zone_m: 0.014
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.025
ball:
  look: chrome (mirror) steel ball
  polarity: mixed (reflective)
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.016
  ball_bgr_median: [127, 140, 142]
  surroundings_bgr_median: [159, 143, 133]
  ball_grey_minus_surroundings: -2.6
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.1, 1.0, 0.45]
  rgb_linear: [1.0, 1.0, 0.98]
  fade_distance_m: 1.4
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-0.7, 0.4, 0.9]
  rgb_linear: [0.5, 0.5, 0.55]
  fade_distance_m: 1.4
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.3
  table_y: -0.22
  table_front_z: 0.12
  closed_room: true
clutter: false
hand_in_some_frames: false
images:
  board: 9
  teach: 7
  sweep: 6
  track: 16
  noball: 3
  endstop: 2
image_format: 'png, 8-bit grey (monochrome camera: BT.601 luma of the sRGB render)'
provenance:
  tool: tests/data/pov/make_pov_set.py
  povray: POV-Ray 3.7.0.10.unofficial
  date_utc: '2026-12-17T07:04:52+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:53:58+00:00'
    command: python tests/data/pov/make_pov_set.py --only chrome_channel --kinds endstop
