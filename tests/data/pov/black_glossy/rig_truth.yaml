# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: black_glossy
title: black glossy ball on a flat bright beam, bright wall, two lamps, camera above
varies: dark glossy ball with specular highlights on a bright flat beam (ball touching the top face, fully
  visible); pivot axis 30 mm below the top face; camera 12 deg above looking down; mild barrel distortion;
  two lamps, beam shadow on the wall; fx != fy
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [700.0, 0.0, 322.4]
  - [0.0, 701.2, 236.8]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.06, 0.02, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-2.932153143, 0.0, 0.0]
  t_cam_rig_m: [-0.03, 0.04890738, 1.260395585]
  camera_centre_rig_m: [0.03, 0.30989, 1.222685]
  placed_by:
    position_rig_m: [0.03, 0.30989, 1.222685]
    looks_at_rig_m: [0.03, 0.05, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 0.9
  pivot_from_left_m: 0.45
  ball_radius_m: 0.0225
  ball_centre_height_m: 0.0525
  front_face_z_m: 0.025
  beam_thickness_m: 0.018
  beam_depth_m: 0.05
  contact_line_above_pivot_m: 0.03
  pivot_axis_below_beam_top_m: 0.03
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [58.0464, 263.7813]
  pivot_px: [305.7406, 264.0054]
  axis_right_end_px: [554.144, 263.832]
  ball_path_left_end_px: [55.7522, 235.4392]
  ball_path_pivot_px: [305.5936, 235.4277]
  ball_path_right_end_px: [556.1627, 235.4366]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 8x5
  square_m: 0.03
  quiet_zone_m: 0.021
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.029
ball:
  look: black glossy ball, white specular highlights
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.0225
  ball_bgr_median: [23, 21, 21]
  surroundings_bgr_median: [218, 220, 220]
  ball_grey_minus_surroundings: -198.5
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.55, 0.85, 0.85]
  rgb_linear: [1.1, 1.08, 1.02]
  fade_distance_m: 1.5
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-0.95, 0.45, 0.75]
  rgb_linear: [0.55, 0.57, 0.62]
  fade_distance_m: 1.5
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.12
  table_y: -0.28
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
  date_utc: '2026-12-17T07:00:06+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:53:23+00:00'
    command: python tests/data/pov/make_pov_set.py --only black_glossy --kinds endstop
