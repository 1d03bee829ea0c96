#!/usr/bin/env bash
# exo-controller's bring-up against emulated drives (exo-drive-emu) on vcan0, each case a way it
# must refuse. Each must exit 1 with "REFUSED, no drive enabled: <node and reason>" on stderr
# (exo-controller's own output), and the candump capture must show that no drive was left in
# Operation enabled (the last TPDO1 statusword of every node that sent one):
#   1. node 5 does not boot (exo-drive-emu --nodes 1-4,6-9);
#   2. node 7 has the wrong device type (its EDS says 0x00020191, a CiA 401 I/O module);
#   3. node 4 is in Fault (exo-drive-emu --fault 4:2310@0.2, before the walk; fault reset is off);
#   4. every drive is fine but no F/T sensor answers (exo-drive-emu has none): its identity read
#      (serial number) is unanswered, which the bring-up judges once the drives are configured
#      and before the CiA 402 walk: no drive may ever report Operation enabled. (The drive cases
#      1..3 fail before that point, so their reasons are the drives'.)
# Heartbeat loss 5 s: User-Mode Linux on a loaded machine stalls processes (docs/controller.md).
# Run under scripts/vcan-run. Usage: bringup_refusals_vcan.sh EXO_CONTROLLER EXO_DRIVE_EMU SRC
set -uo pipefail
ctl=${1:?usage}; emu=${2:?usage}; src=${3:?usage}
work=$(mktemp -d /tmp/exo-ctl-bringup.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
fail=0

# The wrong device: node 7's EDS as a CiA 401 module, in a bus map only exo-drive-emu reads.
sed 's/^DefaultValue=0x00020192$/DefaultValue=0x00020191/' "$src/config/devices/cst_drive.eds" \
  > "$work/io_module.eds"
grep -q 0x00020191 "$work/io_module.eds" || { echo "FAIL: could not make the wrong EDS"; exit 1; }
sed -e "s#\.\./devices/cst_drive.eds#$src/config/devices/cst_drive.eds#" \
    -e "/joint: WR1/s#eds: [^,]*#eds: $work/io_module.eds#" \
    "$src/config/can/bus_map.yaml" > "$work/bus_map_wrong7.yaml"

# run CASE "needle" [drive-emu args...]
run() {
  local name=$1 needle=$2; shift 2
  candump -L vcan0 > "$work/$name.log" &
  local cap=$!
  pids+=($cap)
  "$emu" --can vcan0 "$@" 2> "$work/$name.emu" &
  local emupid=$!
  pids+=($emupid)
  sleep 0.3
  local rc=0
  local t0
  t0=$(date +%s.%N)
  "$ctl" --can vcan0 --heartbeat-timeout-ms 5000 --sdo-timeout-ms 3000 --cycles 10 > "$work/$name.out" \
    2> "$work/$name.err" || rc=$?
  local t1
  t1=$(date +%s.%N)
  sleep 0.2
  kill -TERM "$emupid" 2>/dev/null; wait "$emupid" 2>/dev/null
  kill -INT "$cap" 2>/dev/null; wait "$cap" 2>/dev/null
  local ok=1
  [ "$rc" -eq 1 ] || ok=0
  grep -qF "REFUSED, no drive enabled: $needle" "$work/$name.err" || ok=0
  # No drive left enabled: the last TPDO1 statusword of each node is not Operation enabled.
  local left
  left=$(/usr/bin/python3 - "$work/$name.log" <<'PY'
import sys
last = {}
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) != 3 or '#' not in p[2]:
        continue
    cob, data = p[2].split('#')
    if 0x181 <= int(cob, 16) <= 0x189 and len(data) >= 4:
        last[cob] = int(data[2:4] + data[0:2], 16)
print(' '.join(k for k, v in sorted(last.items()) if v & 0x6F == 0x27))
PY
)
  [ -z "$left" ] || ok=0
  if [ "$ok" -eq 1 ]; then
    printf 'ok   %-22s %5.1f s: %s\n' "$name" "$(echo "$t1 - $t0" | bc)" "$(grep REFUSED "$work/$name.err")"
  else
    echo "FAIL $name: exit $rc (expected 1), expected 'REFUSED, no drive enabled: $needle'"
    [ -z "$left" ] || echo "  still enabled at the end: TPDO1 $left"
    echo "--- exo-controller stdout:"; cat "$work/$name.out"; echo "--- stderr:"; cat "$work/$name.err"
    echo "--- exo-drive-emu:"; cat "$work/$name.emu"
    fail=1
  fi
}

run no-boot "node 5 (EL1): no boot-up" --nodes 1-4,6-9
run wrong-device-type "node 7 (WR1): device type 0x00020191 is not a CiA 402 drive" \
  --bus-map "$work/bus_map_wrong7.yaml"
run fault "node 4 (SH2): " --fault 4:2310@0.2
grep -q "Fault" "$work/fault.err" || { echo "FAIL fault: the reason does not say Fault"; fail=1; }
run no-sensor "sensor UA (ids 0x0F0/0x0F1/0x0F2): no answer to the identity read (serial number)"
# Case 4: refused before the walk: no drive ever reported Operation enabled, and every drive's
# last RPDO1 is disable voltage (the refusal's safe state).
n_enabled=$(grep -cE ' 18[1-9]#..1[23]' "$work/no-sensor.log" || true)
[ "$n_enabled" -eq 0 ] || { echo "FAIL no-sensor: $n_enabled TPDO1s report Operation enabled"; fail=1; }
for n in 1 2 3 4 5 6 7 8 9; do
  last=$(grep -E " 20$n#" "$work/no-sensor.log" | tail -1 | sed 's/.*#//')
  [ -z "$last" ] || [ "${last:0:4}" = "0000" ] ||
    { echo "FAIL no-sensor: node $n's last RPDO1 is '$last', not disable voltage"; fail=1; }
done
[ "$fail" -eq 0 ] || exit 1
echo "every refusal named the node or sensor; no drive left enabled"
