# A planning problem with a free duration: the solver chooses it within [min_s, max_s], a time objective
# term, a via point placed by a fraction of the duration, a start given as a foot position (body frame) and
# a log-law current profile.
# Reference: docs/problem-files.md (`crabster-plan schema plan`).
name: plan_free_example
robot: ../../problems/robots/cr6000_rear_leg.yaml
fluid:
  current_m_s: [0.2, 0.0, 0.0]
  profile: {kind: log_law, reference_height_m: 1.0, roughness_m: 0.01}
task:
  start: {foot_m: [0.53, -0.45, -0.57]}
  via:
    - {q_deg: [0, 25, -45, 0], time_fraction: 0.5}
  goal: {q_deg: [40, 20, -40, 0]}
  duration: {min_s: 1.0, max_s: 4.0}
constraints:
  seabed: {z_m: -0.65}
objective:
  - {term: electrical_energy, weight: 1.0}
  - {term: time, weight: 10.0}
  - {term: acceleration, weight: 1.0e-3}
transcription: {scheme: trapezoidal, intervals: 20}
