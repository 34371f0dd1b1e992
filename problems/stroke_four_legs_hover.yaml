# The CR6000 cruising at a prescribed 0.15 m/s with its middle and rear legs (16 joints), the period free in
# [1.5, 4] s: the stroke must deliver, on average over the period, the body's drag at that speed forward
# (24.2 N; 1/2 rho C_D A U^2 of the robot's body block) and 300 N upward -- the robot trimmed with its
# adjustable buoyancy (MODEL.md §10) to 300 N heavy in water instead of the file's 983 N -- with the least
# electrical energy. Without force_N the target would be the drag plus the full weight in water.
# Metachronal coupling: the rear pair a quarter period after the middle pair; left and right mirrored.
kind: stroke
name: four_legs_hover
description: "Middle and rear legs at 0.15 m/s: mean force = body drag + 300 N lift, least energy, free period"
robot: robots/cr6000.yaml
legs:
  - name: middle_left
  - {name: middle_right, follows: middle_left, phase: 0.0, signs: [-1, 1, 1, -1]}
  - {name: rear_left, follows: middle_left, phase: 0.25}
  - {name: rear_right, follows: middle_left, phase: 0.25, signs: [-1, 1, 1, -1]}
period: {min_s: 1.5, max_s: 4.0}
motion: {kind: prescribed, speed_m_s: 0.15}
objective:
  kind: match_force
  direction: [1, 0, 0]
  force_N: [24.2156, 0, 300]
  components: [x, z]  # the mirrored pairs cancel the lateral force exactly: matching y would be degenerate
# the NLP holds joint speeds to 98 % of their limits at and between its points, so that the interpolated stroke
# stays inside 100 % everywhere (checked on a fine grid by the verification)
bounds: {speed_margin: 0.98}
constraints:
  body: {clearance_m: 0.05}   # every leg point from the femur on stays 5 cm outside the body's 2.4 x 2.0 x 1.0 m box
  seabed:
    z_m: -1.8
    clearance_m: 0.3
guess:
  middle_left: {centre_deg: [0, 0, 0, 0], amplitude_deg: [25, 0, 0, 0], phase_deg: [0, 0, 0, 0]}
transcription: {scheme: hermite_simpson, intervals: 32}
