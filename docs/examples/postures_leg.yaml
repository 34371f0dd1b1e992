# A SCARA posture study that names its leg and leaves the quantity, the flow and the model at their defaults.
# Reference: docs/problem-files.md (`crabster-plan schema postures`).
kind: postures
name: postures_leg_example
robot: ../../problems/robots/scara_paper.yaml
leg: arm
velocities:
  - {name: unit_qd1, qd_rad_s: {q1: 1.0}}
sweeps:
  - name: q2_sweep
    axes:
      - {joint: q2, from_deg: 0, to_deg: 360, step_deg: 10}
    posture_deg: {q1: 0, q3: 0}
    velocities: [unit_qd1]
