# Seed paper, adaptability experiment (c): shoulder internal/external rotation with the elbow at
# 90 deg, five back-and-forth movements per speed. Keys: docs/scenarios.md.
name: shoulder_rotation
description: Shoulder internal/external rotation (Sh. IR./ER.), 45 ext .. 45 int deg
task: shoulder_rotation
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
center_deg: 0
amplitude_deg: 45
cycles: 5
subject: 1
