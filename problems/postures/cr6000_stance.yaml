# The whole CR6000 standing in a current (issue 7; the CR200's "posture control to endure tidal current"):
# all legs' postures, the body's height and attitude, with the foot forces balancing the hydrodynamic load on
# body and legs and the weight in water. Run:
#   crabster-plan postures problems/postures/cr6000_stance.yaml -o results/postures/cr6000_stance
kind: stance
name: cr6000_stance
description: >
  The whole CR6000 (six legs, 2.4 x 2.0 x 1.0 m body, about 983 N heavy in water) on a level seabed in a
  0.5 m/s current from ahead and from the side: the stance with the largest tip-over margin, and a sweep of
  20 current conditions for the least drag force, each against the nominal standing stance.
robot: ../robots/cr6000.yaml
nominal: {height_m: 1.0, reach_m: 1.05}
friction: 0.5
torque_margin: 1.0
min_normal_force_N: 10.0
bounds: {height_m: [0.6, 1.4], roll_deg: 15, pitch_deg: 15, body_clearance_m: 0.1}
cases:
  - {name: ahead_tipover, speed_m_s: 0.5, from_deg: 0, objective: tipover_margin}
  - {name: side_tipover, speed_m_s: 0.5, from_deg: 90, objective: tipover_margin}
  - {name: ahead_friction, speed_m_s: 0.5, from_deg: 0, objective: friction_usage}
  - {name: side_friction, speed_m_s: 0.5, from_deg: 90, objective: friction_usage}
sweep:
  objective: drag_force
  speeds_m_s: [0.1, 0.2, 0.3, 0.4, 0.5]
  from_deg: [0, 45, 90, 180]
# the strongest current the nominal and the optimised stance stand in, from ahead and from the side
endurance: {from_deg: [0, 90], max_speed_m_s: 3.0, tolerance_m_s: 0.005}
# standing stances over a grid of body height and foot reach (feet on the seabed by inverse kinematics, no
# optimisation): friction usage and tip-over margin in 0.5 m/s from the side
grids:
  - name: grid_height_reach_friction
    speed_m_s: 0.5
    from_deg: 90
    quantity: friction_usage
    axes:
      - {parameter: height_m, from: 0.7, to: 1.3, step: 0.05}
      - {parameter: reach_m, from: 0.8, to: 1.5, step: 0.05}
  - name: grid_height_reach_tipover
    speed_m_s: 0.5
    from_deg: 90
    quantity: tipover_margin
    axes:
      - {parameter: height_m, from: 0.7, to: 1.3, step: 0.05}
      - {parameter: reach_m, from: 0.8, to: 1.5, step: 0.05}
  - name: grid_pitch_friction_ahead
    speed_m_s: 0.5
    from_deg: 0
    quantity: friction_usage
    axes:
      - {parameter: pitch_deg, from: -15, to: 15, step: 1}
