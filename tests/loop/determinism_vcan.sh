#!/usr/bin/env bash
# Determinism end to end: exo-sim and exo-controller in lock-step over vcan0 (scripts/closed-loop
# --inside: elbow_flexion@1.5, --seed 7, 400 cycles, the default bas+fcm law), run twice with the
# same seed, give candump logs that exo-candiff finds byte-identical from the first cycle in
# which every drive is Operation enabled (exit 0), whatever the wall-clock timing of the
# bring-up; a third run with one control-law gain changed (bas_fcm.bas_gain of EL2 doubled, in a
# copy of config/controller_law.yaml) is found divergent (exit 1) with a first divergent cycle.
# The second run has another wall-clock timing on purpose: exo-controller starts 1 s later
# (a wrapper sleeps before it) and a busy loop competes for the CPU throughout.
# Runs inside scripts/vcan-run (label vcan).
# Usage: determinism_vcan.sh EXO_SIM EXO_CONTROLLER EXO_CANDECODE EXO_CANDIFF SOURCE_DIR
set -uo pipefail
export EXO_SIM=${1:?usage} EXO_CONTROLLER=${2:?usage} EXO_CANDECODE=${3:?usage}
candiff=${4:?usage} src=${5:?usage}
# On failure the logs stay for a look in the test's working directory (the build tree).
keep=$PWD/determinism_vcan.failed
work=$(mktemp -d /tmp/exo-determinism.XXXXXX)
hog=
trap '[ -n "$hog" ] && kill "$hog" 2>/dev/null; rm -rf "$work"' EXIT
fail=0
t0=$(date +%s)

# The altered law: bas+fcm's BAS gain line (bas_fcm.bas_gain) with EL2's entry (the sixth)
# doubled, whatever the tuned values are.
mkdir -p "$work/gain"
sed -e "s|^bus_map: can/bus_map.yaml|bus_map: $src/config/can/bus_map.yaml|" \
    -e "s|^exoskeleton: exoskeleton.yaml|exoskeleton: $src/config/exoskeleton.yaml|" \
    "$src/config/controller.yaml" > "$work/gain/controller.yaml"
perl -pe 'if (/^bas_fcm:/ .. /^vmc:/) { s/^(  bas_gain: \[(?:[^,]+, ){5})([^,]+)/$1 . ($2 * 2)/e }' \
    "$src/config/controller_law.yaml" > "$work/gain/controller_law.yaml"
changed=$(diff "$src/config/controller_law.yaml" "$work/gain/controller_law.yaml" | grep -c '^>')
if [ "$changed" != 1 ]; then
  echo "FAIL: the altered law differs from config/controller_law.yaml in $changed lines, not 1"
  exit 1
fi
diff "$src/config/controller_law.yaml" "$work/gain/controller_law.yaml" | sed 's/^/law change: /'

run() {  # run LABEL [closed-loop args]
  local label=$1; shift
  local s; s=$(date +%s)
  if ! "$src/scripts/closed-loop" --inside --out "$work/$label" --scenario elbow_flexion@1.5 \
       --seed 7 --cycles 400 "$@" > "$work/$label.out" 2>&1; then
    echo "FAIL $label: scripts/closed-loop failed:"; cat "$work/$label.out"; fail=1
  fi
  grep -E '^closed-loop: [^ ]+ on ' "$work/$label.out" | sed "s/^closed-loop:/$label ($(( $(date +%s) - s )) s):/"
}
run first
# The second run: a late controller and a loaded CPU.
printf '#!/bin/sh\nsleep 1\nexec "%s" "$@"\n' "$EXO_CONTROLLER" > "$work/late-controller"
chmod +x "$work/late-controller"
sh -c 'while :; do :; done' &
hog=$!
EXO_CONTROLLER="$work/late-controller" run second
kill "$hog"; wait "$hog" 2>/dev/null; hog=
run gain --config "$work/gain/controller.yaml"
if [ "$fail" -ne 0 ]; then
  rm -rf "$keep"; cp -r "$work" "$keep" && echo "logs kept in $keep"; exit 1
fi

"$candiff" "$work/first/candump.log" "$work/second/candump.log" > "$work/same.txt" 2>&1
same_rc=$?
"$candiff" "$work/first/candump.log" "$work/gain/candump.log" > "$work/gain.txt" 2>&1
gain_rc=$?
echo "--- exo-candiff first second (exit $same_rc):"
grep -E '^(A:|B:|first enabled|cycles from|first divergent|  |verdict)' "$work/same.txt" | head -40
echo "--- exo-candiff first gain (exit $gain_rc):"
grep -E '^(first enabled|cycles from|first divergent|  |verdict)' "$work/gain.txt" | head -20
grep -E '^(id |080|0F1|18[1-9]|20[1-9]|70[1-9]|77F)' "$work/same.txt" | sed 's/^/same: /'

if [ "$same_rc" -ne 0 ]; then
  echo "FAIL: two runs with the same seed are not identical from the first enabled cycle"
  cat "$work/same.txt"
  fail=1
fi
if [ "$gain_rc" -ne 1 ]; then
  echo "FAIL: the run with EL2's bas gain changed: exo-candiff exit $gain_rc, expected 1"; fail=1
fi
if ! grep -qE '^first divergent cycle: [0-9]+ from the first enabled cycle' "$work/gain.txt"; then
  echo "FAIL: exo-candiff names no first divergent cycle for the changed gain"; fail=1
fi
echo "determinism, three closed-loop runs: $(( $(date +%s) - t0 )) s"
if [ "$fail" -ne 0 ]; then
  rm -rf "$keep"; cp -r "$work" "$keep" && echo "logs kept in $keep"; exit 1
fi
echo "same seed: byte-identical from the first enabled cycle; one gain changed: divergent"
