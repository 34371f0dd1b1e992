# Swimming stroke of one CR6000 rear leg (4 DOF, roll joint feathering the paddle tibia).
# The leg swims as if on a body moving steadily at 0.2 m/s along the leg base's y axis (the direction the
# hip yaw sweeps the leg); the stroke maximises the mean thrust along +y for a mean electrical power budget,
# within the actuators' torque and speed limits, keeping every leg point 0.1 m above the seabed.
# The initial guess sweeps the hip yaw only, with the paddle held edge-on (q4 = 0): feathering is left to
# the optimiser to discover.
kind: stroke
name: rear_leg_stroke
description: "One rear leg, max mean thrust for 150 W mean electrical power, swimming at 0.2 m/s"
robot: robots/cr6000_rear_leg.yaml
legs:
  - name: rear
period: {period_s: 3.0}
motion: {kind: prescribed, speed_m_s: 0.2}
objective:
  kind: max_thrust
  direction: [0, 1, 0]
  power_budget_W: 150
constraints:
  seabed:
    z_m: -1.2
    clearance_m: 0.1
guess:
  rear: {centre_deg: [0, 0, 0, 0], amplitude_deg: [25, 0, 0, 0], phase_deg: [0, 0, 0, 0]}
bounds: {speed_margin: 0.99}
transcription: {scheme: hermite_simpson, intervals: 60}
