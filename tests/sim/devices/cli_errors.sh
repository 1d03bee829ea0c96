#!/usr/bin/env bash
# exo-sim refuses a bad scenario, a bad scenario file and a bad configuration with exit status 2
# and a message naming the file and the key, and a bad --fault / faults entry. Needs no CAN: the configuration
# and the scenario are read before any interface is opened. Issue 15's findings (docs/architecture.md
# "Bad input"), each failing before its fix: a folder or an empty file as sim.yaml (read as all
# defaults), and a bad fault target, a wrong --can count, unwritable --log-truth / --log-bus /
# --save-state paths and a bad --load-state file, all noticed only after the interface was opened;
# --check of the shipped configuration passes without CAN.
# Usage: cli_errors.sh EXO_SIM SOURCE_DIR
set -uo pipefail
sim=${1:?usage}; src=${2:?usage}
work=$(mktemp -d /tmp/exo-sim-cli.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail=0
# expect STATUS REGEX ARGS...: exo-sim ARGS must exit STATUS with stderr matching REGEX.
expect() {
  local want=$1 regex=$2; shift 2
  "$sim" "$@" > "$work/out" 2> "$work/err"; local rc=$?
  if [ "$rc" -ne "$want" ] || ! grep -qE -- "$regex" "$work/err"; then
    echo "FAIL: exo-sim $* -> exit $rc (want $want), stderr:"; head -3 "$work/err"; fail=1
  else
    echo "ok: exo-sim $* -> $(head -1 "$work/err")" | cut -c1-200
  fi
}
# The whole help first, then the search: `exo-sim --help | grep -q` can fail under pipefail when
# grep exits at the first match and exo-sim, still writing, gets SIGPIPE.
help=$("$sim" --help) || { echo "FAIL: --help exit status $?"; fail=1; }
grep -q -- '--scenario NAME' <<< "$help" || { echo "FAIL: --help"; fail=1; }
for option in --trial-seed --unstrapped; do
  grep -q -- "$option" <<< "$help" || { echo "FAIL: --help does not describe $option"; fail=1; }
done
expect 2 "no scenario 'elbow_flexion@9' \(scenarios: arm_lift@0.5" --scenario elbow_flexion@9
expect 2 "--scenario NAME is required" --config "$src/config/sim.yaml"
printf 'physics:\n  friction: maybe\n' > "$work/bad.yaml"
expect 2 "bad.yaml:2: physics.friction: expected true or false, got 'maybe'" \
  --config "$work/bad.yaml" --scenario elbow_flexion@1.5
# Issue 15: a configuration error is the one line that matters, not buried under the usage
# (exo-sim once printed its 45-line usage after every configuration error).
"$sim" --config "$work/bad.yaml" --scenario elbow_flexion@1.5 > "$work/out" 2> "$work/err"
if [ "$(wc -l < "$work/err")" -ne 1 ] || grep -qiE -- 'usage|--scenario NAME' "$work/err"; then
  echo "FAIL: a configuration error printed more than its one line:"; head -5 "$work/err"; fail=1
else
  echo "ok: a configuration error is one line, without the usage"
fi
printf 'cycle_period_us: 12500\nreport: {period: 1}\n' > "$work/bad2.yaml"
expect 2 "bad2.yaml:2: report.period: unknown key" --config "$work/bad2.yaml" --scenario x
mkdir -p "$work/cfg/scenarios"
printf 'name: broken\ntask: elbow_flexion\ncycles: 2\npeak_speed: 4\n' > "$work/cfg/scenarios/broken.yaml"
printf 'paths: {bus_map: %s, exoskeleton: %s, subjects: %s, scenarios: scenarios}\n' \
  "$src/config/can/bus_map.yaml" "$src/config/exoskeleton.yaml" "$src/config/subjects.yaml" \
  > "$work/cfg/sim.yaml"
expect 2 "broken.yaml:4: peak_speed: speed 4 rad/s outside" --config "$work/cfg/sim.yaml" --scenario broken@4
expect 2 "subject" --scenario elbow_flexion@1.5 --subject 99
expect 2 "--seed: 'x' is not an integer in 0\.\." --scenario elbow_flexion@1.5 --seed x
expect 2 "--trial-seed: 'x' is not an integer in 0\.\." --scenario elbow_flexion@1.5 --trial-seed x
printf 'trial:\n  donning:\n    tightness: [1.3, 0.7]\n' > "$work/bad4.yaml"
expect 2 "bad4.yaml:3: trial.donning.tightness: expected lo <= hi, got \[1.3, 0.7\]" \
  --config "$work/bad4.yaml" --scenario elbow_flexion@1.5 --trial-seed 1
expect 2 "fault 'melt:EL2@1': unknown kind 'melt' \(expected one of: emcy," \
  --scenario elbow_flexion@1.5 --fault melt:EL2@1
printf 'faults:\n  - emcy=0x2310:EL2\n' > "$work/bad3.yaml"
expect 2 "bad3.yaml:2: faults\[0\]: fault 'emcy=0x2310:EL2': expected KIND:TARGET@START" \
  --config "$work/bad3.yaml" --scenario elbow_flexion@1.5
# --- issue 15: everything checked before any interface is opened ---
expect 0 "check passed: .*scenario elbow_flexion@1.5, subject 1, 9 drive\(s\), 3 sensor\(s\) on 1 bus\(es\) \(vcan0\).*nothing was opened" \
  --scenario elbow_flexion@1.5 --check
# A bus fault's error frames go nowhere in the check (it once refused every bus fault).
expect 0 "check passed: .*1 fault\(s\) scheduled" --scenario elbow_flexion@1.5 --check \
  --fault bus_passive:vcan0@0.1+0.025
mkdir -p "$work/folder"
expect 2 "folder: \(file\): is a folder, expected a file" --config "$work/folder" --scenario elbow_flexion@1.5
: > "$work/empty.yaml"
expect 2 "empty.yaml: \(file\): is empty, expected a YAML mapping" --config "$work/empty.yaml" \
  --scenario elbow_flexion@1.5
printf '# only a comment\n' > "$work/comment.yaml"
expect 2 "comment.yaml: \(file\): holds no YAML content" --config "$work/comment.yaml" \
  --scenario elbow_flexion@1.5
# The rest run without --check: each must fail on its input, not on the missing interface.
expect 2 "fault 'emcy:XX@1': target 'XX': no drive with that joint name or node id" \
  --scenario elbow_flexion@1.5 --fault emcy:XX@1
expect 2 "--can: 2 interfaces for the bus map's 1 buses" --scenario elbow_flexion@1.5 --can vcan0,vcan1
expect 2 "--log-truth: /nonexistent/t.csv: the folder /nonexistent does not exist" \
  --scenario elbow_flexion@1.5 --log-truth /nonexistent/t.csv
expect 2 "--log-bus: $work/folder: is a folder, expected a file path" \
  --scenario elbow_flexion@1.5 --log-bus "$work/folder"
expect 2 "--save-state: /nonexistent/s.yaml: the folder /nonexistent does not exist" \
  --scenario elbow_flexion@1.5 --save-state /nonexistent/s.yaml
expect 2 "empty.yaml: \(file\): is empty" --scenario elbow_flexion@1.5 --load-state "$work/empty.yaml"
exit $fail
