# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: blue_backlit_colour
title: blue ball on a light wooden beam, the wall behind brighter than the ball, colour
varies: 'colour camera (JPEG q92): a blue glossy ball on a light wooden beam (wood grain) before a bright
  wall lit by a strong lamp behind and above the beam, a weak fill from the camera''s side; camera 12
  deg below looking up, yawed 15 deg from the right, rolled 4 deg; barrel distortion; 800x600'
camera:
  image_width: 800
  image_height: 600
  camera_matrix:
  - [760.0, 0.0, 402.7]
  - [0.0, 760.0, 296.1]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.08, 0.02, 0.0002, -0.0002, 0.0]
  rvec_cam_rig: [2.913175129, -0.142109274, -0.39440965]
  t_cam_rig_m: [-0.027429933, 0.023147098, 1.153436663]
  camera_centre_rig_m: [0.321138, -0.219098, 1.086541]
  placed_by:
    position_rig_m: [0.321138, -0.219098, 1.086541]
    looks_at_rig_m: [0.03, 0.02, 0.0]
    roll_deg: 4.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 0.9
  pivot_from_left_m: 0.45
  ball_radius_m: 0.022
  ball_centre_height_m: 0.034
  front_face_z_m: 0.0225
  beam_thickness_m: 0.022
  beam_depth_m: 0.045
  contact_line_above_pivot_m: 0.012
  pivot_axis_below_beam_top_m: 0.012
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [130.0514, 342.1912]
  pivot_px: [384.6273, 311.3509]
  axis_right_end_px: [694.8872, 273.4898]
  ball_path_left_end_px: [130.1428, 322.3592]
  ball_path_pivot_px: [383.2181, 289.5327]
  ball_path_right_end_px: [691.2644, 249.835]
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
  look: blue glossy ball, darker than the bright wall behind it
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.022
  ball_bgr_median: [155, 87, 56]
  surroundings_bgr_median: [186, 190, 191]
  ball_grey_minus_surroundings: -104.4
  measured_on: 'teach/teach_00.jpg (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
  colour_figures_means: 'OpenCV HSV of the median BGR (hue in degrees 0-360, saturation 0-255); chroma
    distance in OpenCV 8-bit Lab a*, b* units; wall_above: the upper half of the 1.5-2.5 radii ring'
  colour_range_over_teach:
    ball_grey_minus_surroundings: [-142.4, -104.4]
    ball_grey_minus_wall_above: [-146.2, -109.4]
    ball_hue_deg: [222, 224]
    surroundings_hue_deg: [46, 48]
    wall_above_hue_deg: [40, 50]
    chroma_distance_lab_surroundings: [47.4, 48.4]
    chroma_distance_lab_wall_above: [47.4, 47.8]
  colour_per_teach_frame:
  - file: teach/teach_00.jpg
    ball_bgr_median: [155, 87, 56]
    wall_above_bgr_median: [191, 195, 196]
    ball_grey_minus_surroundings: -104.4
    ball_grey_minus_wall_above: -109.4
    ball_hue_deg: 222
    ball_saturation: 163
    surroundings_hue_deg: 48
    surroundings_saturation: 7
    wall_above_hue_deg: 48
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 47.8
    chroma_distance_lab_wall_above: 47.8
  - file: teach/teach_01.jpg
    ball_bgr_median: [148, 80, 51]
    wall_above_bgr_median: [203, 207, 208]
    ball_grey_minus_surroundings: -122.8
    ball_grey_minus_wall_above: -127.8
    ball_hue_deg: 222
    ball_saturation: 167
    surroundings_hue_deg: 48
    surroundings_saturation: 6
    wall_above_hue_deg: 48
    wall_above_saturation: 6
    chroma_distance_lab_surroundings: 47.4
    chroma_distance_lab_wall_above: 47.4
  - file: teach/teach_02.jpg
    ball_bgr_median: [146, 74, 48]
    wall_above_bgr_median: [211, 216, 217]
    ball_grey_minus_surroundings: -137.4
    ball_grey_minus_wall_above: -141.3
    ball_hue_deg: 224
    ball_saturation: 171
    surroundings_hue_deg: 48
    surroundings_saturation: 6
    wall_above_hue_deg: 50
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 48.4
    chroma_distance_lab_wall_above: 47.4
  - file: teach/teach_03.jpg
    ball_bgr_median: [145, 73, 47]
    wall_above_bgr_median: [215, 220, 221]
    ball_grey_minus_surroundings: -142.4
    ball_grey_minus_wall_above: -146.2
    ball_hue_deg: 224
    ball_saturation: 173
    surroundings_hue_deg: 48
    surroundings_saturation: 6
    wall_above_hue_deg: 50
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 48.4
    chroma_distance_lab_wall_above: 47.4
  - file: teach/teach_04.jpg
    ball_bgr_median: [147, 75, 47]
    wall_above_bgr_median: [213, 217, 219]
    ball_grey_minus_surroundings: -138.9
    ball_grey_minus_wall_above: -142.2
    ball_hue_deg: 224
    ball_saturation: 172
    surroundings_hue_deg: 48
    surroundings_saturation: 6
    wall_above_hue_deg: 40
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 47.8
    chroma_distance_lab_wall_above: 47.8
  - file: teach/teach_05.jpg
    ball_bgr_median: [146, 76, 49]
    wall_above_bgr_median: [208, 213, 214]
    ball_grey_minus_surroundings: -132.9
    ball_grey_minus_wall_above: -136.8
    ball_hue_deg: 224
    ball_saturation: 169
    surroundings_hue_deg: 48
    surroundings_saturation: 6
    wall_above_hue_deg: 50
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 48.4
    chroma_distance_lab_wall_above: 47.4
  - file: teach/teach_06.jpg
    ball_bgr_median: [150, 82, 53]
    wall_above_bgr_median: [198, 202, 203]
    ball_grey_minus_surroundings: -115.9
    ball_grey_minus_wall_above: -120.8
    ball_hue_deg: 222
    ball_saturation: 165
    surroundings_hue_deg: 46
    surroundings_saturation: 5
    wall_above_hue_deg: 48
    wall_above_saturation: 6
    chroma_distance_lab_surroundings: 47.4
    chroma_distance_lab_wall_above: 47.4
lamps:
- position_rig_m: [0.1, 0.9, -0.15]
  rgb_linear: [1.8, 1.75, 1.65]
  fade_distance_m: 1.8
  fade_power: 2
  soft_shadow_area_m: 0.3
- position_rig_m: [0.4, 0.1, 1.2]
  rgb_linear: [0.35, 0.35, 0.38]
  fade_distance_m: 1.8
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.28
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
image_format: jpg quality 92, 8-bit BGR colour
provenance:
  tool: tests/data/pov/make_pov_set.py
  povray: POV-Ray 3.7.0.10.unofficial
  date_utc: '2026-12-17T18:18:18+00:00'
  command: python tests/data/pov/make_pov_set.py --only blue_backlit_colour
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:53:45+00:00'
    command: python tests/data/pov/make_pov_set.py --only blue_backlit_colour --kinds endstop
