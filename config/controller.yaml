# exo-controller configuration (docs/controller.md documents every key; read by
# exo::controller::LoadControllerConfig, controller/include/exo/controller/runtime/
# controller_config.hpp). Paths are relative to this file's folder. Every key is optional (the
# values below are the defaults unless a comment says otherwise); unknown keys are errors
# naming the file, line and key.

bus_map: can/bus_map.yaml          # drives, sensors, buses, PDOs, scaling (docs/protocol.md)
exoskeleton: exoskeleton.yaml      # segment lengths of the exoskeleton URDF (the law's model)
law_config: controller_law.yaml    # gains of the control law (docs/control-law.md)
method: bas+fcm                    # ff | vmc | bas | fcm | bas+fcm (the paper's method)

cycle:
  period_us: 12500      # control cycle T [us], 100..255000; written to every drive's 0x60C2.
                        # 12500 = 80 Hz, the seed paper's rate (exo-sim's cycle_period_us too)
  pacing: lock-step     # lock-step: next SYNC as soon as every frame of the cycle is in and the
                        #   cycle is computed (simulation: deterministic, as fast as possible);
                        # real-time: SYNC every period from CLOCK_MONOTONIC (hardware)
  frame_timeout_ms: 100 # lock-step: longest wait for a cycle's frames [ms], 1..60000; then the
                        # cycle is computed with what came (the missing frames are counted)

master:
  node_id: 127          # the master's own node id for its heartbeat, 1..127
  heartbeat_ms: 100     # the master's heartbeat period [ms] (0 = none); the drives consume it

bringup:
  reset_communication: true   # NMT reset communication first, so every drive boots up again
  boot_timeout_ms: 3000       # longest wait for all boot-ups [ms]
  configure_timeout_ms: 10000 # longest wait for the SDO identification and configuration [ms]
  start_timeout_ms: 1000      # longest wait for the operational heartbeats after NMT start [ms]
  enable_timeout_ms: 2000     # longest wait for Operation enabled [ms]
  drive_heartbeat_ms: 100     # heartbeat period each drive produces (0x1017) [ms]
  heartbeat_timeout_ms: 300   # heartbeat loss, both ways (master consumer, drives' 0x1016) [ms];
                              # 0 = three producer periods. Under User-Mode Linux use seconds
                              # (--heartbeat-timeout-ms 5000): processes stall there
  # rpdo_timeout_ms: the drives' RPDO deadline 0x1400:5 [ms]; unset: the bus map's (lock-step:
  # the heartbeat timeout). sync_timeout_ms: their SYNC deadline 0x2010 [ms]; unset: the RPDO
  # deadline.
  quick_stop_option: 6        # 0x605A: 6 = brake, then stay in Quick stop active holding the
                              # joint (a master death leaves the arm held, not dropped); 2 =
                              # release at standstill (docs/safety.md "Master failure")
  sdo_timeout_ms: 500         # SDO response timeout [ms]
  allow_fault_reset: false    # reset a drive found in Fault; false = such a drive is refused
  sensor_start_cycles: 20     # cycles after the sensors' start command 0x0B within which every
                              # F/T sensor must have sent a reading, else the bring-up refuses

shutdown:               # at SIGINT/SIGTERM, the end of --duration, or a refused bring-up
  quick_stop_cycles: 40 # target torque 0 with quick stop 0x0002 for at most this many cycles
                        # (until no drive is in Operation enabled)
  disable_cycles: 20    # then disable voltage 0x0000 until every statusword confirms it (at most)

log:
  path: ""              # per-cycle signal log (CSV, docs/controller.md); "" = none; --log
                        # overrides (a --log path is relative to the working directory);
                        # relative to this file's folder, as the other paths here
  capacity: 4096        # records buffered between the cycle and the writer thread (>= 16);
                        # when full, rows are dropped and counted

# The signal chain (controller/include/exo/controller/signals/signal_chain.hpp documents the
# keys; docs/safety.md, "Signals").
signals:
  ft_cutoff_hz: 10.0                # F/T low-pass cutoff [Hz], 0 = off
  velocity_source: differentiated   # qd from 0x6064 (the paper's way) or `drive` (0x606C)
  velocity_cutoff_hz: 20.0          # low-pass on qd [Hz]
  acceleration_cutoff_hz: 10.0      # low-pass on qdd [Hz]
  tare_samples: 16                  # readings averaged for the sensor bias (0.2 s at 80 Hz)
  # The tare is taken with the straps unloaded (exo-sim: before straps.attach_s, the cuffs open
  # around the resting arm; on the real exoskeleton: before strapping in), the exoskeleton held
  # by its drives' gravity compensation: a reading of zero load plus the sensor's bias (the
  # cuff's own weight is not in the reading: docs/safety.md "The tare"). The stillness checks
  # are those of a still, unloaded sensor: noise 0.05 N SD and the quantum 0.02 N give a spread
  # of about 0.3 N over 16 readings.
  tare_max_force_spread_n: 1.0      # max - min of each force axis during the tare [N]
  tare_max_torque_spread_nm: 0.1    # max - min of each torque axis during the tare [N m]
  tare_max_joint_motion_rad: 0.02   # largest joint motion during the tare [rad]
  force_range_n: 50.0               # sensor force range [N]
  torque_range_nm: 5.0              # sensor torque range [N m]

# The safety supervisor (controller/include/exo/controller/safety/supervisor.hpp and
# docs/safety.md document the keys, the faults and their safe states).
safety:
  wall_margin_rad: 0.1              # virtual walls this far inside the URDF limits [rad]
  velocity_limit_rad_s: 5.0         # |qd| limit [rad/s] (min with the URDF's)
  torque_rate_limit_nm_per_s: 200   # |dtau/dt| limit [N m/s]
  max_missed_cycles: 2              # consecutive cycles without a frame tolerated (value held);
                                    # one more trips the supervisor
  stuck_cycles: 80                  # identical sensor readings for "stuck" (0 = off)
  force_range_n: 50.0               # sensor force range [N]
  torque_range_nm: 5.0              # sensor torque range [N m]
  hold_velocity_cycles: 40          # cycles in hold above the velocity limit before quick stop
  quick_stop_cycles: 80             # cycles in quick stop before disable voltage
