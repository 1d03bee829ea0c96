#!/usr/bin/env bash
# The bus logs that exo-sim and exo-controller write themselves (--log-bus) hold the frames that
# can-utils' candump captures of the same closed-loop run, in the same order, with the same
# kernel timestamps: exo-sim's log the whole of candump's capture while exo-sim had its socket
# open, exo-controller's a contiguous part of it (the controller starts after exo-sim and stops
# before it). Runs inside scripts/vcan-run (label vcan).
# Usage: buslog_matches_candump.sh EXO_SIM EXO_CONTROLLER SOURCE_DIR
set -uo pipefail
sim=$1 ctl=$2 src=$3
work=$(mktemp -d /tmp/exo-buslog.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$work"' EXIT
cd "$src" || exit 2
candump -L -r 8388608 vcan0 > "$work/candump.log" &
cap=$!; pids+=($cap)
sleep 0.3
"$sim" --config config/sim.yaml --scenario elbow_flexion@1.5 --can vcan0 --seed 3 \
  --log-bus "$work/sim.log" 2> "$work/sim.err" &
simpid=$!; pids+=($simpid)
for ((i = 0; i < 600; i++)); do
  grep -q ' 709#00$' "$work/candump.log" && break
  sleep 0.1
done
"$ctl" --config config/controller.yaml --can vcan0 --lock-step --cycles 200 \
  --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
  --log-bus "$work/ctl.log" > "$work/ctl.out" 2> "$work/ctl.err"
ctl_rc=$?
sleep 0.3
kill -INT "$simpid"; wait "$simpid"; sim_rc=$?
# candump writes line by line and lags behind a fast loop: let it write out what its socket
# holds (its output stops growing) before it is stopped.
prev=-1
for ((k = 0; k < 150; k++)); do
  cur=$(stat -c %s "$work/candump.log"); [ "$cur" = "$prev" ] && break; prev=$cur; sleep 0.2
done
kill -INT "$cap"; wait "$cap" 2>/dev/null
pids=()
if [ "$ctl_rc" -ne 0 ] || [ "$sim_rc" -ne 0 ]; then
  echo "FAIL: exo-controller exit $ctl_rc, exo-sim exit $sim_rc"
  tail -n 5 "$work/ctl.out" "$work/ctl.err" "$work/sim.err"
  exit 1
fi
grep 'bus log' "$work/sim.err"
/usr/bin/python3 - "$work" <<'PY'
import sys
w = sys.argv[1]
def lines(name):
    return [l.rstrip("\n") for l in open(f"{w}/{name}") if l.strip()]
cd, sim, ctl = lines("candump.log"), lines("sim.log"), lines("ctl.log")
print(f"candump {len(cd)} lines, exo-sim {len(sim)}, exo-controller {len(ctl)}")
ok = True
# exo-sim opened its socket after candump and closed it before: its log is a contiguous slice
# of candump's that starts at its first boot-up (701#00) and runs to candump's last frame.
def slice_of(part, whole, name):
    if not part:
        print(f"FAIL: {name}'s log is empty"); return False
    try:
        k = whole.index(part[0])
    except ValueError:
        print(f"FAIL: {name}'s first line is not in candump's capture: {part[0]}"); return False
    if whole[k:k + len(part)] != part:
        for i, (a, b) in enumerate(zip(part, whole[k:])):
            if a != b:
                print(f"FAIL: {name} line {i + 1} differs from candump line {k + i + 1}:\n  {a}\n  {b}")
                break
        else:
            print(f"FAIL: {name}'s log runs past candump's capture")
        return False
    print(f"{name}: lines 1..{len(part)} equal candump's lines {k + 1}..{k + len(part)}, timestamps included")
    return True
ok &= slice_of(sim, cd, "exo-sim")
ok &= slice_of(ctl, cd, "exo-controller")
if ok and not sim[0].endswith(" 701#00"):
    print(f"FAIL: exo-sim's log does not start with node 1's boot-up: {sim[0]}"); ok = False
# Everything after exo-sim's first frame is in exo-sim's log, up to its close.
if ok:
    k = cd.index(sim[0])
    tail = cd[k + len(sim):]
    if tail:
        print(f"FAIL: candump has {len(tail)} frames after exo-sim's log ends: {tail[:3]}"); ok = False
syncs = sum(1 for l in ctl if l.endswith(" 080#"))
if syncs < 200:
    print(f"FAIL: the controller's log has {syncs} SYNCs for 200 cycles"); ok = False
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
