# Drag-optimal postures of a CR6000 rear leg (issue 7): for unit velocity of each joint in turn, the posture
# with the least generalized drag torque |D(q, qd)| (eq. (20)) while the foot stays at its standing height;
# the worst case over all unit joint-velocity directions; sweeps over the hip pitch and knee; and the posture
# that holds the leg with the least actuator torque in a current.
#   crabster-plan postures problems/postures/cr6000_rear_leg.yaml -o results/postures/cr6000_rear_leg
kind: leg_postures
name: cr6000_rear_leg
description: >
  CR6000 rear-left leg (hip yaw, hip pitch, knee, roll with the flat 0.30 x 0.05 m paddle), standing: the
  foot stays at the nominal posture's height. Savings are against the nominal standing posture.
robot: ../robots/cr6000.yaml
leg: rear_left
model: {quadrature: {method: exact, n: 10}}
nominal_deg: {hip_yaw: 0, hip_pitch: 0, knee: -45, roll: 0}
foot: {height: nominal, kind: equal}
velocity_cases: {unit_each: true}
searches:
  - {name: drag, quantity: drag_torque, seeds: {samples: 4096, best: 4, random: 4}}
  - {name: worst_drag, quantity: worst_drag, seeds: {samples: 512, best: 3, random: 2}}
sweeps:
  - name: sweep_knee_qd_knee
    quantity: drag_torque
    velocity: unit_knee
    axes:
      - {joint: knee, from_deg: -120, to_deg: 60, step_deg: 0.5}
  - name: map_pitch_knee_qd_hip_yaw
    quantity: drag_torque
    velocity: unit_hip_yaw
    axes:
      - {joint: hip_pitch, from_deg: -45, to_deg: 90, step_deg: 1}
      - {joint: knee, from_deg: -120, to_deg: 60, step_deg: 1}
  - name: map_pitch_knee_qd_knee
    quantity: drag_torque
    velocity: unit_knee
    axes:
      - {joint: hip_pitch, from_deg: -45, to_deg: 90, step_deg: 1}
      - {joint: knee, from_deg: -120, to_deg: 60, step_deg: 1}
currents:
  - name: holding
    quantity: holding_torque
    speeds_m_s: [0.0, 0.25, 0.5, 0.75, 1.0]
    from_deg: [0, 90]      # from ahead and from the left side
