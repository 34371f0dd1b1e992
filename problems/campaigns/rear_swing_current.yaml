# How the rear-leg swing's drag-optimal motion and its energy change with a steady current: 6 speeds x 8
# bearings (the bearing from the body's +x towards +y). At zero speed every bearing is the same problem,
# so the 48 parameter sets are 41 cases.
kind: campaign
name: rear_swing_current
description: "Rear-leg swing (README's main job) in a current of 0-0.5 m/s from 8 bearings"
base: ../rear_leg_swing.yaml
sampling: grid
parameters:
  current:
    key: fluid.current_m_s
    speed_m_s: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    bearing_deg: [0, 45, 90, 135, 180, 225, 270, 315]
case_outputs: {plots: false, retime: true}
summary:
  metrics: [drag_energy_J, electrical_energy_J, peak_torque_ratio]
  pareto: [drag_energy_J, electrical_energy_J]
