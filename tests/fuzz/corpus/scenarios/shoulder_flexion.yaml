# Seed paper, adaptability experiment (b): shoulder flexion/extension, five back-and-forth
# movements per speed. Keys: docs/scenarios.md.
name: shoulder_flexion
description: Shoulder flexion/extension (Sh. Fl./Ex.), -10 .. 80 deg, elbow at 20 deg
task: shoulder_flexion
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
center_deg: 35
amplitude_deg: 45
cycles: 5
subject: 1
