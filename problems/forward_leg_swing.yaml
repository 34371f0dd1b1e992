# A CR6000 forward leg (6 DOF) swinging forward and reaching out in a fixed time, drag-optimally,
# with its gripper turned and the wrist pitched on the way. Keys as in rear_leg_swing.yaml.
name: forward_leg_swing
description: "Forward-leg swing with reach: 6 joints move together in 2.5 s, minimum energy taken by the water"
robot: robots/cr6000_forward_leg.yaml
fluid: {density_kg_m3: 1025.0, current_m_s: [0.0, 0.0, 0.0]}
body: {rpy_deg: [0, 0, 0]}
task:
  start: {q_deg: [-35, 15, -45, 0, 0, 0]}
  goal: {q_deg: [35, 35, -70, 60, 30, 90]}
  rest_to_rest: true
  duration_s: 2.5
bounds: {joint_limits: true, actuator_limits: true, torque_margin: 0.9}
constraints:
  seabed: {z_m: -0.75, clearance_m: 0.05, points: all}
objective:
  - {term: drag_energy, weight: 1.0}
  - {term: effort, weight: 1.0e-4}
transcription: {scheme: hermite_simpson, intervals: 100}
solver:
  smoothing_eps_m_s: 0.01
  ipopt: {max_iter: 500}
verify: {state_drift_deg: 0.5, drift_horizon_s: 0.1, limit_tolerance: 0.001, samples_per_interval: 8}
output: {dt_s: 0.01}
