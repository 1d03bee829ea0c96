# Seed paper, adaptability experiment (f): the full arm outward swing, shoulder external
# rotation together with abduction (both joints at the peak speed, in phase, one amplitude),
# elbow at 90 deg: abduction 10 .. 90, rotation 30 int .. 50 ext (the centres are the task's
# defaults, sim/src/human_task.cpp). Keys: docs/scenarios.md.
name: arm_outward_swing
description: Full arm outward swing (Sh. IR./ER. with Sh. Ab./Ad.), abduction 10 .. 90 deg
task: arm_outward_swing
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
amplitude_deg: 40
cycles: 5
subject: 1
