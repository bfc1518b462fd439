// Rig steel_rods: a polished steel ball on two steel rods (the classic lab ball-and-beam), light wall.
#declare T_Ball  = texture { pigment { rgb <0.62, 0.63, 0.65> } finish { ambient 0.0 diffuse 0.10 specular 0.85 roughness 0.004 metallic reflection { 0.65 metallic } } }
#declare T_Rod   = texture { pigment { rgb <0.55, 0.56, 0.58> } finish { ambient 0.06 diffuse 0.25 specular 0.8 roughness 0.008 metallic reflection { 0.35 metallic } } }
#declare T_EndBlock = texture { pigment { rgb <0.06, 0.06, 0.07> } finish { ambient 0.10 diffuse 0.6 specular 0.15 roughness 0.03 } }
#declare T_Wall  = texture { pigment { rgb <0.74, 0.74, 0.72> } finish { ambient 0.12 diffuse 0.85 } }
#declare T_Table = texture { pigment { rgb <0.20, 0.19, 0.18> } finish { ambient 0.10 diffuse 0.75 } }
#declare T_Floor = texture { pigment { rgb <0.18, 0.16, 0.14> } finish { ambient 0.10 diffuse 0.7 } }
#declare T_Stand = texture { pigment { rgb <0.10, 0.10, 0.11> } finish { ambient 0.10 diffuse 0.6 specular 0.2 roughness 0.03 } }
