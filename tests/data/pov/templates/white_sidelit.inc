// Rig white_sidelit: white matte ball on a black flat beam before a dark wall, one hard side lamp.
// The lamp is low on the right, so the ball's left half is in its own shadow, near the wall's
// level: its outline shows on one side only.
#declare T_Ball  = texture { pigment { rgb <0.86, 0.86, 0.84> } finish { ambient 0.04 diffuse 0.85 specular 0.05 roughness 0.05 } }
#declare T_Beam  = texture { pigment { rgb <0.035, 0.035, 0.04> } finish { ambient 0.10 diffuse 0.60 specular 0.25 roughness 0.02 } }
#declare T_Wall  = texture { pigment { rgb <0.16, 0.16, 0.17> } finish { ambient 0.10 diffuse 0.80 } }
#declare T_Table = texture { pigment { rgb <0.30, 0.28, 0.26> } finish { ambient 0.10 diffuse 0.75 } }
#declare T_Floor = texture { pigment { rgb <0.12, 0.12, 0.12> } finish { ambient 0.10 diffuse 0.7 } }
#declare T_Stand = texture { pigment { rgb <0.20, 0.20, 0.21> } finish { ambient 0.10 diffuse 0.6 specular 0.2 roughness 0.03 } }
