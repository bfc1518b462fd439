# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: oblique_wide_colour
title: magenta ball on an aluminium beam seen 35 deg from the side, wide-angle lens, colour
varies: 'colour camera (JPEG q92), 960x540: a magenta rubber ball on a brushed aluminium flat beam before
  a light wall; the camera 35 deg to the right of the beam''s normal and 22 deg above, 0.85 m from the
  pivot, so the beam''s near end is 0.65 m away and its far end 1.07 m (the ball 15 -> 9 px); a wide-angle
  lens (85 deg across) with strong barrel distortion; a ceiling lamp and a fill'
camera:
  image_width: 960
  image_height: 540
  camera_matrix:
  - [525.0, 0.0, 481.1]
  - [0.0, 525.0, 268.7]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.28, 0.09, 0.0003, -0.0002, -0.012]
  rvec_cam_rig: [-2.642624169, -0.161960823, 0.8332162]
  t_cam_rig_m: [0.0, 0.027815516, 0.861238198]
  camera_centre_rig_m: [0.452039, 0.348416, 0.645579]
  placed_by:
    position_rig_m: [0.452039, 0.348416, 0.645579]
    looks_at_rig_m: [0.0, 0.03, 0.0]
    roll_deg: 0.0
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 0.8
  pivot_from_left_m: 0.4
  ball_radius_m: 0.019
  ball_centre_height_m: 0.031
  front_face_z_m: 0.02
  beam_thickness_m: 0.02
  beam_depth_m: 0.04
  contact_line_above_pivot_m: 0.012
  pivot_axis_below_beam_top_m: 0.012
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [325.0755, 241.0364]
  pivot_px: [481.0999, 285.6515]
  axis_right_end_px: [726.9335, 354.1073]
  ball_path_left_end_px: [323.6186, 226.9655]
  ball_path_pivot_px: [481.1, 268.1271]
  ball_path_right_end_px: [731.6317, 333.7583]
board:
  pattern: chessboard
  inner_corners_cols_x_rows: 9x6
  square_m: 0.035
  quiet_zone_m: 0.0245
  thickness_m: 0.004
  frame: 'origin at the first inner corner, x along the columns, y along the rows, z into the board; object
    points (i*square, j*square, 0) row-major; board_rvec/board_tvec in truth.csv: p_cam = R p_board +
    t'
  board_on_beam_plane_offset_m: 0.024
ball:
  look: magenta matte rubber ball, darker than the wall in grey
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.019
  ball_bgr_median: [182, 116, 253]
  surroundings_bgr_median: [226, 223, 220]
  ball_grey_minus_surroundings: -57.5
  measured_on: 'teach/teach_00.jpg (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
  colour_figures_means: 'OpenCV HSV of the median BGR (hue in degrees 0-360, saturation 0-255); chroma
    distance in OpenCV 8-bit Lab a*, b* units; wall_above: the upper half of the 1.5-2.5 radii ring'
  colour_range_over_teach:
    ball_grey_minus_surroundings: [-65.6, -37.0]
    ball_grey_minus_wall_above: [-69.0, -59.9]
    ball_hue_deg: [330, 332]
    surroundings_hue_deg: [60, 216]
    wall_above_hue_deg: [200, 220]
    chroma_distance_lab_surroundings: [59.1, 60.8]
    chroma_distance_lab_wall_above: [59.1, 60.8]
  colour_per_teach_frame:
  - file: teach/teach_00.jpg
    ball_bgr_median: [182, 116, 253]
    wall_above_bgr_median: [231, 227, 225]
    ball_grey_minus_surroundings: -57.5
    ball_grey_minus_wall_above: -61.9
    ball_hue_deg: 332
    ball_saturation: 139
    surroundings_hue_deg: 210
    surroundings_saturation: 7
    wall_above_hue_deg: 220
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 59.2
    chroma_distance_lab_wall_above: 59.2
  - file: teach/teach_01.jpg
    ball_bgr_median: [184, 111, 253]
    wall_above_bgr_median: [234, 231, 229]
    ball_grey_minus_surroundings: -65.6
    ball_grey_minus_wall_above: -69.0
    ball_hue_deg: 330
    ball_saturation: 143
    surroundings_hue_deg: 204
    surroundings_saturation: 6
    wall_above_hue_deg: 216
    wall_above_saturation: 5
    chroma_distance_lab_surroundings: 59.8
    chroma_distance_lab_wall_above: 59.6
  - file: teach/teach_02.jpg
    ball_bgr_median: [186, 115, 255]
    wall_above_bgr_median: [235, 233, 231]
    ball_grey_minus_surroundings: -40.9
    ball_grey_minus_wall_above: -67.7
    ball_hue_deg: 330
    ball_saturation: 140
    surroundings_hue_deg: 60
    surroundings_saturation: 1
    wall_above_hue_deg: 210
    wall_above_saturation: 4
    chroma_distance_lab_surroundings: 59.8
    chroma_distance_lab_wall_above: 59.8
  - file: teach/teach_03.jpg
    ball_bgr_median: [184, 114, 254]
    wall_above_bgr_median: [234, 233, 231]
    ball_grey_minus_surroundings: -64.6
    ball_grey_minus_wall_above: -68.5
    ball_hue_deg: 330
    ball_saturation: 141
    surroundings_hue_deg: 210
    surroundings_saturation: 4
    wall_above_hue_deg: 200
    wall_above_saturation: 3
    chroma_distance_lab_surroundings: 60.8
    chroma_distance_lab_wall_above: 60.8
  - file: teach/teach_04.jpg
    ball_bgr_median: [190, 122, 255]
    wall_above_bgr_median: [231, 230, 228]
    ball_grey_minus_surroundings: -37.0
    ball_grey_minus_wall_above: -59.9
    ball_hue_deg: 330
    ball_saturation: 133
    surroundings_hue_deg: 120
    surroundings_saturation: 1
    wall_above_hue_deg: 200
    wall_above_saturation: 3
    chroma_distance_lab_surroundings: 59.1
    chroma_distance_lab_wall_above: 59.1
  - file: teach/teach_05.jpg
    ball_bgr_median: [184, 115, 254]
    wall_above_bgr_median: [236, 233, 231]
    ball_grey_minus_surroundings: -65.2
    ball_grey_minus_wall_above: -68.3
    ball_hue_deg: 330
    ball_saturation: 140
    surroundings_hue_deg: 210
    surroundings_saturation: 4
    wall_above_hue_deg: 216
    wall_above_saturation: 5
    chroma_distance_lab_surroundings: 59.8
    chroma_distance_lab_wall_above: 59.8
  - file: teach/teach_06.jpg
    ball_bgr_median: [183, 112, 252]
    wall_above_bgr_median: [232, 230, 227]
    ball_grey_minus_surroundings: -63.3
    ball_grey_minus_wall_above: -66.9
    ball_hue_deg: 330
    ball_saturation: 142
    surroundings_hue_deg: 216
    surroundings_saturation: 6
    wall_above_hue_deg: 204
    wall_above_saturation: 5
    chroma_distance_lab_surroundings: 59.8
    chroma_distance_lab_wall_above: 59.7
lamps:
- position_rig_m: [0.2, 1.1, 0.6]
  rgb_linear: [1.5, 1.46, 1.38]
  fade_distance_m: 1.8
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [-1.0, 0.5, 0.9]
  rgb_linear: [0.45, 0.46, 0.5]
  fade_distance_m: 1.8
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.3
  table_y: -0.26
  table_front_z: 0.14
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
  date_utc: '2026-12-18T13:55:34+00:00'
  command: python tests/data/pov/make_pov_set.py --only oblique_wide_colour
  seed: 2027
  antialiasing: +A0.1 +AM2 +R2 -J +Q9
  script_sha256: 5e83b0e4d9ab52d8
  opencv: 5.1.0
  numpy: 2.4.6
