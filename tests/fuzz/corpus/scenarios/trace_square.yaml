# Seed paper, accuracy experiment: trace a square along a reference with a pencil within 15 s,
# starting at the bottom-left corner. Each side is a minimum-jerk rest-to-rest stroke with a
# 0.3 s pause at every corner. Keys: docs/scenarios.md.
name: trace_square
description: Trace a 20 cm square on a table within 15 s
task: trace_square
center_m: [0.30, -0.15, -0.25]
plane: horizontal
side_m: 0.20
laps: 1
pause_s: 0.3
duration_s: 15.0
subject: 1
