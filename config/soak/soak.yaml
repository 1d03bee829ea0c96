# The soak's motion (scripts/soak, docs/soak.md): the demo's elbow flexion/extension (25 .. 125
# deg at 1.5 rad/s, a 3.66 s pendulum period), repeated for as long as a soak runs. Not in
# config/scenarios: the suites there run every scenario in full (tests/sim/human), and an hour of
# it would be an hour of test. scripts/soak copies this file beside config/scenarios/*.yaml in
# its run folder and sets `cycles` to cover the requested simulated time. Keys: docs/scenarios.md.
name: soak
description: Elbow flexion/extension repeated for a soak, 25 .. 125 deg, upper arm hanging
task: elbow_flexion
peak_speed: 1.5  # rad/s
center_deg: 75
amplitude_deg: 50
cycles: 1000     # 3660 s: one hour of simulated time and the lead-in (scripts/soak rewrites it)
subject: 1
