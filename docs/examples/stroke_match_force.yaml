# A stroke that matches a mean force (given, on chosen components) in still water, with a free period.
# Reference: docs/problem-files.md (`crabster-plan schema stroke`).
kind: stroke
name: stroke_match_force_example
robot: ../../problems/robots/cr6000_rear_leg.yaml
legs:
  - name: rear
period: {min_s: 2.0, max_s: 4.0}
motion: {kind: still}
objective:
  kind: match_force
  components: [x, z]
  force_N: [50.0, 0.0, 20.0]
transcription: {intervals: 20}
