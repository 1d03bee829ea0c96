# Seed paper, adaptability experiment (e): the full arm lift, elbow flexion/extension together
# with shoulder flexion/extension (both joints at the peak speed, in phase). Keys:
# docs/scenarios.md.
name: arm_lift
description: Full arm lift (El. Fl./Ex. with Sh. Fl./Ex.), shoulder 0 .. 70, elbow 15 .. 85 deg
task: arm_lift
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
amplitude_deg: 35
cycles: 5
subject: 1
