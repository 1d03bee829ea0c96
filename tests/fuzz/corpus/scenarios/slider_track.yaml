# Seed paper, flexibility experiment: the hand moves a slider along a square track of 40 cm side
# with corners rounded to 10 cm, one lap in about 20 s. Here: a board in the frontal plane 35 cm
# in front of the SC joint, constant path speed (one lap = 20 s) after a 1 s ramp-in, stopping
# at the start point with a 1 s ramp-out. Keys: docs/scenarios.md.
name: slider_track
description: Slider along a 40 cm rounded square track (10 cm corners), one lap in 20 s
task: slider_track
center_m: [0.35, -0.20, -0.05]
plane: frontal
side_m: 0.40
corner_radius_m: 0.10
laps: 1
ramp_s: 1.0
duration_s: 21.0
subject: 1
# Donning placement and tightness: optional, read by the strap model (docs/scenarios.md).
# straps:
#   ua: {offset_mm: [0, 0, 5], offset_deg: [0, 0, 0]}
