# exo-controller control law (controller/include/exo/controller/law/). docs/control-law.md
# documents every key, its unit, and how each default was chosen. Every key is required.
# Per-joint lists are in chain order: SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3.

classification:
  redundant_gain: 0.0        # factor on the RC T_x^s, T_x^e [-]; 0 = the paper's F_a vectors

feedforward:                 # tau_com = s_M M qdd + s_h h + s_g g + s_f f(qd)
  inertia_scale: 0.0         # s_M [-]: delayed qdd feed-forward = negative damping (docs)
  coriolis_scale: 1.0        # s_h [-]
  gravity_scale: 1.0         # s_g [-]
  friction_scale: 1.0        # s_f [-]

friction:                    # smoothed Stribeck model per joint (matches config/sim.yaml drives)
  coulomb: [1.2, 0.8, 0.8, 0.8, 0.36, 0.36, 0.166, 0.066, 0.066]          # f_c [N m]
  stiction: [1.8, 1.2, 1.2, 1.2, 0.54, 0.54, 0.249, 0.099, 0.099]          # f_s [N m]
  stribeck_velocity: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]  # v_s [rad/s]
  smoothing_velocity: [0.03, 0.05, 0.04, 0.04, 0.4, 0.12, 0.5, 0.5, 1.3]  # a [rad/s]
  viscous: [0.12, 0.08, 0.08, 0.08, 0.036, 0.036, 0.0166, 0.0066, 0.0066]  # b [N m s/rad]

ff:                          # FF baseline: decoupled J^T F at each cuff
  gain: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]   # [N m per N m]

bas:                         # binding alignment strategy (Strategy 1)
  f_max:                     # saturation of the major forces [F_y, F_z] [N]
    ua: [30.0, 30.0]
    fa: [25.0, 25.0]
    ha: [15.0, 15.0]
  gain: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]   # on J^T F_a [N m per N m]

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
  gain: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]   # on tau_FCM [N m per N m]

bas_fcm:                     # bas+fcm: both strategies, with gains of their own (tuned together)
  bas_gain: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]   # on J^T F_a [N m per N m]
  fcm_gain: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]   # on tau_FCM [N m per N m]

vmc:                         # virtual-mass admittance
  virtual_inertia: [0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.01, 0.01, 0.01]   # I_v [kg m^2]
  virtual_damping: [2.0, 2.0, 2.0, 2.0, 0.5, 0.5, 0.05, 0.05, 0.05]   # D_v [N m s/rad]
  tracking_gain: [3.0, 3.0, 3.0, 3.0, 0.6, 0.6, 0.06, 0.03, 0.03]      # K [N m s/rad]
  max_velocity: [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0]         # |qd_v| limit [rad/s]
