# A stroke with the optional keys the shipped strokes leave out: cost of transport at a prescribed speed
# with the thrust it must give, a current with a power-law profile, the body attitude, the retiming grid,
# the solver and verification blocks. Reference: docs/problem-files.md (`crabster-plan schema stroke`).
kind: stroke
name: stroke_options_example
description: "One rear leg swimming at 0.2 m/s, least energy per metre for 100 N"
robot: ../../problems/robots/cr6000_rear_leg.yaml
fluid:
  density_kg_m3: 1025.0
  current_m_s: [0.1, 0.0, 0.0]
  profile: {kind: power_law, reference_height_m: 1.0}
body: {rpy_deg: [0, 0, 0], gravity_m_s2: 9.81}
legs:
  - name: rear
period_s: 3.0
motion: {kind: prescribed, speed_m_s: 0.2}
objective:
  kind: cost_of_transport
  direction: [1, 0, 0]
  required_thrust_N: 100.0
  power_budget_W: 300.0
bounds: {torque_margin: 0.95, speed_margin: 0.99}
constraints:
  seabed: {z_m: -0.65, clearance_m: 0.05}
guess:
  rear: {centre_deg: [0, 20, -40, 0], amplitude_deg: [20, 0, 0, 0], phase_deg: [0, 0, 0, 0]}
transcription: {scheme: trapezoidal, intervals: 20}
solver:
  smoothing_eps_m_s: 0.01
  quadrature: {method: gauss, n: 3}
  ipopt: {max_iter: 300}
verify: {limit_tolerance: 0.001, samples_per_interval: 8}
retime: {gridpoints: 600}
