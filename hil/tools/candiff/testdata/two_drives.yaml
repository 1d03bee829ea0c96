# The bus map of the exo-candiff CLI tests: the elbow's two drives (nodes 5 and 6, as in
# config/can/bus_map.yaml) with the default PDO layout.
buses:
  - {name: vcan0, bitrate: 1000000}
pdos:
  rpdo1: {transmission: 1, map: [0x60400010, 0x60710010]}
  tpdo1: {transmission: 1, map: [0x60410010, 0x60640020, 0x60770010]}
drives:
  - {joint: EL1, node: 5, bus: vcan0, eds: ../../../../config/devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 200}
  - {joint: EL2, node: 6, bus: vcan0, eds: ../../../../config/devices/cst_drive.eds, counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 200}
