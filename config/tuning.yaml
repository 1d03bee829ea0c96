# One procedure for every method's force-feedback gains (issue 17 item 1; scripts/tune-gains,
# docs/control-law.md "Tuning: one procedure for every method"). For each method and each joint
# group (`groups:`) one scalar k multiplies the method's feedback gains (`methods:`) on the
# group's joints, the other groups' feedback off; on the strapped simulated person (the real
# exo-sim and exo-controller in lock-step over vcan: the 10 Hz filter, the one-cycle delay, the
# soft shoulder, the trial's donning) k is raised until the loop is unstable on any of `tasks:`,
# the boundary found by bisection, and k_c / margin bounds every group of every method alike;
# below the bounds the performance term (`candidates:`) chooses one fraction of them for the
# method's groups together, which must run stable on every task.

margin: 2.0          # gain margin [-]: bound = critical k / margin (6 dB, for every method)
resolution: 0.1      # bisection stops when (unstable k - stable k) <= resolution x unstable k [-]
start: 0.4           # first k tried; doubled until a run is unstable [-] (every group was stable at 0.4 in the first searches)
max_k: 12.8          # largest k tried; a method still stable there is reported as such [-]
# The boundary is not sharp: near it the loop is marginal and gains a few per cent apart go
# either way (ff's shoulder group, 2026-12-24: 2.1, 2.2 and 2.4 tripped, 2.244 did not). So the
# check of the committed gains (scripts/tune-gains --check) asks for stability at
# margin x k x (1 - check_band) and instability at margin x k x (1 + check_band), a band wider
# than that marginal region, rather than at the bisection's resolution.
check_band: 0.25     # [-]

# The performance term: a gain margin is a bound, not an optimum (at the shoulder, gains near the
# bound ring against the soft shoulder rather than remove load: docs/control-law.md "Tuned
# again"). For each group, the gains candidates x (k_c / margin) run alone on every task and the
# group's gain is the smallest whose strap load (the three cuffs' true strap force RMS summed,
# over the run without feedback, averaged over the tasks) is within selection_tolerance of the
# lowest: on a flat stretch the lower gain, with more margin, and a choice that does not flip on
# a few per cent between machines.
candidates: [0.25, 0.5, 0.75, 1.0]   # fractions of k_c / margin [-]
selection_tolerance: 0.02            # [-]

# A run is unstable when the supervisor trips (exit 3), or when the strap force oscillates: the
# RMS of any cuff's true strap force (exo-sim's strap_<S>_fx..fz, the norm) above the band of the
# person's own motion (the residual of a centred moving average over `smoothing_s`: a 0.2 s
# window passes little below 2.5 Hz, the tasks and the motor noise are below 1.5 Hz and 5 Hz)
# is above max(oscillation_ratio x the same run's at k = 0, oscillation_floor_n).
instability:
  smoothing_s: 0.2
  oscillation_ratio: 3.0
  oscillation_floor_n: 1.0

# The tasks of the experiments the gains serve: target-oriented (the slider lap, flexibility and
# fatigue) and joint-oriented (a pendulum motion of adaptability) at their speeds, each with the
# subject and trial of its row. Seconds: the task's first seconds run (after hold and lead-in).
# The last is a stiff wearer: the same elbow flexion with the person co-contracting, joint
# stiffness and viscosity 5 x (exo-sim's human.joint_impedance_scale at the top of its range;
# co-contraction raises the elbow's stiffness up to about 4 x, docs/scenarios.md): force
# feedback against a stiffer arm has less room, so the gains must hold for the stiffest wearer
# exo-sim has (docs/control-law.md "Tuning"; 3 x until 2026-12-25).
tasks:
  - {scenario: slider_track, subject: 1, trial: 1, seconds: 8}
  - {scenario: elbow_flexion@1.5, subject: 1, trial: 1, seconds: 5}
  - {scenario: elbow_flexion@1.5, subject: 1, trial: 1, seconds: 5, joint_impedance_scale: 5}

# The joints that share one k. A uniform k on all nine joints is limited by the light wrist (its
# velocity limit tripped first in every unstable run of a uniform search, 2026-12-24), which
# would hold the shoulder and elbow, where the paper's major forces are, far below their own
# limits.
groups:
  shoulder: [SC1, SC2, SH1, SH2]
  elbow: [EL1, EL2]
  wrist: [WR1, WR2, WR3]

# k multiplies `reference` (per joint, chain order) into each listed key of
# config/controller_law.yaml; the tuned value is written back there by `scripts/tune-gains
# --write`. bas+fcm has gains of its own (bas_fcm:), both scaled by the one k.
methods:
  ff:
    ff.gain: [1, 1, 1, 1, 1, 1, 1, 1, 1]
  bas:
    bas.gain: [1, 1, 1, 1, 1, 1, 1, 1, 1]
  fcm:
    fcm.gain: [1, 1, 1, 1, 1, 1, 1, 1, 1]
  bas+fcm:
    bas_fcm.bas_gain: [1, 1, 1, 1, 1, 1, 1, 1, 1]
    bas_fcm.fcm_gain: [1, 1, 1, 1, 1, 1, 1, 1, 1]
  vmc:
    vmc.inertia_reduction: [1, 1, 1, 1, 1, 1, 1, 1, 1]   # rho: the share of M qdd_hat the drives carry
