#!/usr/bin/env bash
# exo-sim on real SocketCAN (vcan0), brought up by a real CANopen master (exo-bringup: boot-up,
# identity, SDO configuration, PDO remap, NMT start, CiA 402 walk to Operation enabled, a hold,
# disable). Checks, from can-utils' candump -L capture:
#   - exo-bringup exits 0 (every drive reached Operation enabled and was disabled again);
#   - the i-th TPDO1 (0x180 + n) and TPDO2 (0x280 + n) of every drive n = 1..9 comes after the
#     i-th SYNC, and there are exactly as many as SYNCs (one answer per SYNC, none missing);
#   - after a cansend start command to the UA sensor (0F0#0B...), both its response frames
#     (0F1, 0F2) follow every SYNC;
#   - exo-sim stops on SIGINT with status 0, its ground truth has one row per SYNC, and stderr
#     carries the per-second bus-load report;
#   - the state it saved at the end (--save-state) starts a second exo-sim (--load-state) at the
#     same simulated time, and a damaged state file is refused with exit 2 naming its line.
# Heartbeat timeouts are 1.5 s: User-Mode Linux on a loaded machine stalls processes.
# Run under scripts/vcan-run. Usage: sim_bringup_vcan.sh EXO_SIM EXO_BRINGUP SOURCE_DIR
set -euo pipefail
sim=${1:?usage}; bringup=${2:?usage}; src=${3:?usage}
work=$(mktemp -d /tmp/exo-sim-vcan.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT

candump -L -r 8388608 vcan0 > "$work/live.log" &
pids+=($!)
sleep 0.3
"$sim" --config "$src/config/sim.yaml" --scenario elbow_flexion@1.5 --can vcan0 --seed 3 \
  --log-truth "$work/truth.csv" --save-state "$work/state.yaml" 2> "$work/sim.err" &
simpid=$!
pids+=($simpid)

# Wait (up to 60 s: building the scene takes a few seconds under UML) for node 9's boot-up.
for ((i = 0; i < 600; i++)); do
  grep -q ' 709#00$' "$work/live.log" && break
  kill -0 "$simpid" 2>/dev/null || { echo "FAIL: exo-sim exited early"; cat "$work/sim.err"; exit 1; }
  sleep 0.1
done
grep -q ' 709#00$' "$work/live.log" || { echo "FAIL: no boot-up of node 9"; cat "$work/sim.err"; exit 1; }
echo "exo-sim booted its drives: $(grep -c ' 70[1-9]#00$' "$work/live.log") boot-up frames"

cansend vcan0 0F0#0B00000000000000   # UA sensor: start continuous output
# 5 s heartbeat loss: under User-Mode Linux on a loaded machine exo-sim was seen stalled for 1.8 s
# (real-time factor 0.15), which tripped 1.5 s. The bench default (300 ms) is for real hardware.
if ! "$bringup" --can vcan0 --bus-map "$src/config/can/bus_map.yaml" --heartbeat-timeout-ms 5000 \
  --rpdo-timeout-ms 5000 --hold 1.5 > "$work/bringup.out" 2>&1; then
  echo "FAIL: exo-bringup refused"; cat "$work/bringup.out"; echo "--- exo-sim:"; cat "$work/sim.err"
  exit 1
fi
grep -E "all drives in Operation enabled|drives disabled" "$work/bringup.out"
sleep 0.3
kill -INT "$simpid"
rc=0; wait "$simpid" || rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: exo-sim exit status $rc after SIGINT"; cat "$work/sim.err"; exit 1; }
sleep 0.2
kill -INT "${pids[0]}" 2>/dev/null || true
wait "${pids[0]}" 2>/dev/null || true   # candump flushes its output as it exits

grep -q "stopped by signal 2" "$work/sim.err" || { echo "FAIL: no clean stop"; cat "$work/sim.err"; exit 1; }
grep -E "vcan0: load .* of 1000000 bit/s" "$work/sim.err" | tail -2
grep -q "vcan0: load" "$work/sim.err" || { echo "FAIL: no bus-load report"; cat "$work/sim.err"; exit 1; }

/usr/bin/python3 - "$work/live.log" "$work/truth.csv" <<'PY'
import sys
log, truth = sys.argv[1], sys.argv[2]
frames = []
for line in open(log):
    parts = line.split()
    if len(parts) == 3 and '#' in parts[2]:
        frames.append(int(parts[2].split('#')[0], 16))
syncs = [i for i, f in enumerate(frames) if f == 0x080]
if not syncs:
    sys.exit("FAIL: no SYNC on the bus")
bad = 0
def check(cob, label):
    global bad
    pos = [i for i, f in enumerate(frames) if f == cob]
    if len(pos) != len(syncs):
        print(f"FAIL: {label}: {len(pos)} frames for {len(syncs)} SYNCs"); bad += 1; return
    late = [k for k, (s, p) in enumerate(zip(syncs, pos)) if p < s]
    if late:
        print(f"FAIL: {label}: answer {late[0] + 1} before its SYNC"); bad += 1
for n in range(1, 10):
    check(0x180 + n, f"TPDO1 node {n}")
    check(0x280 + n, f"TPDO2 node {n}")
check(0x0F1, "UA sensor response 1")
check(0x0F2, "UA sensor response 2")
# Rows of cycles closed by SYNC (cycles_since_sync 0); after exo-bringup exits the physics runs
# on exo-sim's own clock (master loss) until SIGINT: those rows follow with cycles_since_sync > 0.
lines = [l for l in open(truth) if not l.startswith('#')]
col = lines[0].strip().split(',').index('cycles_since_sync')
rows = [l for l in lines[1:] if l.split(',')[col] == '0']
lost = len(lines) - 1 - len(rows)
if len(rows) != len(syncs):
    print(f"FAIL: ground truth has {len(rows)} rows for {len(syncs)} SYNCs"); bad += 1
if lost == 0:
    print("FAIL: no ground-truth row of the physics after the master stopped (master loss)"); bad += 1
if bad:
    sys.exit(1)
print(f"{len(syncs)} SYNCs, each answered by TPDO1 and TPDO2 of all 9 drives and both UA sensor "
      f"frames; {len(frames)} frames captured; ground truth {len(rows)} rows, then {lost} "
      f"after the master stopped")
PY

# The saved state starts a second run where the first stopped.
saved=$(sed -n 's/.*state saved to .* at simulated time \([0-9.]*\) s.*/\1/p' "$work/sim.err")
[ -n "$saved" ] || { echo "FAIL: no state saved"; cat "$work/sim.err"; exit 1; }
"$sim" --config "$src/config/sim.yaml" --scenario elbow_flexion@1.5 --can vcan0 --seed 3 \
  --load-state "$work/state.yaml" --duration 0.5 2> "$work/sim2.err" || {
  echo "FAIL: exo-sim --load-state"; cat "$work/sim2.err"; exit 1; }
grep -q "state $work/state.yaml loaded: simulated time $saved s" "$work/sim2.err" || {
  echo "FAIL: the loaded state is not at the saved time $saved s"; cat "$work/sim2.err"; exit 1; }
echo "state saved at $saved s and loaded at the same time"
sed -i 's/^  time_s: .*/  time_s: soon/' "$work/state.yaml"
rc=0; "$sim" --config "$src/config/sim.yaml" --scenario elbow_flexion@1.5 --can vcan0 --seed 3 \
  --load-state "$work/state.yaml" --duration 0.5 2> "$work/sim3.err" || rc=$?
[ "$rc" -eq 2 ] && grep -q "state.yaml:[0-9]*: world.time_s: expected a number, got 'soon'" "$work/sim3.err" || {
  echo "FAIL: a damaged state file gave exit $rc"; cat "$work/sim3.err"; exit 1; }
echo "a damaged state file is refused: $(cat "$work/sim3.err")"
