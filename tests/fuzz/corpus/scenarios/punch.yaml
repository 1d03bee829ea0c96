# Seed paper, speed experiment: a quick punch. The hand starts in a guard position near the chin
# and strikes 33 cm straight forward in 0.2 s (minimum jerk, peak 3.1 m/s), holds 0.1 s,
# returns in 0.4 s and rests 0.5 s; repeated for the duration. Keys: docs/scenarios.md.
name: punch
description: Fast punches forward from a guard position
task: punch
center_m: [0.22, -0.16, -0.05]
direction: [1, 0, 0]
distance_m: 0.33
strike_s: 0.2
hold_s: 0.1
retract_s: 0.4
rest_s: 0.5
duration_s: 6.0
subject: 1
