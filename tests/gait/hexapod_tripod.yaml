# A small gait for the end-to-end tests: the test hexapod's tripod at 0.1 m/s into a 0.3 m/s head current on
# 12 intervals (one leg file: one compiled leg library).
kind: gait
name: hexapod_tripod
robot: hexapod.yaml
gait: {pattern: tripod}
period_s: 6.0
motion: {speed_m_s: 0.1}
current: {speed_m_s: 0.3, from_deg: 0}
seabed: {friction: 0.5, min_normal_force_N: 20}
constraints:
  swing: {clearance_m: 0.15}
objective: {cost_of_transport: 1.0, effort: 0.1}
baseline: true
transcription: {scheme: hermite_simpson, intervals: 12}
