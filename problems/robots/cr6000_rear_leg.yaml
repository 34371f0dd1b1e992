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
        link:
          segments:
            - from_m: [-0.25, 0, 0]
              to_m: [0, 0, 0]
              section: {shape: circle, diameter_m: 0.15}
              drag: {model: cylinder}
      - name: hip_pitch
        dh: {theta_deg: 0, d_m: 0, a_m: 0.80, alpha_deg: 0}
        limits: {lower_deg: -45, upper_deg: 90}
        link:
          segments:
            - from_m: [-0.80, 0, 0]
              to_m: [0, 0, 0]
              section: {shape: circle, diameter_m: 0.15}
              drag: {model: cylinder}
      - name: knee
        dh: {theta_deg: 0, d_m: 0, a_m: 0, alpha_deg: 90}
        limits: {lower_deg: -120, upper_deg: 60}
        link:
          segments:
            - from_m: [0, 0, 0]
              to_m: [0, 0, 0.15]
              section: {shape: circle, diameter_m: 0.12}
              drag: {model: cylinder}
      - name: roll
        dh: {theta_deg: 0, d_m: 0.90, a_m: 0, alpha_deg: 0}
        limits: {lower_deg: -180, upper_deg: 180}
        link:
          segments:
            # The paddle: its major axis lies along y4 (the knee axis at q4 = 0), so at q4 = 0 it is
            # edge-on to a sweep of the hip yaw and broadside to a swing of the knee.
            - from_m: [0, 0, -0.75]
              to_m: [0, 0, 0]
              section: {shape: flat, major_m: 0.30, minor_m: 0.05, major_ref: y, sigma0_deg: 0}
              drag: {model: flat_plate, C_N: 1.98}
              lift: {model: flat_plate, C_N: 1.98}
