#!/usr/bin/env bash
# Two closed loops side by side, each exo-sim + exo-controller on its own vcan interface (vcan0:
# bas+fcm on elbow_flexion@1.5, vcan1: ff on shoulder_flexion@1.5), running at the same time.
# Each must complete as it would alone (exit 0, every drive enabled, no missed frame), and each
# bus log must show its own loop only: every steady cycle on it carries exactly one SYNC, one
# TPDO1 and one TPDO2 of each of the nine drives, one RPDO1 of each and two frames of each of the
# three sensors; a frame of the other loop would double some of them. Runs inside
# scripts/vcan-run (label vcan).
# Usage: parallel_loops.sh EXO_SIM EXO_CONTROLLER SOURCE_DIR [CYCLES]
set -uo pipefail
# 1200 cycles (about 4 s of lock-step each): with 300 the two bring-ups, started together, were
# once 1.3 s apart on a loaded machine, and the steady parts (about 1 s each) did not overlap.
sim=$1 ctl=$2 src=$3 cycles=${4:-1200}
work=$(mktemp -d /tmp/exo-parallel.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$work"' EXIT
cd "$src" || exit 2
start_loop() {  # name iface scenario method
  local n=$1 ifc=$2 scen=$3 meth=$4
  "$sim" --config config/sim.yaml --scenario "$scen" --can "$ifc" --seed 3 \
    --log-bus "$work/$n.log" 2> "$work/$n.sim.err" &
  eval "${n}_sim=$!"; pids+=($!)
}
start_loop a vcan0 elbow_flexion@1.5 bas+fcm
start_loop b vcan1 shoulder_flexion@1.5 ff
for ((i = 0; i < 900; i++)); do
  grep -q 'exo-sim: scenario' "$work/a.sim.err" && grep -q 'exo-sim: scenario' "$work/b.sim.err" && break
  sleep 0.1
done
sleep 0.5
run_ctl() {  # name iface method
  "$ctl" --config config/controller.yaml --can "$2" --method "$3" --lock-step --cycles "$cycles" \
    --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
    > "$work/$1.ctl.out" 2> "$work/$1.ctl.err"
}
run_ctl a vcan0 bas+fcm & ca=$!; pids+=($ca)
run_ctl b vcan1 ff & cb=$!; pids+=($cb)
wait "$ca"; rca=$?
wait "$cb"; rcb=$?
kill -INT "$a_sim" "$b_sim"; wait "$a_sim"; rsa=$?; wait "$b_sim"; rsb=$?
pids=()
echo "exit status: controller A $rca, B $rcb; exo-sim A $rsa, B $rsb"
for n in a b; do grep -h 'summary: method\|summary: missed' "$work/$n.ctl.out"; done
if [ "$rca" -ne 0 ] || [ "$rcb" -ne 0 ] || [ "$rsa" -ne 0 ] || [ "$rsb" -ne 0 ]; then
  for n in a b; do tail -n 5 "$work/$n.ctl.out" "$work/$n.ctl.err" "$work/$n.sim.err"; done
  echo FAIL; exit 1
fi
/usr/bin/python3 - "$work" "$cycles" <<'PY'
import sys
from collections import Counter
w, cycles = sys.argv[1], int(sys.argv[2])
ok = True
spans = {}
for n, ifc in (("a", "vcan0"), ("b", "vcan1")):
    rec = []
    for l in open(f"{w}/{n}.log"):
        p = l.split()
        if len(p) != 3:
            continue
        rec.append((float(p[0][1:-1]), p[1], p[2]))
    other = [r for r in rec if r[1] != ifc]
    if other:
        print(f"FAIL: loop {n}'s log has frames of another interface: {other[:2]}"); ok = False
    sync_at = [i for i, r in enumerate(rec) if r[2] == "080#"]
    # The run's steady cycles: between the SYNCs of its middle (past bring-up and tare, before
    # shutdown), each cycle from one SYNC up to the next.
    lo, hi = len(sync_at) // 4, (3 * len(sync_at)) // 4
    bad = 0
    for k in range(lo, hi):
        ids = Counter(r[2].split("#")[0] for r in rec[sync_at[k] + 1:sync_at[k + 1]])
        want = {f"{0x180 + d:03X}": 1 for d in range(1, 10)}
        want.update({f"{0x280 + d:03X}": 1 for d in range(1, 10)})
        want.update({f"{0x200 + d:03X}": 1 for d in range(1, 10)})
        for s in ("0F1", "0F2", "0E7", "0E8", "0ED", "0EE"):
            want[s] = 1
        got = {k2: v for k2, v in ids.items() if k2 in want}
        extra = {k2: v for k2, v in ids.items() if k2 not in want and not ("701" <= k2 <= "77F")}
        if got != want or extra:
            bad += 1
            if bad <= 2:
                print(f"FAIL: loop {n} cycle {k}: {dict(ids)}")
    if bad:
        ok = False
    print(f"loop {n} ({ifc}): {len(rec)} frames, {len(sync_at)} SYNCs; {hi - lo} steady cycles checked, "
          f"{bad} not of exactly one loop")
    spans[n] = (rec[sync_at[lo]][0], rec[sync_at[hi]][0])
# Side by side: the steady parts overlap in time.
(a0, a1), (b0, b1) = spans["a"], spans["b"]
overlap = min(a1, b1) - max(a0, b0)
print(f"steady parts overlap for {overlap:.2f} s")
if overlap <= 0:
    print("FAIL: the loops did not run at the same time"); ok = False
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
