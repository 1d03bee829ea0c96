# exo-controller control law (controller/include/exo/controller/law/). docs/control-law.md
# documents every key, its unit, and how each default was chosen. Every key is required.
# Per-joint lists are in chain order: SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3.

classification:
  redundant_gain: 0.0        # factor on the RC T_x^s, T_x^e [-]; 0 = the paper's F_a vectors

feedforward:                 # tau_com = s_M M qdd_hat + s_h h + s_g g + s_f (f(qd) + breakaway)
  inertia_scale: 0.05        # s_M [-], [0, 0.1]: on M qdd_hat = tau_applied + J^T w - h - g - f,
                             # the wrench-balance acceleration; half the closed loop's bound
  coriolis_scale: 1.0        # s_h [-]
  gravity_scale: 1.0         # s_g [-]
  friction_scale: 1.0        # s_f [-]

friction:                    # smoothed Stribeck model per joint (matches config/sim.yaml drives)
  coulomb: [1.2, 0.8, 0.8, 0.8, 0.36, 0.36, 0.166, 0.066, 0.066]          # f_c [N m]
  stiction: [1.8, 1.2, 1.2, 1.2, 0.54, 0.54, 0.249, 0.099, 0.099]          # f_s [N m]
  stribeck_velocity: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]  # v_s [rad/s]
  smoothing_velocity: [0.03, 0.05, 0.04, 0.04, 0.4, 0.12, 0.5, 0.5, 1.3]  # a [rad/s]
  viscous: [0.12, 0.08, 0.08, 0.08, 0.036, 0.036, 0.0166, 0.0066, 0.0066]  # b [N m s/rad]
  # Breakaway assistance near v = 0, in the direction the person pushes (docs "Stiction"):
  # beta sat(tau_h / tau_on) exp(-|v / v_s|) max(0, f_s - |f(v)|)
  breakaway_fraction: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]       # beta [-], [0, 1]
  breakaway_torque: [1.8, 1.2, 1.2, 1.2, 0.54, 0.54, 0.249, 0.099, 0.099]  # tau_on [N m], (0, 20]

ff:                          # FF baseline: decoupled J^T F at each cuff
  gain: [0.131, 0.131, 0.131, 0.131, 0.263, 0.263, 0.11, 0.11, 0.11]   # [N m per N m]

bas:                         # binding alignment strategy (Strategy 1)
  f_max:                     # saturation of the major forces [F_y, F_z] [N]
    ua: [30.0, 30.0]
    fa: [25.0, 25.0]
    ha: [15.0, 15.0]
  gain: [0.119, 0.119, 0.119, 0.119, 0.0907, 0.0907, 0.156, 0.156, 0.156]   # on J^T F_a [N m per N m]

fcm:                         # full-arm coordination with intention distinction (Strategy 2)
  threshold:                 # joint-movement thresholds of [F_y, F_z] [N]
    ua: [3.0, 3.0]
    fa: [3.0, 3.0]
    ha: [2.0, 2.0]
  f_mc_c:                    # coordination parameters F_mc_c (normalise a = |F_mc| / |F_mc_c|) [N]
    ua: [10.0, 10.0]
    fa: [8.0, 8.0]
    ha: [5.0, 5.0]
  lambda_elbow: 1.0          # lambda_c^e [-]
  lambda_wrist: 1.0          # lambda_c^w [-]
  gain: [0.206, 0.206, 0.206, 0.206, 0.132, 0.132, 0.312, 0.312, 0.312]   # on tau_FCM [N m per N m]

bas_fcm:                     # bas+fcm: both strategies, with gains of their own (tuned together)
  bas_gain: [0.157, 0.157, 0.157, 0.157, 0.0845, 0.0845, 0.181, 0.181, 0.181]   # on J^T F_a [N m per N m]
  fcm_gain: [0.157, 0.157, 0.157, 0.157, 0.0845, 0.0845, 0.181, 0.181, 0.181]   # on tau_FCM [N m per N m]

vmc:                         # virtual mass control (zimmermann2020iros): rho .* (M qdd_hat) + h + g + f
  # apparent inertia (1 - rho) M; rho [-] in [0, 0.9]
  inertia_reduction: [0.103, 0.103, 0.103, 0.103, 0.157, 0.157, 0.132, 0.132, 0.132]

# The force-feedback gains above (ff, bas, fcm, bas_fcm and vmc's rho) are written by
# scripts/tune-gains --write (one procedure for every method, docs/control-law.md "Tuning"),
# which records its run in config/tuned_gains.json; the ctest exo_tuning_check_vcan checks that
# they are what the procedure gives. Change them by rerunning it, not by hand.
