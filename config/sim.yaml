# exo-sim configuration (docs/simulator.md documents every key; sim/include/exo/sim/devices/
# sim_config.hpp reads it). Paths are relative to this file's folder. Every key is optional.

paths:
  bus_map: can/bus_map.yaml        # drives, sensors, buses (docs/protocol.md)
  exoskeleton: exoskeleton.yaml    # segment lengths of the exoskeleton URDF
  subjects: subjects.yaml          # the generated human arms
  scenarios: scenarios             # one file per motion (docs/scenarios.md)

# Physics advanced per SYNC [us]; the master's 0x60C2 should say the same (exo-sim warns when a
# started drive's 0x60C2 differs). 12500 = 80 Hz, the seed paper's rate.
cycle_period_us: 12500

# Master loss (docs/simulator.md "Master loss"): when no SYNC came for this many cycle periods
# (16 = 200 ms at 80 Hz, below the drives' 300 ms heartbeat timeout), the physics runs on its
# own clock in real time, so the drives' own reactions act on a moving arm. 0 = never.
master_loss_periods: 16

physics:
  max_sub_step_s: 0.001   # the sub-step is cycle / ceil(cycle / this): 12.5 ms -> 13 x 0.96 ms
  friction: true          # drive friction (static, Coulomb, viscous, Stribeck)
  joint_limits: true      # hard stops at the URDF limits
  solver_iterations: 100  # Gauss-Seidel sweeps at most when pivoting does not settle (friction + stops)

human:
  enabled: true           # false: the exoskeleton alone (sensors read zero wrench + noise)
  hold_s: 0.5             # rest in the donning pose first [s]
  lead_in_s: 1.0          # minimum-jerk move to the task's start pose [s]
  feedforward_scale: 1.0  # the person's internal model of their arm (1 = exact)
  # The person leads target-oriented tasks with the hand (docs/scenarios.md "Human motor
  # model"): hand impedance about the task's hand target, every axis; 0 and 0 = the joint-space
  # tracker of before issue 17.
  hand_stiffness_n_per_m: 300  # [N/m], in [0, 2000]
  hand_damping_ns_per_m: 10    # [N s/m], in [0, 100]
  # Co-contraction: the person's joint stiffness and viscosity times this, in [0.2, 5]; the
  # gain tuning's stiff wearer (config/tuning.yaml) runs at 3.
  joint_impedance_scale: 1

# The donning phase (docs/simulator.md "Donning"): the person's arm rests in the open cuffs and
# the straps carry no load until attach_s, so the controller's F/T tare (done about 0.36 s into
# the run, the drives holding the exoskeleton still) measures zero load; then the straps close
# where the cuffs are and their wrench ramps in (smoothstep) over engage_s, within the person's
# hold (hold_s). attach_s = engage_s = 0: strapped from the start.
straps:
  attach_s: 0.45          # [s], in [0, 3600]
  engage_s: 0.1           # [s], in [0, 10]

sensors:
  rate_hz: 1000                                     # sample-and-hold rate
  noise_std: [0.05, 0.05, 0.05, 0.002, 0.002, 0.002]  # [N, N, N, N m, N m, N m]
  bias: [0, 0, 0, 0, 0, 0]
  seed: 1                                           # --seed overrides

drives:
  sdo_timeout_ms: 1000    # segmented SDO transfer idle timeout (abort 0x05040000)
  # I²t over-current protection (docs/simulator.md "Drive over-current"): a drive carries
  # c x rated current forever and its max torque 0x6072 for peak_time_s, then faults with EMCY
  # 0x2310. With the EDS's 0x6072 = 1000 (= rated, m = c) it cannot trip.
  overload_continuous_ratio: 1.0
  overload_peak_time_s: 1.0  # 0 = off
  # Holding brakes (docs/simulator.md "Holding brake"): every joint's spring-applied brake, of
  # its torque limit, holds it while its drive is not enabled (before the CiA 402 walk, after a
  # fault); released at the SYNC that finds the drive in Operation enabled. false = the joints
  # coast when unpowered.
  holding_brake: true

report:
  period_s: 1.0           # bus-load report on stderr

# Faults injected on demand, in simulated seconds (docs/simulator.md "Fault injection");
# exo-sim --fault adds to these. KIND[=CODE]:TARGET@START[+DURATION], e.g.
#   faults: ["emcy=0x2310:EL2@2.5", "no_heartbeat:SH1@4+0.5", "sensor_stuck:UA@3+1",
#            "bus_off:vcan0@6+0.2"]
faults: []

# Mixed HIL (docs/simulator.md "Mixed HIL"): drives of the bus map that a real drive on the same
# bus plays (joint names or node ids). exo-sim does not emulate them and moves their simulated
# joints from the real drives' TPDOs (position, velocity). exo-sim --hardware adds to these.
hardware_drives: []

# One trial's own variation, used only with exo-sim --trial-seed N (docs/simulator.md "Trials"):
# drawn reproducibly from N, written to the ground truth's header. Without a trial seed the
# donning is nominal (the scenario's straps) and the person has no motor noise.
trial:
  donning:
    # Per cuff (UA, FA, HA) and cuff axis (x along the segment, y anterior, z lateral): SD of the
    # donning offset added to the strap's offset, normal, truncated at 2 SD. Cuff misalignment
    # after donning is of the order of 1 cm and some degrees: 5 mm / 3 deg SD put 95 % of the
    # trials within 1 cm / 6 deg per axis.
    offset_mm_std: [5, 5, 5]     # [mm], each in [0, 25]
    offset_deg_std: [3, 3, 3]    # [deg], each in [0, 15] (rotation vector components)
    # Strap tightness factor per cuff, uniform in [lo, hi]: multiplies the strap's stiffness
    # and damping (both translational and rotational); tightness varies with the person and
    # the donning.
    tightness: [0.7, 1.3]
  motor_noise:
    # Signal-dependent motor noise (Harris and Wolpert 1998): per joint RMS torque
    # base_nm + signal_fraction x |tau|, shape a sum of `sines` sines of frequencies uniform in
    # band_hz and random phases, unit RMS (a function of simulated time only).
    base_nm: 0.05          # [N m], in [0, 1]
    signal_fraction: 0.05  # [-], in [0, 0.5]
    band_hz: [0.5, 5.0]    # [Hz], within [0.01, 50]
    sines: 8               # per joint, 1 .. 16
