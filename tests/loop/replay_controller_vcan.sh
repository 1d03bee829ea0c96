#!/usr/bin/env bash
# Replaying a recorded log to the controller (docs/simulator.md "Replaying a recorded log"): a
# closed-loop run of exo-sim and exo-controller (elbow_flexion@1.5, --seed 7, 200 cycles) is
# recorded with exo-sim's --log-bus; then exo-sim is gone and scripts/replay-devices plays the
# devices' frames of that log with canplayer onto vcan0, in lock-step with a fresh exo-controller.
# Asserted: the controller completes bring-up and its 200 cycles (exit 0), the replay fed every
# device frame and every master frame the controller sent equals the recorded one in order per
# CAN id (the
# replay's exit 0), and exo-candiff, comparing the controller's own bus log of the replay with
# the recording, finds as many cycles from the first enabled one in both and no differing frame
# of the controller's (SYNC, RPDOs, SDO requests, sensor commands) in any: the same inputs give
# the same RPDOs, and the whole log identical (exit 0). Then the same replay to a controller
# whose law has one gain changed (bas_fcm.bas_gain of
# EL2 doubled): the replay reports master frames that differ from the recording (exit 1) and
# exo-candiff a first divergent cycle (exit 1), so the comparison above can fail.
# Runs inside scripts/vcan-run (label vcan).
# Usage: replay_controller_vcan.sh EXO_SIM EXO_CONTROLLER EXO_CANDECODE EXO_CANDIFF SOURCE_DIR
set -uo pipefail
export EXO_SIM=${1:?usage} EXO_CONTROLLER=${2:?usage} EXO_CANDECODE=${3:?usage}
candiff=${4:?usage} src=${5:?usage}
# On failure the logs stay for a look in the test's working directory (the build tree).
keep=$PWD/replay_controller_vcan.failed
work=$(mktemp -d /tmp/exo-replay-ctl.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$work"' EXIT
cd "$src" || exit 2
fail=0
t0=$(date +%s)

if ! scripts/closed-loop --inside --out "$work/rec" --scenario elbow_flexion@1.5 --seed 7 \
     --cycles 200 > "$work/rec.out" 2>&1; then
  echo "FAIL: the recorded run failed:"; cat "$work/rec.out"; exit 1
fi
grep -E '^closed-loop: [^ ]+ on ' "$work/rec.out" | sed 's/^closed-loop:/recorded:/'

# replay LABEL CONTROLLER_CONFIG: the recorded device frames to a fresh exo-controller with the
# arguments scripts/closed-loop gives it, and its own bus log in $work/LABEL.log.
replay() {
  local label=$1 config=$2
  rm -f "$work/ready"
  scripts/replay-devices --iface vcan0 --ready "$work/ready" "$work/rec/candump.log" \
    2> "$work/$label.replay.err" &
  local gate=$!; pids+=($gate)
  for ((i = 0; i < 300; i++)); do [ -f "$work/ready" ] && break; sleep 0.1; done
  [ -f "$work/ready" ] || { echo "FAIL: replay-devices did not start"; cat "$work/$label.replay.err"; exit 1; }
  local t1; t1=$(date +%s)
  ctl_rc=0
  "$EXO_CONTROLLER" --config "$config" --can vcan0 --method bas+fcm --lock-step \
    --cycles 200 --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
    --log-bus "$work/$label.log" > "$work/$label.ctl.out" 2> "$work/$label.ctl.err" || ctl_rc=$?
  echo "$label: exo-controller exit $ctl_rc in $(( $(date +%s) - t1 )) s"
  replay_rc=0
  wait "$gate" || replay_rc=$?
  pids=()
  sed "s/^/$label: /" "$work/$label.replay.err"
  grep 'summary:' "$work/$label.ctl.out" | head -3 | sed "s/^/$label: /"
  diff_rc=0
  "$candiff" "$work/rec/candump.log" "$work/$label.log" > "$work/$label.diff.txt" 2>&1 || diff_rc=$?
  echo "--- $label: exo-candiff recorded $label (exit $diff_rc):"
  grep -E '^(A:|B:|first enabled|cycles from|first divergent|  |verdict)' "$work/$label.diff.txt" | head -30
}

replay replayed config/controller.yaml
if [ "$ctl_rc" -ne 0 ]; then
  echo "FAIL: exo-controller exit $ctl_rc on the replay:"; tail -20 "$work/replayed.ctl.out"; tail -20 "$work/replayed.ctl.err"
  fail=1
fi
grep -qE 'summary: method .* 200 cycles' "$work/replayed.ctl.out" ||
  { echo "FAIL: the controller did not report 200 cycles"; fail=1; }
[ "$replay_rc" -eq 0 ] || { echo "FAIL: replay-devices exit $replay_rc"; fail=1; }
# exo-candiff's per-id rows of the master's frames (SYNC, RPDOs, SDO requests, sensor commands)
# with frames that differ in the compared cycles.
master_diffs() {
  awk -F'|' 'NF == 4 { id = substr($1, 1, 8); name = substr($1, 10); d = $4; gsub(/ /, "", d)
    gsub(/ +$/, "", id); gsub(/ +$/, "", name)
    if ((name ~ /^(SYNC|RPDO|SDO request)/ || name ~ /command$/) && d != "0") print id " " name ": " d }' "$1"
}
same_cycles() {  # the first enabled cycle in both, as many cycles from it in both
  grep -qE '^cycles from it: A ([0-9]+), B \1;' "$1"
}
# The controller's frames must equal the recorded ones in every compared cycle, and the devices'
# frames must land in their cycles too: in lock-step the controller sends a cycle's SYNC only
# once every drive's TPDO1 and every streaming sensor's reading of the previous one are in, in
# the bring-up's walk as in the run (before that fix the walk waited for the TPDO1s alone, and
# canplayer's frame-by-frame replay let sensor frames fall behind the next SYNC in 2 of 9 runs).
same_cycles "$work/replayed.diff.txt" ||
  { echo "FAIL: the replayed log has not the recording's cycles from the first enabled one"; fail=1; }
if [ -n "$(master_diffs "$work/replayed.diff.txt")" ]; then
  echo "FAIL: the replayed controller's frames differ from the recorded ones:"
  master_diffs "$work/replayed.diff.txt"; cat "$work/replayed.diff.txt"; fail=1
elif [ "$diff_rc" -ne 0 ]; then
  echo "FAIL: the controller's frames are as recorded, but device frames fell into other cycles:"
  grep -E '^  [0-9A-F]{3} ' "$work/replayed.diff.txt" | head -10; fail=1
fi

# The negative control: one gain changed.
mkdir -p "$work/gain"
sed -e "s|^bus_map: can/bus_map.yaml|bus_map: $src/config/can/bus_map.yaml|" \
    -e "s|^exoskeleton: exoskeleton.yaml|exoskeleton: $src/config/exoskeleton.yaml|" \
    config/controller.yaml > "$work/gain/controller.yaml"
perl -pe 'if (/^bas_fcm:/ .. /^vmc:/) { s/^(  bas_gain: \[(?:[^,]+, ){5})([^,]+)/$1 . ($2 * 2)/e }' \
    config/controller_law.yaml > "$work/gain/controller_law.yaml"
[ "$(diff config/controller_law.yaml "$work/gain/controller_law.yaml" | grep -c '^>')" = 1 ] ||
  { echo "FAIL: the altered law is not one line changed"; exit 1; }
replay gain "$work/gain/controller.yaml"
[ "$replay_rc" -eq 1 ] || { echo "FAIL: gain: replay-devices exit $replay_rc, expected 1 (master frames not as recorded)"; fail=1; }
grep -q 'first master frame not as recorded' "$work/gain.replay.err" ||
  { echo "FAIL: gain: replay-devices names no master frame that differs"; fail=1; }
[ "$diff_rc" -eq 1 ] || { echo "FAIL: gain: exo-candiff exit $diff_rc, expected 1"; fail=1; }
grep -qE '^first divergent cycle: [0-9]+ ' "$work/gain.diff.txt" ||
  { echo "FAIL: gain: exo-candiff names no first divergent cycle"; fail=1; }
master_diffs "$work/gain.diff.txt" | grep -q '^206 RPDO1 node 6 (EL2): [1-9]' ||
  { echo "FAIL: gain: exo-candiff counts no differing RPDO1 of node 6"; fail=1; }

echo "record and replay: $(( $(date +%s) - t0 )) s"
if [ "$fail" -ne 0 ]; then
  rm -rf "$keep"; cp -r "$work" "$keep" && echo "logs kept in $keep"; exit 1
fi
echo "replayed device frames: the controller's frames equal the recorded ones in every cycle from the first enabled one; with one gain changed they do not"
