# Test fixture in the layout of the builders' pr_bringup/config/config_params.yaml (robot ->
# geometry: {N: 11-vector R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC, m and rad},
# q_lim: {min, max}). The values are this project's own choices: both robot layouts (equal base
# radii; a wider R1 with mirrored B/C points), ds = 0 twice, one symmetric and one asymmetric
# five-bar-like build; config 1 of robot_3ups_rpu is the paper's Table 1.
robot_3ups_rpu:
  geometry:
    0:  [0.38, 0.38, 0.38, 0.0 , 1.0     , 0.6     , 0.22, 0.22, 0.22, 0.5     , 0.7     ]
    1:  [0.4 , 0.4 , 0.4 , 0.15, 1.570796, 0.785398, 0.3 , 0.3 , 0.3 , 0.872665, 1.570796]
    2:  [0.32, 0.32, 0.32, 0.0 , 0.12    , 1.5     , 0.18, 0.18, 0.18, 1.2     , 0.55    ]
    3:  [0.36, 0.34, 0.35, 0.12, 1.3     , 0.3     , 0.17, 0.19, 0.16, 0.9     , 1.4     ]
  physical_properties:
    pm: [1.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.1, 0.0, 0.1]
  q_lim:
    min: [0.62, 0.62, 0.62, 0.52]
    max: [0.95, 0.95, 0.95, 0.85]

robot_5p:
  geometry:
    1:  [0.52, 0.44, 0.44, 0.14, 1.2, 1.2, 0.28, 0.28, 0.28, 0.2 , 0.2 ]
    2:  [0.5 , 0.48, 0.48, 0.16, 1.8, 1.8, 0.3 , 0.3 , 0.3 , 0.15, 0.15]
    3:  [0.5 , 0.42, 0.47, 0.15, 2.0, 1.1, 0.3 , 0.3 , 0.3 , 0.17, 0.17]
  q_lim:
    min: [0.78, 0.78, 0.78, 0.70]
    max: [1.16, 1.16, 1.16, 1.09]
