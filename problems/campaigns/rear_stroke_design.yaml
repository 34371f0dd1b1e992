# A design study of the rear leg's swimming stroke: the best mean thrust for 150 W of mean electrical power
# (thrust per watt) over the paddle's width (the roll link's flat segment) and the hip-yaw gear ratio.
kind: campaign
name: rear_stroke_design
description: "Rear-leg stroke: thrust per watt over paddle width x hip-yaw gear ratio"
base: ../stroke_rear_leg.yaml
sampling: grid
parameters:
  paddle_width_m:
    key: robot.legs.rear.joints.roll.link.segments.0.section.major_m
    values: [0.2, 0.3, 0.4]
  hip_gear_ratio:
    key: robot.legs.rear.joints.hip_yaw.actuator.gear_ratio
    values: [120, 160, 200]
case_outputs: {plots: false, retime: false}
summary:
  metrics: [thrust_per_power_N_W, mean_thrust_N, peak_torque_ratio]
  pareto: [mean_thrust_N, peak_torque_ratio]
