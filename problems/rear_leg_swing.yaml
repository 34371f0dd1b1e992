# A CR6000 rear leg swinging forward between two postures in a fixed time, drag-optimally.
# The common keys of a planning problem; every key (type, unit, default, meaning) is in docs/problem-files.md
# (`crabster-plan schema plan`, README "Problem files"); docs/examples/plan_*.yaml use the others (via, foot_m,
# a free duration, limit overrides, radau's degree, the NLP's quadrature).
name: rear_leg_swing
description: "Rear-leg swing from a back to a forward posture in 2 s, minimum energy taken by the water"
robot: robots/cr6000_rear_leg.yaml
fluid: {density_kg_m3: 1025.0, current_m_s: [0.0, 0.0, 0.0]}
body: {rpy_deg: [0, 0, 0]}           # level body: gravity along -z of the body frame
task:
  start: {q_deg: [-40, 20, -40, 0]}
  goal: {q_deg: [40, 20, -40, 0]}
  rest_to_rest: true
  duration_s: 2.0
# torque_margin: the NLP holds the torques to 90 % of the actuator limits at its points, so that the
# interpolated trajectory stays inside 100 % between them (checked on a fine grid by the verification)
bounds: {joint_limits: true, actuator_limits: true, torque_margin: 0.9}
constraints:
  # keep every leg point 5 cm above the seabed plane (body frame z), so the leg does not stir the sediment
  seabed: {z_m: -0.65, clearance_m: 0.05, points: all}
# Drag energy alone has bang-bang optima (accelerate at the torque limit, coast); a small effort term makes
# the optimum smooth and costs about 1.5 % of drag energy.
objective:
  - {term: drag_energy, weight: 1.0}
  - {term: effort, weight: 1.0e-4}
transcription: {scheme: hermite_simpson, intervals: 50}
solver:
  smoothing_eps_m_s: 0.01
  ipopt: {max_iter: 500}
verify: {state_drift_deg: 0.5, drift_horizon_s: 0.1, limit_tolerance: 0.001, samples_per_interval: 8}
output: {dt_s: 0.01}
