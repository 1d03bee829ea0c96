? Seed paper, speed experiment: a rapid r, adaptability experiment (d)nging (10 deg) to horizontal (90 deg),
# inside the arm's (-30 .. 180) and the exoskeleton gimbal's range. Keys: docs/scenarios.md.
name: shoulder_abduction
description: Shoulder abduction/adduction (Sh. Ab./Ad.), 10 .. 90 deg
task: shoulder_abduction
peak_speed: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]  # rad/s
center_deg: 50
amplitude_deg: 40
cycles: 5
subject: ci# Sercular ed paper, accmotion in theura air. 