# A test hexapod: the CR6000's body with six copies of its 4-DOF middle/rear leg (one leg file, so the gait NLP
# compiles one leg library: fast tests). The hips are those of the CR6000.
name: hexapod_test
description: "CR6000 body, six 4-DOF legs (tests)"
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.0, 0.0, 0.0]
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
  - {name: front_left,  file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [1.0, 0.9, -0.4],  rpy_deg: [0, 0, 45]}}
  - {name: front_right, file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [1.0, -0.9, -0.4], rpy_deg: [0, 0, -45]}}
  - {name: middle_left,   file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [0.0, 1.0, -0.4],  rpy_deg: [0, 0, 90]}}
  - {name: middle_right,  file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [0.0, -1.0, -0.4], rpy_deg: [0, 0, -90]}}
  - {name: rear_left,     file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [-1.0, 0.9, -0.4], rpy_deg: [0, 0, 135]}}
  - {name: rear_right,    file: ../../problems/robots/cr6000_rear_leg.yaml, base: {xyz_m: [-1.0, -0.9, -0.4], rpy_deg: [0, 0, -135]}}
