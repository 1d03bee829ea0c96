# exohil default bus map: the design brief's layout on one 1 Mbit/s bus.
# Loaded by exo::hil::LoadBusMap (hil/include/exo/hil/bus_map.hpp documents every key);
# equal to exo::hil::DefaultBusMap() (tests/hil/busmap_loader_test.cpp checks it).
#
# Drives: CiA 402 in CST, node ids 1..9 in joint order. Positions are encoder counts per MOTOR
# revolution (0x6064); joint angle = counts * 2 pi / (counts_per_rev * gear_ratio). Torques are
# per mille of rated_torque_mnm (0x6076, motor side); joint torque = motor torque * gear_ratio.
# Sensors: Robotous RFT, [command, response 1, response 2] ids; serial: what the sensor answers to
# the identity read (0x02), checked by the bring-up (a swapped cable is refused). On a real
# exoskeleton write each sensor's own serial number here.
# Several buses: declare them under `buses` and give each device its `bus`.

buses:
  - {name: vcan0, bitrate: 1000000}

pdos:
  # controlword, target torque; event_timer_ms: the drive's deadline (0x1400:5): no RPDO1 for
  # 50 ms = 4 cycles of 12.5 ms -> the drive's 0x6007 reaction (quick stop) and EMCY 0x8250.
  # Lock-step runs (CI under User-Mode Linux) override it: exo-controller --lock-step uses its
  # heartbeat timeout (at least the frame timeout + 2 periods) unless --rpdo-timeout-ms is given
  # (docs/controller.md); exo-bringup takes --rpdo-timeout-ms.
  rpdo1: {transmission: 1, map: [0x60400010, 0x60710010], event_timer_ms: 50}
  tpdo1: {transmission: 1, map: [0x60410010, 0x60640020, 0x60770010]}  # statusword, position, torque
  tpdo2: {transmission: 1, map: [0x606C0020]}                          # velocity actual

drives:
  - {joint: SC1, node: 1, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}
  - {joint: SC2, node: 2, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}
  - {joint: SH1, node: 3, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}
  - {joint: SH2, node: 4, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}
  - {joint: EL1, node: 5, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 200}
  - {joint: EL2, node: 6, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 200}
  - {joint: WR1, node: 7, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 50}
  - {joint: WR2, node: 8, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 50}
  - {joint: WR3, node: 9, bus: vcan0, eds: ../devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 50}

sensors:
  - {name: UA, profile: robotous-rft, bus: vcan0, ids: [0xF0, 0xF1, 0xF2], force_range_n: 50, torque_range_nm: 5, serial: EXOHIL-UA-0001}
  - {name: FA, profile: robotous-rft, bus: vcan0, ids: [0xE6, 0xE7, 0xE8], force_range_n: 50, torque_range_nm: 5, serial: EXOHIL-FA-0002}
  - {name: HA, profile: robotous-rft, bus: vcan0, ids: [0xEC, 0xED, 0xEE], force_range_n: 50, torque_range_nm: 5, serial: EXOHIL-HA-0003}
