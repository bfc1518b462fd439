# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: green_clutter
title: green ball on a wooden beam, cluttered background, a finger near the ball
varies: green ball on a wooden flat beam (1.0 m, pivot off-centre 0.55 m, pivot axis 10 mm below the top
  face); clutter (boxes, can, book, posters with printed patterns); a skin-coloured finger near / over
  the ball in some frames; camera 6 deg above, yawed 8 deg; distortion like the package's sample
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [655.0, 0.0, 315.2]
  - [0.0, 655.0, 244.9]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.1, 0.08, 0.0003, 0.0002, 0.0]
  rvec_cam_rig: [-3.029709686, 0.011103004, -0.211857939]
  t_cam_rig_m: [-0.049513403, 0.000727378, 1.443079465]
  camera_centre_rig_m: [-0.150696, 0.151566, 1.428023]
  placed_by:
    position_rig_m: [-0.150696, 0.151566, 1.428023]
    looks_at_rig_m: [0.05, 0.0, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 1.0
  pivot_from_left_m: 0.55
  ball_radius_m: 0.02
  ball_centre_height_m: 0.03
  front_face_z_m: 0.0225
  beam_thickness_m: 0.025
  beam_depth_m: 0.045
  contact_line_above_pivot_m: 0.01
  pivot_axis_below_beam_top_m: 0.01
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [35.1372, 249.0518]
  pivot_px: [292.7294, 245.2303]
  axis_right_end_px: [486.4498, 242.398]
  ball_path_left_end_px: [34.5184, 234.9655]
  ball_path_pivot_px: [292.6818, 231.662]
  ball_path_right_end_px: [486.7925, 229.4691]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.025
  quiet_zone_m: 0.0175
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.0265
ball:
  look: green matte ball
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.02
  ball_bgr_median: [104, 195, 97]
  surroundings_bgr_median: [187, 191, 193]
  ball_grey_minus_surroundings: -35.6
  measured_on: 'teach/teach_00.png (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
lamps:
- position_rig_m: [0.4, 0.95, 1.0]
  rgb_linear: [1.15, 1.05, 0.9]
  fade_distance_m: 1.7
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-1.0, 0.6, 0.6]
  rgb_linear: [0.5, 0.48, 0.45]
  fade_distance_m: 1.7
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.32
  table_y: -0.25
  table_front_z: 0.14
clutter: true
hand_in_some_frames: true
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
  date_utc: '2026-12-17T07:07:02+00:00'
  command: python tests/data/pov/make_pov_set.py
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:54:11+00:00'
    command: python tests/data/pov/make_pov_set.py --only green_clutter --kinds endstop
