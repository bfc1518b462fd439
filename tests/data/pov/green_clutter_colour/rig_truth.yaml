# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.
# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).
# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball
# centre's path, X along the level beam to the right, Y up, Z towards the camera.
# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).
# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.
format: ballbeam-pov-truth
version: 1
rig: green_clutter_colour
title: green ball on a wooden beam, colourful clutter behind, a finger near the ball, colour camera
varies: 'colour camera (JPEG q92): green ball on a wooden flat beam (0.90 m, pivot at 0.40 m, pivot axis
  12 mm below the top face) in front of posters of other saturated hues, greenish things that are not
  round (striped sheet, box, binder, cable), a red box; a skin-coloured finger near / over the ball in
  some frames; camera 10 deg above, yawed 12 deg from the right, rolled 1.5 deg; barrel + tangential distortion;
  640x480'
camera:
  image_width: 640
  image_height: 480
  camera_matrix:
  - [610.0, 0.0, 318.1]
  - [0.0, 610.0, 241.7]
  - [0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  dist_coeffs: [-0.08, 0.05, -0.0002, 0.0003, 0.0]
  rvec_cam_rig: [-2.949383363, 0.011487315, 0.306577881]
  t_cam_rig_m: [-0.048680082, 0.009320393, 1.211974134]
  camera_centre_rig_m: [0.295704, 0.218378, 1.155945]
  placed_by:
    position_rig_m: [0.295704, 0.218378, 1.155945]
    looks_at_rig_m: [0.05, 0.01, 0.0]
    roll_deg: 1.5
  distortion_applied: 'after tracing: wider pinhole render at 2x, exact inverse of the plumb_bob model,
    bilinear remap in linear light, 2x2 box average'
beam:
  kind: flat
  length_m: 0.9
  pivot_from_left_m: 0.4
  ball_radius_m: 0.021
  ball_centre_height_m: 0.033
  front_face_z_m: 0.02
  beam_thickness_m: 0.022
  beam_depth_m: 0.04
  contact_line_above_pivot_m: 0.012
  pivot_axis_below_beam_top_m: 0.012
  note: ball touches the flat top face
level_beam_px:
  axis_left_end_px: [112.4215, 244.0812]
  pivot_px: [293.603, 246.3901]
  axis_right_end_px: [557.7003, 249.5977]
  ball_path_left_end_px: [111.133, 228.8441]
  ball_path_pivot_px: [293.0571, 229.9862]
  ball_path_right_end_px: [558.4649, 231.8868]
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
  look: green matte ball among greenish and saturated clutter
  polarity: dark
  polarity_means: 'in the grey image, relative to what surrounds the ball (measured: ball_grey_minus_surroundings)'
  radius_m: 0.021
  ball_bgr_median: [88, 205, 93]
  surroundings_bgr_median: [179, 159, 205]
  ball_grey_minus_surroundings: -16.9
  measured_on: 'teach/teach_00.jpg (colour render, before any mono conversion; core: within 0.55 radius
    of the centre; surroundings: ring 1.5-2.5 radii)'
  colour_figures_means: 'OpenCV HSV of the median BGR (hue in degrees 0-360, saturation 0-255); chroma
    distance in OpenCV 8-bit Lab a*, b* units; wall_above: the upper half of the 1.5-2.5 radii ring'
  colour_range_over_teach:
    ball_grey_minus_surroundings: [-34.6, -1.2]
    ball_grey_minus_wall_above: [-50.4, 11.8]
    ball_hue_deg: [118, 118]
    surroundings_hue_deg: [32, 334]
    wall_above_hue_deg: [2, 188]
    chroma_distance_lab_surroundings: [62.3, 92.0]
    chroma_distance_lab_wall_above: [68.2, 87.2]
  colour_per_teach_frame:
  - file: teach/teach_00.jpg
    ball_bgr_median: [88, 205, 93]
    wall_above_bgr_median: [182, 183, 223]
    ball_grey_minus_surroundings: -16.9
    ball_grey_minus_wall_above: -37.0
    ball_hue_deg: 118
    ball_saturation: 146
    surroundings_hue_deg: 334
    surroundings_saturation: 57
    wall_above_hue_deg: 2
    wall_above_saturation: 47
    chroma_distance_lab_surroundings: 75.2
    chroma_distance_lab_wall_above: 87.2
  - file: teach/teach_01.jpg
    ball_bgr_median: [91, 207, 95]
    wall_above_bgr_median: [208, 186, 52]
    ball_grey_minus_surroundings: -9.9
    ball_grey_minus_wall_above: 11.8
    ball_hue_deg: 118
    ball_saturation: 143
    surroundings_hue_deg: 322
    surroundings_saturation: 53
    wall_above_hue_deg: 188
    wall_above_saturation: 191
    chroma_distance_lab_surroundings: 92.0
    chroma_distance_lab_wall_above: 73.7
  - file: teach/teach_02.jpg
    ball_bgr_median: [90, 206, 95]
    wall_above_bgr_median: [202, 208, 210]
    ball_grey_minus_surroundings: -7.8
    ball_grey_minus_wall_above: -48.3
    ball_hue_deg: 118
    ball_saturation: 144
    surroundings_hue_deg: 34
    surroundings_saturation: 113
    wall_above_hue_deg: 46
    wall_above_saturation: 10
    chroma_distance_lab_surroundings: 74.6
    chroma_distance_lab_wall_above: 68.2
  - file: teach/teach_04.jpg
    ball_bgr_median: [93, 209, 98]
    wall_above_bgr_median: [202, 207, 208]
    ball_grey_minus_surroundings: -34.6
    ball_grey_minus_wall_above: -44.1
    ball_hue_deg: 118
    ball_saturation: 142
    surroundings_hue_deg: 58
    surroundings_saturation: 37
    wall_above_hue_deg: 50
    wall_above_saturation: 7
    chroma_distance_lab_surroundings: 62.3
    chroma_distance_lab_wall_above: 68.5
  - file: teach/teach_05.jpg
    ball_bgr_median: [89, 204, 94]
    wall_above_bgr_median: [201, 208, 212]
    ball_grey_minus_surroundings: -18.6
    ball_grey_minus_wall_above: -50.4
    ball_hue_deg: 118
    ball_saturation: 144
    surroundings_hue_deg: 332
    surroundings_saturation: 61
    wall_above_hue_deg: 38
    wall_above_saturation: 13
    chroma_distance_lab_surroundings: 75.5
    chroma_distance_lab_wall_above: 68.2
  - file: teach/teach_06.jpg
    ball_bgr_median: [92, 206, 97]
    wall_above_bgr_median: [183, 185, 226]
    ball_grey_minus_surroundings: -1.2
    ball_grey_minus_wall_above: -36.6
    ball_hue_deg: 118
    ball_saturation: 141
    surroundings_hue_deg: 32
    surroundings_saturation: 114
    wall_above_hue_deg: 2
    wall_above_saturation: 49
    chroma_distance_lab_surroundings: 66.9
    chroma_distance_lab_wall_above: 81.8
lamps:
- position_rig_m: [-0.5, 1.0, 0.9]
  rgb_linear: [1.15, 1.1, 1.0]
  fade_distance_m: 1.7
  fade_power: 2
  soft_shadow_area_m: null
- position_rig_m: [1.0, 0.4, 0.8]
  rgb_linear: [0.45, 0.46, 0.52]
  fade_distance_m: 1.7
  fade_power: 2
  soft_shadow_area_m: null
room:
  wall_z: -0.3
  table_y: -0.26
  table_front_z: 0.13
clutter: true
hand_in_some_frames: true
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
  date_utc: '2026-12-17T07:46:27+00:00'
  command: python tests/data/pov/make_pov_set.py --only green_clutter_colour --only orange_rods_colour
  seed: 2027
  antialiasing: +A0.05 +AM2 +R3 -J +Q9
  script_sha256: 392fede79fb5fc4b
  opencv: 5.1.0
  numpy: 2.4.6
  rendered_later:
  - kinds: [endstop]
    date_utc: '2026-12-18T02:54:25+00:00'
    command: python tests/data/pov/make_pov_set.py --only green_clutter_colour --kinds endstop
