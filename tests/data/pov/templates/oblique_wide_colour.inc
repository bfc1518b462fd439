// Rig oblique_wide_colour: a magenta rubber ball on a brushed aluminium beam, seen from 35 deg to
// the side and 22 deg above through a wide-angle lens (strong barrel distortion), a light wall.
#declare T_Ball  = texture { pigment { rgb <0.62, 0.06, 0.28> } finish { ambient 0.08 diffuse 0.80 specular 0.20 roughness 0.04 } }
#declare T_Beam  = texture {
  pigment { bozo color_map { [0.0 rgb <0.50, 0.51, 0.53>] [1.0 rgb <0.58, 0.59, 0.61>] } scale <0.2, 0.0008, 0.0008> }
  finish { ambient 0.08 diffuse 0.55 specular 0.45 roughness 0.03 metallic } }
#declare T_Wall  = texture { pigment { rgb <0.60, 0.62, 0.64> } finish { ambient 0.12 diffuse 0.85 } }
#declare T_Table = texture { pigment { rgb <0.42, 0.30, 0.20> } finish { ambient 0.10 diffuse 0.75 specular 0.05 } }
#declare T_Floor = texture { pigment { rgb <0.22, 0.20, 0.18> } finish { ambient 0.10 diffuse 0.7 } }
#declare T_Stand = texture { pigment { rgb <0.18, 0.18, 0.19> } finish { ambient 0.10 diffuse 0.6 specular 0.2 roughness 0.03 } }
