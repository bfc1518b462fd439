// Rig blue_backlit_colour: blue ball on a light wooden beam, the wall behind lit brighter than the
// ball's front (a strong lamp behind and above the beam, a weak fill from the camera's side).
#declare T_Ball  = texture { pigment { rgb <0.04, 0.12, 0.55> } finish { ambient 0.10 diffuse 0.80 specular 0.30 roughness 0.02 } }
#declare T_Beam  = texture {
  pigment { wood turbulence 0.05 color_map { [0.0 rgb <0.78, 0.62, 0.40>] [0.5 rgb <0.68, 0.52, 0.32>] [1.0 rgb <0.78, 0.62, 0.40>] }
            scale <0.015, 0.015, 1> rotate <0, 90, 0> }
  finish { ambient 0.10 diffuse 0.75 specular 0.08 roughness 0.05 } }
#declare T_Wall  = texture { pigment { rgb <0.80, 0.80, 0.76> } finish { ambient 0.12 diffuse 0.85 } }
#declare T_Table = texture { pigment { rgb <0.35, 0.35, 0.33> } finish { ambient 0.10 diffuse 0.75 } }
#declare T_Floor = texture { pigment { rgb <0.20, 0.18, 0.16> } finish { ambient 0.10 diffuse 0.7 } }
#declare T_Stand = texture { pigment { rgb <0.15, 0.15, 0.16> } finish { ambient 0.10 diffuse 0.6 specular 0.2 roughness 0.03 } }
