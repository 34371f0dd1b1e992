# The hydrodynamic sidecar of urdf_tilted_arm.urdf (load_robot('docs/examples/urdf_tilted_arm.urdf') reads both):
# links and joints keyed by their URDF names; the blocks are those of a robot file.
name: tilted_arm
source: 'docs/examples: a hand-written URDF with tilted axes, rpy origins and fixed joints'
description: 'the sidecar of urdf_tilted_arm.urdf: the parts a URDF cannot say'
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.0, 0.0, 0.0]
legs:
- {name: arm, tip_link: foot}
links:
  l1:
    segments:
    - from_m: [0, 0, 0]
      to_m: [0.4, 0.05, 0]
      section: {shape: circle, diameter_m: 0.1}
  l2:
    segments:
    - from_m: [0, 0, 0]
      to_m: [0, 0.25, 0.1]
      section: {shape: flat, major_m: 0.2, minor_m: 0.03}
      drag: {model: flat_plate}
      lift: {model: flat_plate}
    volume_m3: 0.0012
    cob_m: [0.0, 0.12, 0.05]
  l3:
    segments:
    - from_m: [0, 0, 0]
      to_m: [0, 0, -0.3]
      section: {shape: circle, diameter_m: 0.06}
  sensor:
    segments:
    - from_m: [0, 0, 0]
      to_m: [0, 0, 0.04]
      section: {shape: circle, diameter_m: 0.03}
joints:
  j1:
    actuator: {gear_ratio: 100, motor_peak_torque_N_m: 0.5, motor_continuous_torque_N_m: 0.2, motor_no_load_speed_rpm: 3000,
      torque_constant_N_m_A: 0.05, winding_resistance_ohm: 0.3}
body:
  size_m: [0.3, 0.3, 0.2]
  drag_coefficients: [1.0, 1.0, 1.0]
  volume_m3: 0.004
