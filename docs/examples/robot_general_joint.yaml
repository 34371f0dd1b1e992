# A robot file whose joints are given by a general origin and axis (URDF's form) instead of DH rows: the joint
# frame is origin (xyz_m, rpy_deg in the parent link's frame), the joint moves about axis after it, and the link's
# segments, centre of mass and inertia are in that moved frame. Read by the reference (crabster-plan schema robot).
name: general
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.2, -0.1, 0.0]
legs:
- name: arm
  base:
    xyz_m: [0.1, -0.2, 0.05]
    rpy_deg: [10.0, -5.0, 30.0]
  joints:
  - name: j1
    type: revolute
    origin:
      xyz_m: [0.05, 0.02, -0.1]
      rpy_deg: [20.0, 5.0, -15.0]
    axis: [0.3, -0.5, 0.81]
    limits: {lower_deg: -0.25, upper_deg: 0.5}
    link:
      mass_kg: 2.0
      com_m: [0.2, 0.0, 0.0]
      inertia_kg_m2: [0.01, 0.02, 0.02, 0.001, 0.0, 0.0]
      segments:
      - from_m: [0, 0, 0]
        to_m: [0.4, 0.05, 0]
        section: {shape: circle, diameter_m: 0.1}
  - name: j2
    type: prismatic
    origin:
      xyz_m: [0.4, 0.05, 0.0]
      rpy_deg: [-30.0, 10.0, 5.0]
    axis: [0.0, 0.6, 0.8]
    limits: {lower_m: -0.25, upper_m: 0.5}
    link:
      mass_kg: 1.1
      com_m: [0.0, 0.1, 0.0]
      inertia_kg_m2: [0.02, 0.01, 0.02, 0.0, 0.0, 0.002]
      segments:
      - from_m: [0, 0, 0]
        to_m: [0, 0.1, 0.3]
        section: {shape: flat, major_m: 0.2, minor_m: 0.04, sigma0_deg: 25}
        drag: {model: flat_plate}
        lift: {model: flat_plate, C_N: 1.5}
  - name: j3
    type: revolute
    origin:
      xyz_m: [0.0, 0.1, 0.3]
      rpy_deg: [0.0, 45.0, 0.0]
    axis: [1.0, 1.0, 0.0]
    limits: {lower_deg: -0.25, upper_deg: 0.5}
    link:
      mass_kg: 0.6
      com_m: [0.0, 0.0, 0.1]
      inertia_kg_m2: [0.004, 0.004, 0.001, 0.0, 0.0, 0.0]
      segments:
      - from_m: [0, 0, 0]
        to_m: [0, 0, 0.2]
        section: {shape: ellipse, major_m: 0.08, minor_m: 0.05}
        drag:
          model: table
          sigma_deg: [0, 45, 90, 135]
          C: [0.4, 1.0, 1.6, 1.0]
          period_deg: 180
source: 'docs/examples: the general joint form (origin and axis instead of a DH row), as a URDF gives joints'
