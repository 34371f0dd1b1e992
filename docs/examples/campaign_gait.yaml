# A campaign of walking gaits: the CR6000's tripod in currents of three speeds from three bearings (a speed and a
# bearing on the gait's `current` block set its speed_m_s and from_deg: 0 from ahead, 90 from the left). The
# base's endurance bisection (several re-plans per case) is left out unless case_outputs ask for it.
# Reference: docs/problem-files.md (`crabster-plan schema campaign`).
kind: campaign
name: campaign_gait_example
description: the tripod's cost of transport, peak torque and friction usage against the current
base: ../../problems/gaits/tripod_head_current.yaml
parameters:
  current:
    key: current
    speed_m_s: [0.1, 0.2, 0.3]
    bearing_deg: [0, 90, 180]
case_outputs: {plots: false, endurance: false}
summary:
  metrics: [cost_of_transport_J_m, peak_torque_ratio, peak_friction_usage]
  pareto: [cost_of_transport_J_m, min_tipover_margin_m]
