# A stance study in a current with a log-law profile over the seabed (the fluid block of a stance file
# holds only the profile: each case gives its current). Reference: docs/problem-files.md
# (`crabster-plan schema stance`).
kind: stance
name: stance_profile_example
robot: ../../problems/robots/cr6000.yaml
cases:
  - {name: ahead, speed_m_s: 0.5, from_deg: 0}
fluid:
  profile: {kind: log_law, reference_height_m: 1.0, roughness_m: 0.01}
