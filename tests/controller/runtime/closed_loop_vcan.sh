#!/usr/bin/env bash
# The closed loop over vcan0 in lock-step : exo-sim and
# exo-controller on elbow_flexion@1.5 for 400 cycles (5 s simulated: the person's 0.5 s hold,
# 1 s lead-in and the first flexion), first with the drives enabled at zero torque (--passive:
# the unpowered baseline), then with each of the five methods. For each method (scripts/
# closed-loop --inside does the run and writes result.txt):
#   - exo-controller exits 0: no supervisor trip, every drive confirmed disabled at the end;
#   - all nine drives reached Operation enabled (TPDO1 statuswords in the candump capture);
#   - the capture decodes with exo-candecode (exit 0);
#   - the exoskeleton follows the person: the true strap force (exo-sim's ground truth) stays
#     bounded: RMS at every cuff at most 1.2 x the passive run's (the exoskeleton does not
#     fight the person harder than its own dead weight and friction do) + 1 N (noise floor),
#     and the maximum at every cuff below 60 N (the F/T range is 50 N; passive peaks ~45 N).
# Run under scripts/vcan-run. Usage: closed_loop_vcan.sh EXO_SIM EXO_CONTROLLER EXO_CANDECODE SRC
set -uo pipefail
export EXO_SIM=${1:?usage} EXO_CONTROLLER=${2:?usage} EXO_CANDECODE=${3:?usage}
src=${4:?usage}
work=$(mktemp -d /tmp/exo-closed-loop.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail=0
t0=$(date +%s)

run() {  # run LABEL [closed-loop args]
  local label=$1; shift
  if ! "$src/scripts/closed-loop" --inside --out "$work/$label" --cycles 400 "$@"; then
    echo "FAIL $label: scripts/closed-loop failed"; fail=1
  fi
}
val() { grep -E "^$2=" "$work/$1/result.txt" 2>/dev/null | cut -d= -f2; }

run passive --passive
for m in ff vmc bas fcm bas+fcm; do run "$m" --method "$m"; done

echo
printf '%-8s %6s %6s %7s | %-23s | %-23s | %-23s | %s\n' method cycles faults ctl_s \
  "UA strap RMS/max [N]" "FA strap RMS/max [N]" "HA strap RMS/max [N]" "effort"
for m in passive ff vmc bas fcm bas+fcm; do
  [ -f "$work/$m/result.txt" ] || { echo "FAIL $m: no result"; fail=1; continue; }
  printf '%-8s %6s %6s %7s | %10s / %10s | %10s / %10s | %10s / %10s | %s\n' "$m" \
    "$(val "$m" cycles)" "$(val "$m" faults)" "$(val "$m" controller_s)" \
    "$(val "$m" strap_UA_rms)" "$(val "$m" strap_UA_max)" "$(val "$m" strap_FA_rms)" \
    "$(val "$m" strap_FA_max)" "$(val "$m" strap_HA_rms)" "$(val "$m" strap_HA_max)" \
    "$(val "$m" effort_sq)"
done
echo

for m in passive ff vmc bas fcm bas+fcm; do
  [ -f "$work/$m/result.txt" ] || continue
  [ "$(val "$m" nodes_enabled)" = 9 ] || { echo "FAIL $m: $(val "$m" nodes_enabled)/9 drives enabled"; fail=1; }
  [ "$(val "$m" decode_exit)" = 0 ] || { echo "FAIL $m: exo-candecode exit $(val "$m" decode_exit)"; fail=1; }
  [ "$(val "$m" cycles)" = 400 ] || { echo "FAIL $m: $(val "$m" cycles) cycles, expected 400"; fail=1; }
  # The passive baseline is not controlled: the arm sags onto SC1's hard stop unsupported and
  # the supervisor trips (position/velocity limit); it still sends zero torque throughout.
  [ "$m" = passive ] && continue
  [ "$(val "$m" controller_exit)" = 0 ] || { echo "FAIL $m: exo-controller exit $(val "$m" controller_exit)"; fail=1; }
  [ "$(val "$m" faults)" = 0 ] || { echo "FAIL $m: $(val "$m" faults) supervisor faults"; fail=1; }
  for c in UA FA HA; do
    bad=$(/usr/bin/python3 -c "import sys; r, p, mx = map(float, sys.argv[1:]); \
print('rms' if r > 1.2 * p + 1.0 else ('max' if mx >= 60.0 else ''))" \
      "$(val "$m" strap_${c}_rms)" "$(val passive strap_${c}_rms)" "$(val "$m" strap_${c}_max)")
    if [ -n "$bad" ]; then
      echo "FAIL $m: strap force at $c: RMS $(val "$m" strap_${c}_rms) N (passive $(val passive strap_${c}_rms) N), max $(val "$m" strap_${c}_max) N"
      fail=1
    fi
  done
done
echo "closed loop, six runs: $(( $(date +%s) - t0 )) s"
[ "$fail" -eq 0 ] || exit 1
echo "all five methods: every drive enabled, no supervisor trip, forces bounded, logs decoded"
