# Hydrodynamic sidecar of cr6000.urdf (crabster-plan urdf): the parts of the robot a URDF cannot
# hold, keyed by its link and joint names; SI units, angles in degrees. Read both with
# load_robot('cr6000.urdf').
name: cr6000
source: 'Layout: reference paper Sec. 2 and Fig. 1; dimensions representative (MODEL.md §10)'
description: Forward legs 6 DOF (legs and manipulators), middle and rear legs 4 DOF with paddles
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
- {name: forward_left, tip_link: forward_left__gripper_roll}
- {name: forward_right, tip_link: forward_right__gripper_roll}
- {name: middle_left, tip_link: middle_left__roll}
- {name: middle_right, tip_link: middle_right__roll}
- {name: rear_left, tip_link: rear_left__roll}
- {name: rear_right, tip_link: rear_right__roll}
links:
  forward_left__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  forward_left__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  forward_left__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.1]
      section: {shape: circle, diameter_m: 0.13, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.13}
  forward_left__forearm_roll:
    segments:
    - from_m: [0.0, 0.45, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.12, major_ref: z, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  forward_left__wrist_pitch:
    segments:
    - from_m: [-0.1, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  forward_left__gripper_roll:
    segments:
    - from_m: [0.0, 0.0, -0.25]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: ellipse, major_m: 0.16, minor_m: 0.06, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag:
        model: table
        sigma_deg: [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
        C: [0.35, 0.75, 1.45, 1.65, 1.45, 0.75]
        period_deg: 180.0
        d_ref_m: 0.16
      lift:
        model: table
        sigma_deg: [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
        C: [0.0, 0.55, 0.45, 0.0, -0.45, -0.55]
        period_deg: 180.0
        d_ref_m: 0.16
  forward_right__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  forward_right__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  forward_right__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.1]
      section: {shape: circle, diameter_m: 0.13, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.13}
  forward_right__forearm_roll:
    segments:
    - from_m: [0.0, 0.45, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.12, major_ref: z, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  forward_right__wrist_pitch:
    segments:
    - from_m: [-0.1, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  forward_right__gripper_roll:
    segments:
    - from_m: [0.0, 0.0, -0.25]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: ellipse, major_m: 0.16, minor_m: 0.06, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag:
        model: table
        sigma_deg: [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
        C: [0.35, 0.75, 1.45, 1.65, 1.45, 0.75]
        period_deg: 180.0
        d_ref_m: 0.16
      lift:
        model: table
        sigma_deg: [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
        C: [0.0, 0.55, 0.45, 0.0, -0.45, -0.55]
        period_deg: 180.0
        d_ref_m: 0.16
  middle_left__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  middle_left__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  middle_left__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.15]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  middle_left__roll:
    segments:
    - from_m: [0.0, 0.0, -0.75]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: flat, major_m: 0.3, minor_m: 0.05, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
      lift: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
  middle_right__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  middle_right__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  middle_right__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.15]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  middle_right__roll:
    segments:
    - from_m: [0.0, 0.0, -0.75]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: flat, major_m: 0.3, minor_m: 0.05, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
      lift: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
  rear_left__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  rear_left__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  rear_left__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.15]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  rear_left__roll:
    segments:
    - from_m: [0.0, 0.0, -0.75]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: flat, major_m: 0.3, minor_m: 0.05, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
      lift: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
  rear_right__hip_yaw:
    segments:
    - from_m: [-0.25, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  rear_right__hip_pitch:
    segments:
    - from_m: [-0.8, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: circle, diameter_m: 0.15, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.15}
  rear_right__knee:
    segments:
    - from_m: [0.0, 0.0, 0.0]
      to_m: [0.0, 0.0, 0.15]
      section: {shape: circle, diameter_m: 0.12, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: constant, C: 1.2, d_ref_m: 0.12}
  rear_right__roll:
    segments:
    - from_m: [0.0, 0.0, -0.75]
      to_m: [0.0, 0.0, 0.0]
      section: {shape: flat, major_m: 0.3, minor_m: 0.05, major_ref: y, sigma0_deg: 0.0, added_mass_coefficient: 1.0}
      drag: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
      lift: {model: flat_plate, C_N: 1.98, d_ref_m: 0.3}
joints:
  forward_left__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_left__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_left__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_left__forearm_roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
  forward_left__wrist_pitch:
    actuator: {gear_ratio: 100.0, efficiency: 0.75, motor_peak_torque_N_m: 0.8, motor_continuous_torque_N_m: 0.3, motor_stall_torque_N_m: 0.8,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.05, winding_resistance_ohm: 0.9}
  forward_left__gripper_roll:
    actuator: {gear_ratio: 50.0, efficiency: 0.8, motor_peak_torque_N_m: 0.5, motor_continuous_torque_N_m: 0.2, motor_stall_torque_N_m: 0.5,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.04, winding_resistance_ohm: 1.2}
  forward_right__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_right__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_right__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  forward_right__forearm_roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
  forward_right__wrist_pitch:
    actuator: {gear_ratio: 100.0, efficiency: 0.75, motor_peak_torque_N_m: 0.8, motor_continuous_torque_N_m: 0.3, motor_stall_torque_N_m: 0.8,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.05, winding_resistance_ohm: 0.9}
  forward_right__gripper_roll:
    actuator: {gear_ratio: 50.0, efficiency: 0.8, motor_peak_torque_N_m: 0.5, motor_continuous_torque_N_m: 0.2, motor_stall_torque_N_m: 0.5,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.04, winding_resistance_ohm: 1.2}
  middle_left__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_left__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_left__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_left__roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
  middle_right__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_right__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_right__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  middle_right__roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
  rear_left__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_left__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_left__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_left__roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
  rear_right__hip_yaw:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_right__hip_pitch:
    actuator: {gear_ratio: 200.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_right__knee:
    actuator: {gear_ratio: 160.0, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_stall_torque_N_m: 2.5,
      motor_no_load_speed_rpm: 3000.0, regeneration: true, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
  rear_right__roll:
    actuator: {gear_ratio: 60.0, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_stall_torque_N_m: 1.1,
      motor_no_load_speed_rpm: 4000.0, regeneration: true, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
