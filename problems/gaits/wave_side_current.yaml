# The CR6000 walking forward at 0.1 m/s (a 6 s cycle, 0.6 m stride) on a flat seabed in a 0.3 m/s current from
# the left, on a wave gait (one foot in swing at a time, five down, duty 5/6): the gait with the least
# electrical energy per metre, against the textbook tripod at the same speed and period. Run:
#   crabster-plan gait problems/gaits/wave_side_current.yaml -o results/gaits/wave_side_current
kind: gait
name: wave_side_current
description: >
  The CR6000 (six legs) walking forward at 0.1 m/s, 6 s cycle, wave pattern, in a 0.3 m/s current
  from the left: least cost of transport (with a little effort) against the textbook tripod.
robot: ../robots/cr6000.yaml
gait: {pattern: wave}
period_s: 6.0
motion: {speed_m_s: 0.1, heading_deg: 0}
current: {speed_m_s: 0.3, from_deg: 90}
body: {height_bounds_m: [0.6, 1.4], max_tilt_deg: 10, max_yaw_deg: 10}
nominal: {height_m: 1.0, reach_m: 1.05}
seabed: {friction: 0.5, min_normal_force_N: 20}
constraints:
  # a wave's swing is a sixth of the cycle (1 s): the feet leave and reach the bed's 5 cm band at 0.2 m/s
  swing: {clearance_m: 0.1, near_bed_speed: {band_m: 0.05, max_normal_speed_m_s: 0.2}}
  leg_clearance_m: 0.02
  foot_distance_m: 0.3
# the torque budget and the torque-speed envelope at 0.8 of the limits at the points: between them the torque
# is the exact model's, not a variable, and the 1 s swings run near the joints' no-load speed, where the
# envelope's ratio is steep (at 0.9 the fine grid found 1.05 x from ahead and 1.23 x from the left)
bounds: {torque_margin: 0.8}
objective: {cost_of_transport: 1.0, effort: 0.1}
baseline: true
# 18 intervals, a multiple of 6: each of the six swings starts and ends on an interval boundary
transcription: {scheme: hermite_simpson, intervals: 18}
# MUMPS's PORD ordering (nested dissection) of the KKT systems: with its automatic choice (AMF) IPOPT wandered
# for 400 iterations on the wave; with PORD the head-current wave converges in 92 (and each iteration is 2-3x
# faster). A wave that does not converge in 400 iterations is reported, not waited for.
solver: {ipopt: {max_iter: 400, mumps_pivot_order: 4}}
