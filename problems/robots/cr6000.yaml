# The whole KIOST Crabster CR6000: six legs placed on the body. REPRESENTATIVE VALUES (MODEL.md §10).
# Body frame: x forward, y to the left, z up, origin at the body's centre; body about 2.4 m x 2.0 m x 1.0 m.
# Each leg base sits at its hip on the body's lower edge with its own x pointing away from the body
# (yaw about the body z); the legs are rotated copies of the leg files.
name: cr6000
source: "Layout: reference paper Sec. 2 and Fig. 1; dimensions representative (MODEL.md §10)"
description: "Forward legs 6 DOF (legs and manipulators), middle and rear legs 4 DOF with paddles"
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.0, 0.0, 0.0]
legs:
  - {name: forward_left,  file: cr6000_forward_leg.yaml, base: {xyz_m: [1.0, 0.8, -0.4],  rpy_deg: [0, 0, 45]}}
  - {name: forward_right, file: cr6000_forward_leg.yaml, base: {xyz_m: [1.0, -0.8, -0.4], rpy_deg: [0, 0, -45]}}
  - {name: middle_left,   file: cr6000_rear_leg.yaml,    base: {xyz_m: [0.0, 1.0, -0.4],  rpy_deg: [0, 0, 90]}}
  - {name: middle_right,  file: cr6000_rear_leg.yaml,    base: {xyz_m: [0.0, -1.0, -0.4], rpy_deg: [0, 0, -90]}}
  - {name: rear_left,     file: cr6000_rear_leg.yaml,    base: {xyz_m: [-1.0, 0.9, -0.4], rpy_deg: [0, 0, 135]}}
  - {name: rear_right,    file: cr6000_rear_leg.yaml,    base: {xyz_m: [-1.0, -0.9, -0.4], rpy_deg: [0, 0, -135]}}
