# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: red_large
title: red ball on a steel-grey grooved beam, 1280x960, strong lamp with soft shadows
varies: large image 1280x960, long focal length (1480 px); big red ball 25 mm; grooved steel-grey beam
  with the pivot axis at the beam's bottom face; one strong lamp with soft (area-light) shadows; camera
  5 deg above, yawed 4 deg, rolled -1 deg; no distortion
camera:
  image_width: 1280
  image_height: 960
  camera_matrix:
  - [1480.0, 0.0, 641.3]
  - [0.0, 1480.0, 477.9]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [0.0, 0.0, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-3.05292972, -0.031297652, 0.107775326]
  t_cam_rig_m: [-0.0204677, 0.029411516, 1.404004493]
  camera_centre_rig_m: [0.117287, 0.152018, 1.391275]
  placed_by:
    position_rig_m: [0.117287, 0.152018, 1.391275]
    looks_at_rig_m: [0.02, 0.03, 0.0]
    roll_deg: -1.0
  distortion_applied: none (rendered directly)
beam:
  kind: groove
  length_m: 0.75
  pivot_from_left_m: 0.375
  ball_radius_m: 0.025
  ball_centre_height_m: 0.050912878
  front_face_z_m: 0.025
  beam_thickness_m: 0.028
  beam_depth_m: 0.05
  groove_width_m: 0.02
  rail_height_m: 0.008
  contact_line_above_pivot_m: 0.028
  pivot_axis_below_beam_top_m: 0.028
  note: ball rests on the two rails' inner top edges; the front rail hides its bottom
level_beam_px:
  axis_left_end_px: [233.0685, 499.2227]
  pivot_px: [619.7244, 508.9035]
  axis_right_end_px: [1021.0049, 518.9504]
  ball_path_left_end_px: [232.7168, 446.6435]
  ball_path_pivot_px: [620.5921, 455.376]
  ball_path_right_end_px: [1023.1854, 464.4398]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 11x8
  square_m: 0.02
  quiet_zone_m: 0.014
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.029
ball:
  look: red matte ball (darker than the wall in grey, distinct in hue)
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.025
  ball_bgr_median: [54, 65, 247]
  surroundings_bgr_median: [208, 217, 219]
  ball_grey_minus_surroundings: -98.4
  measured_on: 'teach/teach_00.jpg (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [-0.45, 0.9, 0.9]
  rgb_linear: [1.7, 1.65, 1.55]
  fade_distance_m: 1.5
  fade_power: 2
  soft_shadow_area_m: 0.25
room:
  wall_z: -0.18
  table_y: -0.24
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
image_format: jpg quality 92, 8-bit BGR colour
provenance:
  tool: tests/data/pov/make_pov_set.py
  povray: POV-Ray 3.7.0.10.unofficial
  date_utc: '2026-12-17T07:09:34+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.08 +AM2 +R2 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:55:00+00:00'
    command: python tests/data/pov/make_pov_set.py --only red_large --kinds endstop
