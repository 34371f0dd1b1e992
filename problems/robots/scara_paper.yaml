# The 3-link SCARA of the reference paper, Fig. 6, in normalized units.
# DH rows from Fig. 6: theta = alpha = d = 0, a = 1 for every link. Each link is one circular segment
# from the previous joint to its own frame, (-a, 0, 0) -> (0, 0, 0) in frame j (eq. (9)).
# Normalization: rho * C_D * d = 1 (rho = 1 kg/m^3, C_D = 1, d = 1 m), so torques are per unit rho C_D d.
name: scara_paper
source: "Reference paper, Fig. 6 (link parameters) and Sec. 4 (simulation)"
fluid:
  density_kg_m3: 1.0
  current_m_s: [0.0, 0.0, 0.0]
legs:
  - name: arm
    joints:
      - name: q1
        dh: {theta_deg: 0, d_m: 0, a_m: 1, alpha_deg: 0}
        link:
          segments:
            - {from_m: [-1, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 1}, drag: {model: constant, C: 1}}
      - name: q2
        dh: {theta_deg: 0, d_m: 0, a_m: 1, alpha_deg: 0}
        link:
          segments:
            - {from_m: [-1, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 1}, drag: {model: constant, C: 1}}
      - name: q3
        dh: {theta_deg: 0, d_m: 0, a_m: 1, alpha_deg: 0}
        link:
          segments:
            - {from_m: [-1, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 1}, drag: {model: constant, C: 1}}
