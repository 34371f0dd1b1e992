# Free swimming of the whole CR6000 with its four 4-DOF legs (16 joints): the body's surge speed is a state,
# so stroke and speed come out together (m_eff dU/dt = leg thrust - body drag, periodic U).
# Coupling: middle_right mirrors middle_left (rowing pair, the lateral forces cancel); the rear pair does
# the same half a period later, so the middle and rear pairs alternate.
# Objective: least electrical energy per metre (cost of transport) at a mean speed of 0.25 m/s.
# The body flies 1.8 m above the seabed; every leg point keeps 0.3 m clearance and, within 0.3 m of it,
# moves vertically at most 0.2 m/s (so as not to stir the sediment).
kind: stroke
name: four_legs_surge
description: "Middle and rear legs, free surge, min cost of transport at 0.25 m/s"
robot: robots/cr6000.yaml
legs:
  - name: middle_left
  - {name: middle_right, follows: middle_left, phase: 0.0, signs: [-1, 1, 1, -1]}
  - {name: rear_left, follows: middle_left, phase: 0.5}
  - {name: rear_right, follows: middle_left, phase: 0.5, signs: [-1, 1, 1, -1]}
period: {period_s: 3.0}
motion: {kind: surge, initial_speed_m_s: 0.25}
objective:
  kind: cost_of_transport
  mean_speed_m_s: 0.25
constraints:
  body: {clearance_m: 0.05}   # every leg point from the femur on stays 5 cm outside the body's 2.4 x 2.0 x 1.0 m box
  seabed:
    z_m: -1.8
    clearance_m: 0.3
    near_bed_speed: {band_m: 0.3, max_normal_speed_m_s: 0.2}
guess:
  middle_left: {centre_deg: [0, 0, 0, 0], amplitude_deg: [25, 0, 0, 0], phase_deg: [0, 0, 0, 0]}
transcription: {scheme: hermite_simpson, intervals: 40}
