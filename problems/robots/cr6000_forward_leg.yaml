# KIOST Crabster CR6000, forward leg (6 DOF: leg and manipulator). REPRESENTATIVE VALUES (MODEL.md §10).
#
# Leg base frame: at the hip, x pointing away from the body, z up. q1-q3 as the rear leg (hip yaw, hip
# pitch, knee); the forearm then carries a roll joint q4 about its own axis (alpha3 = 90 deg, Fig. 5), a
# wrist pitch q5 and a gripper roll q6. Forearm + wrist + gripper make the 0.90 m tibia.
# Actuators: motor + gear per joint (MODEL.md §9), representative: hips and knee ~300 N m peak at
# ~1.6-2 rad/s no-load, roll joints ~50 N m with ~7 rad/s no-load.
# Masses: the coxa carries the hip-pitch and knee motors, the knee housing the roll motor (explicit data);
# the other links are an effective density of their segment solids (1500 kg/m^3). All representative.
name: cr6000_forward_leg
source: "Layout: reference paper Sec. 2 (two 6-DOF forward legs); dimensions representative (MODEL.md §10)"
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.0, 0.0, 0.0]
legs:
  - name: forward
    joints:
      - name: hip_yaw
        dh: {theta_deg: 0, d_m: 0, a_m: 0.25, alpha_deg: 90}
        limits: {lower_deg: -60, upper_deg: 60}
        actuator: {gear_ratio: 160, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_no_load_speed_rpm: 3000, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
        link:
          mass_kg: 18.0
          com_m: [-0.08, 0, 0]
          inertia_kg_m2: [0.12, 0.20, 0.20]
          segments:
            - {from_m: [-0.25, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.15}, drag: {model: cylinder}}
      - name: hip_pitch
        dh: {theta_deg: 0, d_m: 0, a_m: 0.80, alpha_deg: 0}
        limits: {lower_deg: -45, upper_deg: 90}
        actuator: {gear_ratio: 200, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_no_load_speed_rpm: 3000, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
        link:
          material_density_kg_m3: 1500
          segments:
            - {from_m: [-0.80, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.15}, drag: {model: cylinder}}
      - name: knee
        dh: {theta_deg: 0, d_m: 0, a_m: 0, alpha_deg: 90}
        limits: {lower_deg: -120, upper_deg: 60}
        actuator: {gear_ratio: 160, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_no_load_speed_rpm: 3000, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
        link:
          mass_kg: 6.0
          com_m: [0, 0, 0.05]
          inertia_kg_m2: [0.02, 0.02, 0.012, 0.0, 0.0, 0.0]
          segments:
            - {from_m: [0, 0, 0], to_m: [0, 0, 0.10], section: {shape: circle, diameter_m: 0.13}, drag: {model: cylinder}}
      - name: forearm_roll
        # frame 4 sits at the wrist; alpha4 = -90 deg turns the wrist-pitch axis across the forearm
        dh: {theta_deg: 0, d_m: 0.55, a_m: 0, alpha_deg: -90}
        limits: {lower_deg: -180, upper_deg: 180}
        actuator: {gear_ratio: 60, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_no_load_speed_rpm: 4000, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
        link:
          material_density_kg_m3: 1500
          segments:
            # forearm from the roll housing to the wrist, written in frame 4 (z3 is -y4 there)
            - {from_m: [0, 0.45, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.12}, drag: {model: cylinder}}
      - name: wrist_pitch
        dh: {theta_deg: 0, d_m: 0, a_m: 0.10, alpha_deg: 90}
        limits: {lower_deg: -90, upper_deg: 90}
        actuator: {gear_ratio: 100, efficiency: 0.75, motor_peak_torque_N_m: 0.8, motor_continuous_torque_N_m: 0.3, motor_no_load_speed_rpm: 4000, torque_constant_N_m_A: 0.05, winding_resistance_ohm: 0.9}
        link:
          material_density_kg_m3: 1500
          segments:
            - {from_m: [-0.10, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.12}, drag: {model: cylinder}}
      - name: gripper_roll
        dh: {theta_deg: 0, d_m: 0.25, a_m: 0, alpha_deg: 0}
        limits: {lower_deg: -180, upper_deg: 180}
        actuator: {gear_ratio: 50, efficiency: 0.8, motor_peak_torque_N_m: 0.5, motor_continuous_torque_N_m: 0.2, motor_no_load_speed_rpm: 4000, torque_constant_N_m_A: 0.04, winding_resistance_ohm: 1.2}
        link:
          material_density_kg_m3: 1500
          segments:
            # the gripper: a flattened jaw pair, treated as a thin elliptic section
            - from_m: [0, 0, -0.25]
              to_m: [0, 0, 0]
              section: {shape: ellipse, major_m: 0.16, minor_m: 0.06, major_ref: y}
              drag: {model: table, sigma_deg: [0, 30, 60, 90, 120, 150], C: [0.35, 0.75, 1.45, 1.65, 1.45, 0.75], period_deg: 180}
              lift: {model: table, sigma_deg: [0, 30, 60, 90, 120, 150], C: [0.0, 0.55, 0.45, 0.0, -0.45, -0.55], period_deg: 180}
