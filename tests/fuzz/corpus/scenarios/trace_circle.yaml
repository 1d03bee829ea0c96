# Seed paper, accuracy experiment: trace a circle along a reference with a pencil within 15 s.
# Here a 20 cm circle on a table 25 cm below the SC joint, one trace with 1 s ramps. Keys:
# docs/scenarios.md.
name: trace_circle
description: Trace a 20 cm circle on a table within 15 s
task: trace_circle
center_m: [0.30, -0.15, -0.25]
plane: horizontal
side_m: 0.20   # diameter
laps: 1
ramp_s: 1.0
duration_s: 15.0
subject: 1
