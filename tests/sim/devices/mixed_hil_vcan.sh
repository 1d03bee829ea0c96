#!/usr/bin/env bash
# Mixed HIL over vcan (docs/simulator.md "Mixed HIL"): exo-sim with WR3 (node 9) marked hardware,
# exo-drive-emu playing that one drive as a separate process (its position holds: it has no
# plant), exo-controller in lock-step over all nine (elbow_flexion@1.5, 300 cycles). Checked:
#   - the controller completes its run (exit 0, no supervisor fault) and every node, the real
#     one included, reached Operation enabled (TPDO1 statuswords in candump -L);
#   - exo-sim emulated eight drives and sent nothing of node 9's (node 9 boots as often as node 1:
#     power-on and the bring-up's reset, from exo-drive-emu alone; exo-sim's summary counts node
#     9's TPDOs read, two per SYNC);
#   - the simulated WR3 followed the real drive: its ground truth stays at exo-drive-emu's
#     position (0 counts) within 1e-3 rad, where an all-simulated run moves WR3 to 0.1 rad.
# Runs inside scripts/vcan-run (label vcan).
# Usage: mixed_hil_vcan.sh EXO_SIM EXO_DRIVE_EMU EXO_CONTROLLER SOURCE_DIR
set -uo pipefail
sim=${1:?usage} emu=${2:?usage} ctl=${3:?usage} src=${4:?usage}
work=$(mktemp -d /tmp/exo-mixed.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
cd "$src" || exit 2

candump -L -r 8388608 vcan0 > "$work/live.log" &
pids+=($!)
"$sim" --config config/sim.yaml --scenario elbow_flexion@1.5 --can vcan0 --seed 3 --hardware WR3 \
  --log-truth "$work/truth.csv" 2> "$work/sim.err" &
simpid=$!
pids+=($simpid)
for ((i = 0; i < 600; i++)); do
  grep -q '^exo-sim: scenario' "$work/sim.err" && break
  kill -0 "$simpid" 2>/dev/null || break
  sleep 0.1
done
grep -q 'node 9 WR3 is played by hardware' "$work/sim.err" ||
  { echo "FAIL: exo-sim did not take WR3 as hardware"; cat "$work/sim.err"; exit 1; }
"$emu" --can vcan0 --bus-map config/can/bus_map.yaml --nodes 9 2> "$work/emu.err" &
emupid=$!
pids+=($emupid)
sleep 0.5
rc=0
"$ctl" --config config/controller.yaml --can vcan0 --method bas+fcm --lock-step --cycles 300 \
  --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
  > "$work/ctl.out" 2> "$work/ctl.err" || rc=$?
sleep 0.2
kill -INT "$simpid" "$emupid"
wait "$simpid"; wait "$emupid"
sleep 0.2
kill -INT "${pids[0]}" 2>/dev/null; wait "${pids[0]}" 2>/dev/null
pids=()
fail=0
if [ "$rc" -ne 0 ]; then
  echo "FAIL: exo-controller exit $rc"; tail -5 "$work/ctl.out" "$work/ctl.err"; fail=1
fi
grep -E 'summary: supervisor faults 0' "$work/ctl.out" > /dev/null ||
  { echo "FAIL: supervisor faults:"; grep summary "$work/ctl.out"; fail=1; }
grep -E '^  node 9 WR3: hardware' "$work/sim.err" || { echo "FAIL: no hardware line"; fail=1; }
/usr/bin/python3 - "$work/live.log" "$work/truth.csv" "$work/sim.err" <<'PY' || fail=1
import re, sys
log, truth, simerr = sys.argv[1:4]
enabled = set(); syncs = 0; bootups = {}
for line in open(log):
    p = line.split()
    if len(p) != 3 or '#' not in p[2]:
        continue
    cid, data = p[2].split('#')
    cid = int(cid, 16)
    if cid == 0x080:
        syncs += 1
    if 0x701 <= cid <= 0x709 and data == '00':
        bootups[cid - 0x700] = bootups.get(cid - 0x700, 0) + 1
    if 0x181 <= cid <= 0x189 and len(data) >= 4:
        sw = int(data[2:4] + data[0:2], 16)
        if sw & 0x6F == 0x27:
            enabled.add(cid - 0x180)
bad = 0
if enabled != set(range(1, 10)):
    print(f"FAIL: nodes that reached Operation enabled: {sorted(enabled)}"); bad += 1
# One source per node: power-on and the bring-up's NMT reset communication, as many for node 9
# (exo-drive-emu alone) as for node 1 (exo-sim); exo-sim's own for node 9 would double them.
if bootups.get(9, 0) != bootups.get(1, 0):
    print(f"FAIL: boot-ups of node 9: {bootups.get(9, 0)}, of node 1: {bootups.get(1, 0)}"); bad += 1
m = re.search(r'node 9 WR3: hardware \(not emulated\): TPDOs read (\d+)', open(simerr).read())
read = int(m.group(1)) if m else 0
if read < 2 * syncs - 8:
    print(f"FAIL: exo-sim read {read} of node 9's TPDOs for {syncs} SYNCs"); bad += 1
lines = [l for l in open(truth) if not l.startswith('#')]
head = lines[0].strip().split(',')
cq, cs = head.index('exo_q_WR3'), head.index('cycles_since_sync')
rows = [l.strip().split(',') for l in lines[1:]]
rows = [r for r in rows if r[cs] == '0']
worst = max(abs(float(r[cq])) for r in rows)
if worst > 1e-3:
    print(f"FAIL: the simulated WR3 left the real drive's position 0 by {worst:.4f} rad"); bad += 1
print(f"{syncs} SYNCs; nodes enabled {sorted(enabled)}; exo-sim read {read} TPDOs of node 9; "
      f"WR3 in the ground truth within {worst:.2e} rad of the real drive's position")
sys.exit(1 if bad else 0)
PY
[ "$fail" -eq 0 ] && echo PASS || { echo "--- exo-sim:"; tail -20 "$work/sim.err"; echo FAIL; exit 1; }
