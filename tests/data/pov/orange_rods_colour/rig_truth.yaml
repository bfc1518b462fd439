# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: orange_rods_colour
title: orange ball on two steel rods, beige wall of nearly the same grey, colour camera
varies: 'colour camera (JPEG q92): an orange ball whose grey is within ~10-15 levels of the beige wall
  behind it but whose hue differs strongly; glossy enough for a lamp highlight; thicker rods (r 6 mm,
  26 mm apart), 0.65 m with the pivot at 0.34 m; camera 7 deg above looking down, yawed 10 deg from the
  left, rolled -2 deg; barrel + tangential distortion; 640x480'
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [590.0, 0.0, 323.4]
  - [0.0, 590.0, 236.9]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.06, 0.03, -0.0003, 0.0004, 0.0]
  rvec_cam_rig: [-3.005441845, -0.036374558, -0.259709231]
  t_cam_rig_m: [-0.030241179, 0.019442236, 0.947266772]
  camera_centre_rig_m: [-0.133736, 0.135776, 0.928594]
  placed_by:
    position_rig_m: [-0.133736, 0.135776, 0.928594]
    looks_at_rig_m: [0.03, 0.02, 0.0]
    roll_deg: -2.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: rods
  length_m: 0.65
  pivot_from_left_m: 0.34
  ball_radius_m: 0.02
  ball_centre_height_m: 0.03351666
  front_face_z_m: 0.019
  rod_radius_m: 0.006
  rod_spacing_m: 0.026
  rod_axes_above_pivot_m: 0.011
  beam_thickness_m: 0.012
  note: rod_spacing_m is centre to centre, in Z (front rod at Z = +spacing/2); end blocks beyond both
    ends; the front rod hides the ball's bottom
level_beam_px:
  axis_left_end_px: [83.3625, 246.6984]
  pivot_px: [304.5671, 249.0077]
  axis_right_end_px: [484.9302, 250.7076]
  ball_path_left_end_px: [83.0232, 224.7824]
  ball_path_pivot_px: [305.211, 228.2653]
  ball_path_right_end_px: [486.273, 231.1645]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 8x6
  square_m: 0.025
  quiet_zone_m: 0.0175
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.023
ball:
  look: orange matte ball with a lamp highlight (in grey barely darker than the beige wall, distinct in
    hue)
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.02
  ball_bgr_median: [50, 98, 223]
  surroundings_bgr_median: [108, 142, 152]
  ball_grey_minus_surroundings: -10.9
  measured_on: 'teach/teach_00.jpg (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
  colour_figures_means: 'OpenCV HSV of the median BGR (hue in degrees 0-360, saturation 0-255); chroma
    distance in OpenCV 8-bit Lab a*, b* units; wall_above: the upper half of the 1.5-2.5 radii ring'
  colour_range_over_teach:
    ball_grey_minus_surroundings: [-14.4, -10.8]
    ball_grey_minus_wall_above: [-15.6, -11.7]
    ball_hue_deg: [14, 18]
    surroundings_hue_deg: [46, 46]
    wall_above_hue_deg: [46, 46]
    chroma_distance_lab_surroundings: [51.5, 56.3]
    chroma_distance_lab_wall_above: [51.5, 56.3]
  colour_per_teach_frame:
  - file: teach/teach_00.jpg
    ball_bgr_median: [50, 98, 223]
    wall_above_bgr_median: [109, 143, 153]
    ball_grey_minus_surroundings: -10.9
    ball_grey_minus_wall_above: -11.9
    ball_hue_deg: 16
    ball_saturation: 198
    surroundings_hue_deg: 46
    surroundings_saturation: 74
    wall_above_hue_deg: 46
    wall_above_saturation: 73
    chroma_distance_lab_surroundings: 56.3
    chroma_distance_lab_wall_above: 56.3
  - file: teach/teach_01.jpg
    ball_bgr_median: [52, 100, 224]
    wall_above_bgr_median: [109, 144, 155]
    ball_grey_minus_surroundings: -10.8
    ball_grey_minus_wall_above: -11.7
    ball_hue_deg: 16
    ball_saturation: 196
    surroundings_hue_deg: 46
    surroundings_saturation: 75
    wall_above_hue_deg: 46
    wall_above_saturation: 76
    chroma_distance_lab_surroundings: 54.4
    chroma_distance_lab_wall_above: 55.2
  - file: teach/teach_02.jpg
    ball_bgr_median: [53, 101, 223]
    wall_above_bgr_median: [110, 146, 157]
    ball_grey_minus_surroundings: -11.7
    ball_grey_minus_wall_above: -12.9
    ball_hue_deg: 18
    ball_saturation: 194
    surroundings_hue_deg: 46
    surroundings_saturation: 74
    wall_above_hue_deg: 46
    wall_above_saturation: 76
    chroma_distance_lab_surroundings: 52.8
    chroma_distance_lab_wall_above: 52.4
  - file: teach/teach_03.jpg
    ball_bgr_median: [56, 98, 224]
    wall_above_bgr_median: [110, 147, 158]
    ball_grey_minus_surroundings: -14.3
    ball_grey_minus_wall_above: -15.2
    ball_hue_deg: 14
    ball_saturation: 191
    surroundings_hue_deg: 46
    surroundings_saturation: 76
    wall_above_hue_deg: 46
    wall_above_saturation: 77
    chroma_distance_lab_surroundings: 52.8
    chroma_distance_lab_wall_above: 52.8
  - file: teach/teach_04.jpg
    ball_bgr_median: [53, 99, 224]
    wall_above_bgr_median: [110, 147, 158]
    ball_grey_minus_surroundings: -14.1
    ball_grey_minus_wall_above: -14.9
    ball_hue_deg: 16
    ball_saturation: 195
    surroundings_hue_deg: 46
    surroundings_saturation: 76
    wall_above_hue_deg: 46
    wall_above_saturation: 77
    chroma_distance_lab_surroundings: 51.5
    chroma_distance_lab_wall_above: 51.5
  - file: teach/teach_05.jpg
    ball_bgr_median: [51, 97, 222]
    wall_above_bgr_median: [110, 146, 157]
    ball_grey_minus_surroundings: -14.4
    ball_grey_minus_wall_above: -15.6
    ball_hue_deg: 16
    ball_saturation: 196
    surroundings_hue_deg: 46
    surroundings_saturation: 74
    wall_above_hue_deg: 46
    wall_above_saturation: 76
    chroma_distance_lab_surroundings: 55.2
    chroma_distance_lab_wall_above: 54.7
  - file: teach/teach_06.jpg
    ball_bgr_median: [50, 98, 223]
    wall_above_bgr_median: [110, 146, 158]
    ball_grey_minus_surroundings: -14.4
    ball_grey_minus_wall_above: -15.6
    ball_hue_deg: 16
    ball_saturation: 198
    surroundings_hue_deg: 46
    surroundings_saturation: 75
    wall_above_hue_deg: 46
    wall_above_saturation: 77
    chroma_distance_lab_surroundings: 52.8
    chroma_distance_lab_wall_above: 52.8
lamps:
- position_rig_m: [0.55, 0.75, 1.05]
  rgb_linear: [1.25, 1.18, 1.05]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-0.95, 0.3, 0.85]
  rgb_linear: [0.38, 0.4, 0.46]
  fade_distance_m: 1.6
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.22
  table_y: -0.26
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
image_format: jpg quality 92, 8-bit BGR colour
provenance:
  tool: tests/data/pov/make_pov_set.py
  povray: POV-Ray 3.7.0.10.unofficial
  date_utc: '2026-12-17T07:44:05+00:00'
  command: python tests/data/pov/make_pov_set.py --only green_clutter_colour --only orange_rods_colour
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:54:51+00:00'
    command: python tests/data/pov/make_pov_set.py --only orange_rods_colour --kinds endstop
