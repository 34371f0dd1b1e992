# A ripple gait (each side a wave from back to front, the two sides half a cycle apart) with the fixed period
# spelled as a block, a log-law current profile over the seabed and the defaults elsewhere: 42 collocation
# intervals (the least multiple of 6 from 40 on: the ripple's touchdowns fall on sixths of the cycle).
kind: gait
name: gait_period_block_example
robot: ../../problems/robots/cr6000.yaml
gait: {pattern: ripple}
period: {period_s: 6.0}
motion: {speed_m_s: 0.1}
current: {speed_m_s: 0.3}
fluid:
  profile: {kind: log_law, reference_height_m: 1.0, roughness_m: 0.01}
