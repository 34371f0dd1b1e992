# Drag-optimal postures of a CR6000 forward leg (6 DOF: walking leg and manipulator; issue 7): for unit
# velocity of each joint in turn, the standing posture (foot at the nominal height) with the least
# generalized drag torque |D(q, qd)| (eq. (20)); the worst case over all unit directions; a sweep and a map over hip
# pitch and knee; the posture that holds the leg with the least actuator torque in a current.
#   crabster-plan postures problems/postures/cr6000_forward_leg.yaml -o results/postures/cr6000_forward_leg
kind: leg_postures
name: cr6000_forward_leg
description: >
  CR6000 forward-left leg (hip yaw, hip pitch, knee, forearm roll, wrist pitch, gripper roll), standing: the
  foot (the gripper's end) stays at the nominal posture's height. Savings are against the nominal posture.
robot: ../robots/cr6000.yaml
leg: forward_left
model: {quadrature: {method: exact, n: 10}}
nominal_deg: {hip_yaw: 0, hip_pitch: 0, knee: -45, forearm_roll: 0, wrist_pitch: 0, gripper_roll: 0}
foot: {height: nominal, kind: equal}
velocity_cases: {unit_each: true}
searches:
  - {name: drag, quantity: drag_torque, seeds: {samples: 4096, best: 4, random: 4}}
  - {name: worst_drag, quantity: worst_drag, seeds: {samples: 512, best: 2, random: 2}}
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
currents:
  - name: holding
    quantity: holding_torque
    speeds_m_s: [0.0, 0.25, 0.5, 0.75, 1.0]
    from_deg: [0, 90]      # from ahead and from the left side
