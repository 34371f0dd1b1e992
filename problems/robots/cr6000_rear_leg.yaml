# KIOST Crabster CR6000, middle/rear leg (4 DOF). REPRESENTATIVE VALUES: the paper gives the layout
# (4 DOF, a roll joint, twisted axes) but no dimensions; the numbers below follow MODEL.md §10.
#
# Leg base frame: at the hip, x pointing away from the body, z up. At q = 0 the coxa and femur point
# straight out, horizontal, and the tibia hangs straight down.
#   q1 hip yaw   about z0 (vertical); coxa 0.25 m; twist alpha1 = 90 deg turns the next axis horizontal
#   q2 hip pitch about z1 (horizontal); femur 0.80 m; +q2 lifts the femur
#   q3 knee      about z2 (parallel to z1); twist alpha3 = 90 deg puts z3 along the tibia (Fig. 5)
#   q4 roll      about z3, the tibia's own axis: it feathers the flattened distal tibia (the paddle)
# The tibia (0.90 m) is a short round housing on link 3 and the 0.30 m x 0.05 m paddle on link 4.
# Actuators: motor + gear per joint (MODEL.md §9), representative: hips and knee ~300 N m peak at
# ~1.6-2 rad/s no-load, roll joints ~50 N m with ~7 rad/s no-load.
# Masses: the coxa carries the hip-pitch and knee motors (explicit mass, centre of mass, inertia); the other
# links are sealed aluminium tubes with internals, given as an effective density of the segment solids
# (1500 kg/m^3, so each is 1.46x heavier than the water it displaces). Buoyancy volumes come from the
# segment solids. All representative.
name: cr6000_rear_leg
source: "Layout: reference paper Sec. 2; dimensions representative (MODEL.md §10)"
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.0, 0.0, 0.0]
legs:
  - name: rear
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
            - from_m: [-0.25, 0, 0]
              to_m: [0, 0, 0]
              section: {shape: circle, diameter_m: 0.15}
              drag: {model: cylinder}
      - name: hip_pitch
        dh: {theta_deg: 0, d_m: 0, a_m: 0.80, alpha_deg: 0}
        limits: {lower_deg: -45, upper_deg: 90}
        actuator: {gear_ratio: 200, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_no_load_speed_rpm: 3000, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
        link:
          material_density_kg_m3: 1500
          segments:
            - from_m: [-0.80, 0, 0]
              to_m: [0, 0, 0]
              section: {shape: circle, diameter_m: 0.15}
              drag: {model: cylinder}
      - name: knee
        dh: {theta_deg: 0, d_m: 0, a_m: 0, alpha_deg: 90}
        limits: {lower_deg: -120, upper_deg: 60}
        actuator: {gear_ratio: 160, efficiency: 0.75, motor_peak_torque_N_m: 2.5, motor_continuous_torque_N_m: 1.0, motor_no_load_speed_rpm: 3000, torque_constant_N_m_A: 0.12, winding_resistance_ohm: 0.35}
        link:
          material_density_kg_m3: 1500
          segments:
            - from_m: [0, 0, 0]
              to_m: [0, 0, 0.15]
              section: {shape: circle, diameter_m: 0.12}
              drag: {model: cylinder}
      - name: roll
        dh: {theta_deg: 0, d_m: 0.90, a_m: 0, alpha_deg: 0}
        limits: {lower_deg: -180, upper_deg: 180}
        actuator: {gear_ratio: 60, efficiency: 0.8, motor_peak_torque_N_m: 1.1, motor_continuous_torque_N_m: 0.45, motor_no_load_speed_rpm: 4000, torque_constant_N_m_A: 0.06, winding_resistance_ohm: 0.6}
        link:
          material_density_kg_m3: 1500
          segments:
            # The paddle: its major axis lies along y4 (the knee axis at q4 = 0), so at q4 = 0 it is
            # edge-on to a sweep of the hip yaw and broadside to a swing of the knee.
            - from_m: [0, 0, -0.75]
              to_m: [0, 0, 0]
              section: {shape: flat, major_m: 0.30, minor_m: 0.05, major_ref: y, sigma0_deg: 0}
              drag: {model: flat_plate, C_N: 1.98}
              lift: {model: flat_plate, C_N: 1.98}
