# A leg posture study with the optional keys the shipped ones leave out: velocity cases listed by hand, a
# numeric foot height, a search over chosen cases with a joint held fixed and its own flow, a sweep from a
# given posture. Reference: docs/problem-files.md (`crabster-plan schema leg_postures`).
kind: leg_postures
name: leg_postures_options_example
robot: ../../problems/robots/cr6000_rear_leg.yaml
nominal_deg: {hip_yaw: 0, hip_pitch: 20, knee: -40, roll: 0}
foot: {height: -0.57, kind: min}
velocities:
  - {name: swing, label: "hip yaw at 1 rad/s", qd_rad_s: {hip_yaw: 1.0}}
  - {name: lift, qd_rad_s: {hip_pitch: 0.5, knee: -0.5}}
searches:
  - name: least_drag
    quantity: drag_torque
    velocities: [swing, lift]
    seeds: {samples: 64, best: 2, random: 1}
    fixed_deg: {roll: 0}
    foot: true
    flow_m_s: [0.2, 0.0, 0.0]
sweeps:
  - name: knee_sweep
    quantity: drag_torque
    velocity: swing
    axes:
      - {joint: knee, from_deg: -120, to_deg: 60, step_deg: 5}
    posture_deg: {hip_pitch: 10}
    flow_m_s: [0.0, 0.0, 0.0]
currents:
  - {name: holding, quantity: holding_ratio, speeds_m_s: [0.5], from_deg: [0, 90], foot: false}
