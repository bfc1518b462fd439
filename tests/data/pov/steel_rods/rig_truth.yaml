# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: steel_rods
title: polished steel ball on two steel rods, light wall, camera a little above
varies: reflective (polished steel) ball, fully visible on two rods (its lower part behind the front rod),
  reflecting the wall, the table and the lamp; 25 mm ball; 0.60 m beam, pivot at 0.30 m; camera 5 deg
  above, yawed 6 deg; mild barrel distortion; one lamp and a dim fill; 640x480 mono
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [690.0, 0.0, 321.5]
  - [0.0, 690.0, 238.4]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.05, 0.015, 0.0, 0.0, 0.0]
  rvec_cam_rig: [-3.050251887, -0.006979504, 0.159856928]
  t_cam_rig_m: [-0.019890438, 0.009779742, 0.952954171]
  camera_centre_rig_m: [0.118924, 0.092798, 0.941201]
  placed_by:
    position_rig_m: [0.118924, 0.092798, 0.941201]
    looks_at_rig_m: [0.02, 0.01, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: rods
  length_m: 0.6
  pivot_from_left_m: 0.3
  ball_radius_m: 0.0125
  ball_centre_height_m: 0.02243087
  front_face_z_m: 0.012
  rod_radius_m: 0.004
  rod_spacing_m: 0.016
  rod_axes_above_pivot_m: 0.008
  beam_thickness_m: 0.008
  note: rod_spacing_m is centre to centre, in Z (front rod at Z = +spacing/2); end blocks beyond both
    ends; the front rod hides the ball's bottom
level_beam_px:
  axis_left_end_px: [99.5132, 243.3153]
  pivot_px: [307.0984, 245.481]
  axis_right_end_px: [529.0339, 247.7255]
  ball_path_left_end_px: [99.0778, 227.7077]
  ball_path_pivot_px: [307.0689, 229.2831]
  ball_path_right_end_px: [529.4719, 231.0565]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.025
  quiet_zone_m: 0.0175
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.016
ball:
  look: 'polished steel ball (reflects the room: darker than the wall in grey, a bright lamp highlight)'
  polarity: mixed (reflective)
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.0125
  ball_bgr_median: [84, 83, 83]
  surroundings_bgr_median: [232, 235, 235]
  ball_grey_minus_surroundings: -151.5
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.3, 1.0, 0.9]
  rgb_linear: [1.2, 1.18, 1.12]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-0.9, 0.3, 0.9]
  rgb_linear: [0.35, 0.36, 0.4]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.22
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
  date_utc: '2026-12-17T09:17:56+00:00'
  command: python tests/data/pov/make_pov_set.py --only steel_rods
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:55:13+00:00'
    command: python tests/data/pov/make_pov_set.py --only steel_rods --kinds endstop
