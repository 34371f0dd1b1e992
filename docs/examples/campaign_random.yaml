# A campaign with random sampling: each parameter gives a range instead of a list of values.
# Reference: docs/problem-files.md (`crabster-plan schema campaign`).
kind: campaign
name: campaign_random_example
base: ../../problems/rear_leg_swing.yaml
sampling: {random: {samples: 8, seed: 1}}
parameters:
  duration:
    key: task.duration_s
    values: {range: [1.5, 3.0]}
  current:
    key: fluid.current_m_s
    speed_m_s: {range: [0.0, 0.5]}
    bearing_deg: {range: [0.0, 360.0]}
