# A robot file with the optional keys the shipped robots leave out: a leg included from another file and
# placed by its base, a prismatic joint, limits of both joint types, links given by a material density or
# by a full inertia tensor with their own buoyancy, elliptic sections with table drag, lift and moment
# coefficients. Reference: docs/problem-files.md (`crabster-plan schema robot`).
name: robot_reference_example
source: "docs/examples: a made-up two-leg robot for the reference"
description: "Not a real robot; every key it holds is explained in docs/problem-files.md"
fluid: {density_kg_m3: 1025.0, current_m_s: [0.0, 0.0, 0.0]}
body:
  mass_kg: 300.0
  centre_of_mass_m: [0.0, 0.0, 0.0]
  volume_m3: 0.25
  centre_of_buoyancy_m: [0.0, 0.0, 0.05]
  size_m: [1.0, 0.8, 0.4]
  drag_coefficients: [1.0, 1.2, 1.5]
  added_mass_kg: [150.0, 200.0, 400.0]
  centre_of_pressure_m: [0.0, 0.0, 0.0]
legs:
  - file: ../../problems/robots/cr6000_rear_leg.yaml
    name: included_rear
    base: {xyz_m: [-0.5, 0.4, 0.0], rpy_deg: [0, 0, 90]}
  - name: arm
    base: {xyz_m: [0.5, 0.0, 0.0]}
    joints:
      - name: slide
        type: prismatic
        dh: {theta_deg: 0, d_m: 0.0, a_m: 0.0, alpha_deg: -90}
        link:
          material_density_kg_m3: 2700.0
          segments:
            - from_m: [0.0, 0.0, -0.3]
              to_m: [0.0, 0.0, 0.0]
              section: {shape: circle, diameter_m: 0.08, added_mass_coefficient: 1.0}
              drag: {model: constant, C: 1.1, d_ref_m: 0.08}
        limits: {lower_m: 0.0, upper_m: 0.3, velocity_m_s: 0.2, force_N: 500.0}
      - name: wrist
        dh: {theta_deg: 0, d_m: 0.0, a_m: 0.4, alpha_deg: 0}
        link:
          mass_kg: 4.0
          com_m: [-0.2, 0.0, 0.0]
          inertia_kg_m2: [0.01, 0.06, 0.06, 0.0, 0.0, 0.0]
          volume_m3: 0.002
          cob_m: [-0.2, 0.0, 0.0]
          segments:
            - from_m: [-0.4, 0.0, 0.0]
              to_m: [0.0, 0.0, 0.0]
              section: {shape: ellipse, major_m: 0.12, minor_m: 0.04, major_ref: z, sigma0_deg: 10}
              drag:
                model: table
                sigma_deg: [0, 45, 90, 135]
                C: [0.1, 0.9, 1.8, 0.9]
                period_deg: 180
              lift:
                model: table
                d_ref_m: 0.12
                sigma_deg: [0, 45, 90, 135]
                C: [0.0, 0.8, 0.0, -0.8]
              moment: {model: flat_plate, C_N: 0.2, d_ref_m: 0.12}
            - from_m: [-0.1, 0.0, 0.0]
              to_m: [0.0, 0.0, 0.0]
              section: {shape: flat, major_m: 0.1, minor_m: 0.01}
              drag: {model: flat_plate, C_N: 1.98}
        limits: {lower_deg: -90, upper_deg: 90, velocity_deg_s: 90, torque_N_m: 50}
        actuator:
          gear_ratio: 100
          efficiency: 0.8
          motor_peak_torque_N_m: 1.0
          motor_continuous_torque_N_m: 0.5
          motor_stall_torque_N_m: 1.2
          motor_no_load_speed_rpm: 4000
          torque_constant_N_m_A: 0.05
          winding_resistance_ohm: 0.5
          regeneration: false
