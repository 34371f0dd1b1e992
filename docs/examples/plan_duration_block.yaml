# The fixed duration written as a block (the spelling stroke files use for their period).
name: plan_duration_block_example
robot: ../../problems/robots/cr6000_rear_leg.yaml
task:
  start: {q_deg: [-40, 20, -40, 0]}
  goal: {q_deg: [40, 20, -40, 0]}
  duration: {duration_s: 2.0}
objective:
  - {term: effort, weight: 1.0}
transcription: {intervals: 10}
