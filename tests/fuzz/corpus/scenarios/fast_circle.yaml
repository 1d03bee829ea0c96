# Seed paper, speed experiment: a rapid circular motion in the air. A 30 cm circle in the
# frontal plane, five laps at constant speed (1.18 m/s) between 0.5 s ramps. Keys:
# docs/scenarios.md.
name: fast_circle
description: Fast circles in the air, 30 cm diameter, five laps in 4 s
task: fast_circle
center_m: [0.35, -0.20, 0.0]
plane: frontal
side_m: 0.30   # diameter
laps: 5
ramp_s: 0.5
duration_s: 4.5
subject: 1
