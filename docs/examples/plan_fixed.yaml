# A planning problem (no kind key) with the optional keys the shipped problems leave out: a leg named, the
# fluid with a power-law current profile, a via point at a fixed time, a foot-position goal, tighter speed
# and torque bounds, the radau scheme with its degree, the NLP's quadrature. Reference: docs/problem-files.md
# (`crabster-plan schema plan`). Validated by tests/io/test_reference.py; an example of the keys, not a tuned
# problem: `crabster-plan solve` solves it (20 radau intervals, about 10 s) but the torque of hip_yaw between
# the collocation points then exceeds its bound, so the result is exported as UNVERIFIED.
name: plan_fixed_example
description: "Rear leg: back posture to a foot position, through a via posture at 1 s"
robot: ../../problems/robots/cr6000_rear_leg.yaml
leg: rear
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.3, 0.0, 0.0]         # world frame, at the profile's reference height
  profile: {kind: power_law, reference_height_m: 1.0, exponent: 0.142857}
body: {rpy_deg: [0, 5, 0], gravity_m_s2: 9.81}
task:
  start: {q_deg: [-40, 20, -40, 0]}
  via:
    - {q_deg: [0, 25, -45, 0], time_s: 1.0}
  goal: {foot_m: [0.53, 0.45, -0.57]}   # body frame; solved for a posture within the limits
  rest_to_rest: true
  duration_s: 2.0
bounds:
  joint_limits: true
  actuator_limits: true
  torque_margin: 0.9
  velocity_deg_s: [60, 60, 60, 90]       # tighter than the robot file's, one per joint
  torque_N_m: [400, 400, 300, 100]
constraints:
  seabed: {z_m: -0.65, clearance_m: 0.05, points: foot}
objective:
  - {term: drag_energy, weight: 1.0}
  - {term: effort, weight: 1.0e-4}
transcription: {scheme: radau, degree: 3, intervals: 20}
solver:
  smoothing_eps_m_s: 0.01
  quadrature: {method: gauss, n: 3}
  ipopt: {max_iter: 500}
verify: {state_drift_deg: 0.5, drift_horizon_s: 0.1, limit_tolerance: 0.001, samples_per_interval: 8}
output: {dt_s: 0.01}
