# A gait with the optional keys the shipped gaits leave out: the walking legs named, a duty factor and a phase
# per leg (three pairs of legs swinging in turn, four feet down at every instant), a free period, a stride
# instead of a speed, walking sideways (heading 90 deg) in a current from 45 deg with a power-law profile, every
# objective term, the joint bounds' margins, the solver and verification blocks. Reference:
# docs/problem-files.md (`crabster-plan schema gait`).
kind: gait
name: gait_options_example
description: "The CR6000 walking sideways 0.5 m per cycle, pairs of legs in turn, in a sheared current"
robot: ../../problems/robots/cr6000.yaml
legs: [forward_left, forward_right, middle_left, middle_right, rear_left, rear_right]
gait:
  legs:
    forward_left: {duty: 0.6666666666666666, phase: 0}
    rear_right: {duty: 2/3, phase: 0}
    middle_left: {duty: 2/3, phase: 1/3}
    forward_right: {duty: 2/3, phase: 1/3}
    rear_left: {duty: 2/3, phase: 2/3}
    middle_right: {duty: 2/3, phase: 2/3}
period: {min_s: 4.0, max_s: 10.0}
motion: {stride_m: 0.5, heading_deg: 90}
current: {speed_m_s: 0.2, from_deg: 45}
fluid:
  density_kg_m3: 1025.0
  profile: {kind: power_law, reference_height_m: 1.0, exponent: 0.142857}
body: {height_bounds_m: [0.7, 1.3], max_tilt_deg: 8, max_yaw_deg: 5}
nominal: {height_m: 0.9, reach_m: 1.1}
seabed: {friction: 0.6, min_normal_force_N: 15}
constraints:
  swing: {clearance_m: 0.12, near_bed_speed: {band_m: 0.08, max_normal_speed_m_s: 0.05}}
  leg_clearance_m: 0.03
  body: {clearance_m: 0.05}
  foot_distance_m: 0.25
bounds: {torque_margin: 0.95, speed_margin: 0.95}
objective: {cost_of_transport: 1.0, drag_power: 0.2, friction: 0.1, effort: 0.05}
baseline: false
endurance: {max_speed_m_s: 1.0, tolerance_m_s: 0.05}
transcription: {scheme: trapezoidal, intervals: 12}
solver:
  smoothing_eps_m_s: 0.01
  quadrature: {method: gauss, n: 3}
  ipopt: {max_iter: 500}
verify: {limit_tolerance: 0.001, samples_per_interval: 8}
