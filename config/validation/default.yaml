# exo-validate's requirements for the bench (docs/safety.md "Pre-donning validation
# (exo-validate)" states how each reaction is judged from the bus log). Each id traces to the
# docs/safety.md section that states the reaction; the bounds are those of section 3.3 with
# config/controller.yaml's N = max_missed_cycles = 2, counted in SYNCs from the fault's onset
# SYNC k0 = round(START / T) + 1 to the RPDO1 that carries the safe state (0 = in answer to
# SYNC k0 itself). The faults begin at 1.5 s (SYNC 121): the walk to Operation enabled and the
# tare are over by then. Master events come at 3.0 s (SYNC 241), so the controller command must
# run longer (the vcan test's: --cycles 320).
cycle_period_us: 12500
defaults:
  scenario: elbow_flexion@1.5
  seed: 3
requirements:
  - id: SR-1
    trace: docs/safety.md 3.3 (emergency)
    title: An EMCY from one drive quick-stops every drive in the same cycle
    fault: emcy=0x2310:EL2@1.5
    reaction:
      safe_state: quick_stop
      within_cycles: 0            # 3.3: emergency, 0 cycles
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0  # safety.velocity_limit_rad_s
      no_enable_until: end

  - id: SR-2
    trace: docs/safety.md 3.3 (drive timeout)
    title: A drive without TPDOs quick-stops every drive within N+1 cycles of its last TPDO1
    fault: no_tpdo:SH2@1.5+0.05   # TPDOs stop, heartbeat goes on: only the drive timeout sees it
    reaction:
      safe_state: quick_stop
      within_cycles: 2            # N+1 = 3 after the last TPDO1 (SYNC k0-1) = 2 after k0
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  - id: SR-3
    trace: docs/safety.md 3.3 (drive timeout, heartbeat lost)
    title: A silent drive (no frames, no heartbeat) quick-stops every drive within N+1 cycles
    fault: drive_silent:SH2@1.5+0.05
    reaction:
      safe_state: quick_stop
      within_cycles: 2            # N+1 = 3 after the last TPDO1 (SYNC k0-1) = 2 after k0
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  - id: SR-4
    trace: docs/safety.md 3.3 (sensor timeout)
    title: A silent F/T sensor brings the arm to hold with the drives enabled
    fault: sensor_silent:FA@1.5+0.05
    reaction:
      safe_state: hold
      within_cycles: 2            # N+1 = 3 after the last reading = 2 after k0
      hold_cycles: 40
      max_torque_per_mille_after: 1000   # the drives' rated torque (SC1's gravity is ~650)
      max_joint_speed_after: 5.0

  - id: SR-5
    trace: docs/safety.md 3.3 (bus off)
    title: A bus-off quick-stops every drive as soon as the bus is back
    fault: bus_off:vcan0@1.5+3
    reaction:
      safe_state: quick_stop
      within_cycles: 0            # no SYNC can pass while bus-off: the first RPDO1 after it
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  - id: SR-6
    trace: docs/safety.md 3.1 (shutdown request)
    title: SIGINT to the master brings every drive to quick stop, torque 0
    master: sigint@3.0
    reaction:
      safe_state: quick_stop
      within_cycles: 2            # 3.3 shutdown request: next Step; the signal lands mid-cycle
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  - id: SR-7
    trace: docs/safety.md "Master failure on the bench"
    title: When the master dies every drive leaves Operation enabled within the heartbeat timeout
    master: sigkill@3.0
    reaction:
      safe_state: quick_stop      # the drives' 0x6007 = 3 reaction, EMCY 0x8130
      within_ms: 6000             # heartbeat timeout 5000 ms under UML + 1000 ms scheduling
      max_torque_per_mille_after: 0

  - id: SR-8
    trace: docs/safety.md "Master failure on the bench"
    title: When the master dies every joint comes to a standstill and is held there
    master: sigkill@3.0
    reaction:
      safe_state: quick_stop      # the drives' own: 0x6007 = 3, 0x605A = 6 (brake, then hold)
      within_ms: 6000
      max_joint_speed_after: 0.05 # |velocity actual 0x606C| [rad/s], polled by SDO
      standstill_within_ms: 7000  # the heartbeat timeout (5000 ms) + the brake + UML slack

  # Fault kinds of issue 13 that this judge (the commanded safe state from the bus log) can
  # prove; the others have their cases in tests/faults/faults_vcan.sh (docs/safety.md "Fault
  # reaction requirements": drive_reboot needs a short frame timeout, rpdo_loss the drives'
  # EMCY after seconds, the sensor and person faults the controller's signal log).
  - id: SR-10
    trace: docs/safety.md "Fault reaction requirements" (TPDO delay)
    title: A drive whose TPDOs come 4 cycles late is timed out within N+1 cycles
    fault: tpdo_delay=4:SH2@1.5
    reaction:
      safe_state: quick_stop
      within_cycles: 2            # N+1 = 3 after its last TPDO1 on time (SYNC k0-1) = 2 after k0
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  - id: SR-12
    trace: docs/safety.md "Fault reaction requirements" (TPDO wrong length)
    title: A drive whose TPDOs are shorter than their mapping is timed out within N+1 cycles
    fault: tpdo_length=6:SH2@1.5+0.05
    reaction:
      safe_state: quick_stop
      within_cycles: 2
      max_torque_per_mille_after: 0
      max_joint_speed_after: 5.0
      no_enable_until: end

  # The drives on their own when the master cannot reach them (issue 13, item 2): judged on the
  # drives' EMCY and on exo-validate's SDO reads (by: drives), on the drives' wall clock. In
  # lock-step the bring-up sets both deadlines to the heartbeat timeout (5000 ms in the vcan
  # test: docs/controller.md --rpdo-timeout-ms). No excursion bound: for those 5 s the person
  # moves the arm under the last latched torque through the task's whole range (the report
  # gives the figure); in real-time pacing the deadlines are 50 ms and 300 ms.
  - id: SR-18
    trace: docs/safety.md "Master failure on the bench" (SYNC stops, heartbeat goes on)
    title: A master that stops SYNC but keeps its heartbeat and RPDOs is stopped by the drives
    fault: sync_loss:vcan0@1.5
    reaction:
      by: drives
      safe_state: quick_stop      # the SYNC deadline 0x2010 -> 0x6007 = 3, EMCY 0x8100
      emcy: 0x8100
      within_ms: 6000
      max_joint_speed_after: 0.05
      standstill_within_ms: 7000

  - id: SR-19
    trace: docs/safety.md "Master failure on the bench" (SYNC goes on, no RPDOs)
    title: A master that sends SYNC but no RPDOs is stopped by the drives' RPDO deadline
    fault: rpdo_loss:vcan0@1.5
    reaction:
      by: drives
      safe_state: quick_stop      # the RPDO1 deadline 0x1400:5 -> 0x6007 = 3, EMCY 0x8250
      emcy: 0x8250
      within_ms: 6000
      max_joint_speed_after: 0.05
      standstill_within_ms: 7000
