# Posture study of the reference paper's 3-link SCARA: generalized drag torque against posture
# (paper Sec. 4, Figs. 6-8). Run:  crabster-plan postures problems/scara_paper.yaml -o results/scara_paper
#
# Schema (crabster_plan/postures.py documents every key):
#   kind                postures: a posture study (read by crabster_plan.postures.load_problem)
#   robot, leg          the robot file (relative to this file) and, for a robot with several legs, the leg
#   quantity            what is swept: tau_fluid (torque the water exerts), tau_drag, tau_lift or D = -tau_fluid
#   flow_m_s            water velocity relative to the body, body frame [m/s]; default: the robot file's current
#   model               quadrature of the strip integral, speed smoothing, and quadratures to compare against
#   velocities          named joint-velocity cases, shared by the sweeps
#   sweeps              1-D sweeps (one axis) and 2-D maps (two axes); each evaluated in one batched call
#   paper               the paper's statements, checked against the computed features in summary.md
kind: postures
name: scara_paper
description: >
  Generalized drag torque of the paper's SCARA (Fig. 6: three links, a = 1, alpha = d = theta = 0) in still
  water, per unit rho C_D d, for unit velocity of each joint in turn, while one joint sweeps a full turn.
robot: robots/scara_paper.yaml
quantity: tau_fluid
flow_m_s: [0.0, 0.0, 0.0]   # Sec. 4: "the surrounding fluid is at rest"

model:
  quadrature: {method: exact, n: 10}   # closed-form strip integral for circular sections
  eps_m_s: 0.0                         # exact |v_n| (no smoothing): this is a check, not an NLP
  # The paper integrates with s equal strips (eq. (11)-(12)) and does not give s; these show how a coarse
  # strip count moves each checked feature.
  compare_quadratures:
    - {method: strips, n: 2}
    - {method: strips, n: 3}
    - {method: strips, n: 5}
    - {method: strips, n: 10}
    - {method: strips, n: 20}

velocities:   # in the paper's panel order (a), (b), (c)
  - {name: unit_qd3, label: "unit velocity in the 3rd joint", qd_rad_s: {q3: 1.0}}
  - {name: unit_qd2, label: "unit velocity in the 2nd joint", qd_rad_s: {q2: 1.0}}
  - {name: unit_qd1, label: "unit velocity in the 1st joint", qd_rad_s: {q1: 1.0}}

sweeps:
  - name: fig7
    title: "Fig. 7: drag torque of each joint wrt. angle of 3rd joint"
    axes:
      - {joint: q3, from_deg: 0, to_deg: 360, step_deg: 1}
    posture_deg: {q1: 0, q2: 0}
    velocities: [unit_qd3, unit_qd2, unit_qd1]
  - name: fig8
    title: "Fig. 8: drag torque of each joint wrt. angle of 2nd joint"
    axes:
      - {joint: q2, from_deg: 0, to_deg: 360, step_deg: 1}
    posture_deg: {q1: 0, q3: 0}
    velocities: [unit_qd3, unit_qd2, unit_qd1]
  # Both 1-D sweeps are lines of this map (q2 = 0 and q3 = 0); centred on 0 so that they cross mid-plot.
  - name: map_q2_q3
    title: "Drag torque over the (q2, q3) plane"
    axes:
      - {joint: q2, from_deg: -180, to_deg: 179, step_deg: 1}
      - {joint: q3, from_deg: -180, to_deg: 179, step_deg: 1}
    posture_deg: {q1: 0}
    velocities: [unit_qd3, unit_qd2, unit_qd1]
    plot: {velocity: unit_qd1, joints: [q1, q2], zero_of: q3}
    save_npz: false     # 9 MB of float64; true writes map_q2_q3.npz
    timing_repeats: 2   # time the batched call again once its buffers exist

paper:
  - statement: "Fig. 7(a): with unit velocity of the 3rd joint, the 3rd joint undergoes constant torque"
    sweep: fig7
    velocity: unit_qd3
    feature: constant
    joints: [q3]
    value: -0.125
    tolerance: 1.0e-9
    note: "-1/8 is the closed form -rho C_D d L^4 / 8 of one link turning about its end (MODEL.md §5)."
  - statement: "Fig. 7(a): the other joints take maximum torques in absolute value at full reach, q3 = 2 n pi"
    sweep: fig7
    velocity: unit_qd3
    feature: max_abs
    joints: [q1, q2]
    at_deg: 0
    tolerance_deg: 1
  - statement: "Fig. 7(c): with unit velocity of the 1st joint the torque on joint 3 reverses at about 100 deg"
    sweep: fig7
    velocity: unit_qd1
    feature: sign_change
    joints: [q3]
    at_deg: 100
    tolerance_deg: 10
    note: >
      The paper's text says "the angle of joint 1"; the swept joint of Fig. 7 is joint 3. With q2 = 0 the
      links 1 and 2 are one straight lever, so the normal speed along link 3 is 2 cos q3 + s (s from joint 3)
      and the drag moment about joint 3 vanishes where that profile's positive and negative parts balance.
  - statement: "Fig. 7(c): at that point |tau_1| and |tau_2| are least: a drag-optimal posture"
    sweep: fig7
    velocity: unit_qd1
    feature: min_abs
    joints: [q1, q2]
    at_deg: 100
    tolerance_deg: 10
  - statement: "Fig. 8(c): for joint 2 the same appears at q2 = 130 deg (reversal of tau_3)"
    sweep: fig8
    velocity: unit_qd1
    feature: sign_change
    joints: [q3]
    at_deg: 130
    tolerance_deg: 10
    note: >
      With q3 = 0 the links 2 and 3 are one straight link, so the normal speed along link 3 (s from joint 3)
      is 1 + cos q2 + s >= s >= 0 for unit velocity of joint 1 (1 + s for joint 2, s for joint 3): the drag
      on link 3 pushes one way only and tau_3 cannot reverse anywhere in Fig. 8. The 130 deg reversal exists with unit velocity of joint 2
      while q3 sweeps (Fig. 7(b)), where the normal speed along link 3 is cos q3 + s: the same balance as in
      Fig. 7(c) with lever 1 instead of 2. The sentence most likely refers to that case.
  - statement: "Fig. 8(c): at that point |tau_1| and |tau_2| are least"
    sweep: fig8
    velocity: unit_qd1
    feature: min_abs
    joints: [q1, q2]
    at_deg: 130
    tolerance_deg: 10
