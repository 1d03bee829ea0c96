#!/usr/bin/env bash
# The viewer's recorded fixtures (tests/viewer/fixtures) against what exo-sim and exo-controller
# write today, so the fixtures cannot rot: a short fresh closed loop (40 lock-step cycles,
# bas+fcm on elbow_flexion@1.5) must write truth.csv and signals.csv with every fixture's exact
# header line and format line, the truth comment keys exo-view-export reads (config, scenario,
# subject, cycle_period_s), and export with exo-view-export. Run under scripts/vcan-run.
# Usage: fixture_columns_vcan.sh EXO_SIM EXO_CONTROLLER EXO_CANDECODE SRC
set -uo pipefail
export EXO_SIM=${1:?usage} EXO_CONTROLLER=${2:?usage} EXO_CANDECODE=${3:?usage}
src=${4:?usage}
work=$(mktemp -d /tmp/exo-view-fixture.XXXXXX)
trap 'rm -rf "$work"' EXIT
passed=0 failed=0
check() {  # check EXIT-STATUS WHAT...
  local status=$1; shift
  if [ "$status" = 0 ]; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: $*"; fi
}
header() { grep -v '^#' "$1" | head -1; }

"$src/scripts/closed-loop" --inside --out "$work/fresh" --cycles 40 --method bas+fcm \
  --scenario elbow_flexion@1.5 > "$work/closed-loop.out" 2>&1
check $? "scripts/closed-loop ran ($(tail -3 "$work/closed-loop.out"))"
columns() { header "$1" | tr , '\n'; }
for fixture in "$src"/tests/viewer/fixtures/*/; do
  for f in truth.csv signals.csv; do
    [ "$(header "$work/fresh/$f")" = "$(header "$fixture$f")" ]
    check $? "$fixture$f: header differs from a fresh run's (fresh < > fixture:" \
      "$(diff <(columns "$work/fresh/$f") <(columns "$fixture$f") | head -5 | tr '\n' ' '))"
    format=$(grep '^# exo-sim ground truth\|^# exo-controller signal log' "$fixture$f")
    [ "$(grep '^# exo-sim ground truth\|^# exo-controller signal log' "$work/fresh/$f")" = "$format" ]
    check $? "$fixture$f: format line '$format' unchanged"
  done
done
for key in config scenario subject cycle_period_s; do
  grep -q "^# $key " "$work/fresh/truth.csv"
  check $? "truth.csv has a '# $key ...' comment line"
done
/usr/bin/python3 "$src/viewer/export/exo_view_export.py" "$work/fresh" "$work/export"
check $? "exo-view-export exports the fresh run"
echo "viewer fixture columns: $passed passed, $failed failed"
[ "$failed" = 0 ]
