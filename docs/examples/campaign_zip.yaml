# A campaign with zip sampling (the i-th values of every parameter together), a robot-file parameter and a
# warm start along an axis. Reference: docs/problem-files.md (`crabster-plan schema campaign`).
kind: campaign
name: campaign_zip_example
base: ../../problems/rear_leg_swing.yaml
sampling: zip
parameters:
  duration:
    key: task.duration_s
    values: [1.5, 2.0, 2.5]
  gear:
    key: robot.legs.rear.joints.hip_yaw.actuator.gear_ratio
    values: [100, 120, 160]
warm_start: duration
case_outputs: {plots: false, retime: false}
summary:
  metrics: [drag_energy_J, electrical_energy_J]
