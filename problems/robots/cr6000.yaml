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
# The body: a 2.4 x 2.0 x 1.0 m frame. The legs weigh 335 kg in air, so the body takes the rest of the
# 600 kg (MODEL.md §10); its buoyancy modules (0.315 m^3, set high so that buoyancy rights the body) leave the
# whole robot about 100 kg (983 N) heavy in water, enough grip to stand in a current. Drag coefficients of
# a bluff box on its projected areas; added masses of an open frame. All REPRESENTATIVE.
body:
  mass_kg: 265.0
  centre_of_mass_m: [0.0, 0.0, 0.0]
  volume_m3: 0.315
  centre_of_buoyancy_m: [0.0, 0.0, 0.15]
  size_m: [2.4, 2.0, 1.0]
  drag_coefficients: [1.05, 1.05, 1.2]
  added_mass_kg: [400.0, 500.0, 1500.0]
  centre_of_pressure_m: [0.0, 0.0, 0.0]
legs:
  - {name: forward_left,  file: cr6000_forward_leg.yaml, base: {xyz_m: [1.0, 0.8, -0.4],  rpy_deg: [0, 0, 45]}}
  - {name: forward_right, file: cr6000_forward_leg.yaml, base: {xyz_m: [1.0, -0.8, -0.4], rpy_deg: [0, 0, -45]}}
  - {name: middle_left,   file: cr6000_rear_leg.yaml,    base: {xyz_m: [0.0, 1.0, -0.4],  rpy_deg: [0, 0, 90]}}
  - {name: middle_right,  file: cr6000_rear_leg.yaml,    base: {xyz_m: [0.0, -1.0, -0.4], rpy_deg: [0, 0, -90]}}
  - {name: rear_left,     file: cr6000_rear_leg.yaml,    base: {xyz_m: [-1.0, 0.9, -0.4], rpy_deg: [0, 0, 135]}}
  - {name: rear_right,    file: cr6000_rear_leg.yaml,    base: {xyz_m: [-1.0, -0.9, -0.4], rpy_deg: [0, 0, -135]}}
