# Seed paper, adaptability experiment (a): elbow flexion/extension, a pendulum motion back and
# forth five times at each peak speed. q(t) = center - amplitude cos(w t), amplitude w = speed.
# Keys: docs/scenarios.md.
name: elbow_flexion
description: Elbow flexion/extension (El. Fl./Ex.), 25 .. 125 deg, upper arm hanging
task: elbow_flexion
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
center_deg: 75
amplitude_deg: 50
cycles: 5
subject: 1
