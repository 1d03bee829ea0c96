#!/usr/bin/env bash
# exo-controller refuses a bad configuration at start (exit status 2), before it touches a CAN
# interface, with a message naming the file and the key: an unknown method (in the file and on
# the command line), a missing gain and a negative F_max (the law's loader), a node listed twice
# (the bus map's loader), an unknown key, a bad pacing, a bad signals and a bad safety value;
# and the findings of issue 15 (docs/architecture.md "Bad input"), each of which failed before
# it was fixed: a folder or an empty file where a configuration file is expected, safety values
# beyond their physical range (ff.gain 1e300, wall_margin_rad 100) named with their line, a
# negative rated torque called what it is, a URDF mass "nan" called what it is, and a missing
# EDS or an unwritable --log / --log-bus refused before the interface is opened. --check passes
# on the shipped configuration (no CAN needed).
# Each case edits one line of a copy of the shipped configuration (and checks that the edit
# changed the file); the unedited copy gets as far as opening the CAN interface, a name that
# does not exist, so the first case's message must be about that interface and nothing else.
# Usage: cli_errors.sh EXO_CONTROLLER SOURCE_DIR
set -uo pipefail
bin=${1:?usage}; src=${2:?usage}
work=$(mktemp -d /tmp/exo-controller-cli.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail=0

# A copy of the configuration with absolute paths, and copies of the law file and bus map.
cp "$src/config/controller_law.yaml" "$work/law.yaml"
sed "s#\.\./devices/#$src/config/devices/#" "$src/config/can/bus_map.yaml" > "$work/bus_map.yaml"
sed -e "s#^bus_map: .*#bus_map: $work/bus_map.yaml#" \
    -e "s#^exoskeleton: .*#exoskeleton: $src/config/exoskeleton.yaml#" \
    -e "s#^law_config: .*#law_config: $work/law.yaml#" \
    "$src/config/controller.yaml" > "$work/good.yaml"

# expect NAME CONFIG "needle" ["needle" ...] [-- extra args]: exit 2 and every needle on stderr
# ("re:REGEX" for an extended regular expression).
expect() {
  local name=$1 cfg=$2; shift 2
  local needles=() args=()
  while [ $# -gt 0 ]; do
    if [ "$1" = "--" ]; then shift; args=("$@"); break; fi
    needles+=("$1"); shift
  done
  local rc=0
  "$bin" --config "$cfg" --can exo-no-such-if0 --cycles 1 "${args[@]}" \
    > "$work/out.txt" 2> "$work/err.txt" </dev/null || rc=$?
  local ok=1
  [ "$rc" -eq 2 ] || ok=0
  for n in "${needles[@]}"; do
    if [ "${n#re:}" != "$n" ]; then
      grep -qE -- "${n#re:}" "$work/err.txt" || ok=0
    else
      grep -qF -- "$n" "$work/err.txt" || ok=0
    fi
  done
  if [ "$ok" -eq 1 ]; then
    echo "ok   $name: $(head -1 "$work/err.txt")"
  else
    echo "FAIL $name: exit $rc, expected 2 and: ${needles[*]}"; cat "$work/err.txt"; fail=1
  fi
}

# variant NAME FILE SED-EXPRESSION: a copy of the configuration with FILE (good|law|bus_map) edited.
variant() {
  local name=$1 which=$2 expr=$3
  mkdir -p "$work/$name"
  cp "$work/law.yaml" "$work/$name/law.yaml"
  cp "$work/bus_map.yaml" "$work/$name/bus_map.yaml"
  sed -e "s#$work/law.yaml#$work/$name/law.yaml#" -e "s#$work/bus_map.yaml#$work/$name/bus_map.yaml#" \
    "$work/good.yaml" > "$work/$name/controller.yaml"
  local f=$work/$name/controller.yaml
  [ "$which" = law ] && f=$work/$name/law.yaml
  [ "$which" = bus_map ] && f=$work/$name/bus_map.yaml
  sed -i -e "$expr" "$f"
  cmp -s "$f" "$work/$( [ "$which" = good ] && echo good.yaml || echo "$which.yaml")" &&
    { echo "FAIL $name: the edit '$expr' changed nothing"; fail=1; }
  echo "$work/$name/controller.yaml"
}

# The unedited copy loads: the run fails only at the interface.
expect "good configuration gets as far as the interface" "$work/good.yaml" "exo-no-such-if0"

expect "unknown method in the file" "$(variant m1 good 's/^method: .*/method: bas+xyz/')" \
  "controller.yaml:" ": method: unknown method 'bas+xyz' (expected ff, vmc, bas, fcm, bas+fcm)"
expect "unknown method on the command line" "$work/good.yaml" \
  "--method: unknown method 'fcm2'" -- --method fcm2
expect "missing gain" "$(variant g1 law '/^bas:/,/^[a-z]/{/^  gain:/d}')" \
  "law.yaml" "bas.gain" "missing"
expect "negative F_max" "$(variant f1 law 's/^    ua: \[30.0, 30.0\]/    ua: [-30.0, 30.0]/')" \
  "law.yaml" "f_max" "-30"
expect "node listed twice" "$(variant n1 bus_map '/joint: EL2/s/node: 6/node: 5/')" \
  "bus_map.yaml:" "node 5 listed twice on bus 'vcan0'"
expect "unknown key" "$(variant k1 good 's/^  period_us:/  perod_us:/')" \
  "controller.yaml:" "cycle.perod_us: unknown key"
expect "bad pacing" "$(variant p1 good 's/^  pacing: lock-step/  pacing: lockstep/')" \
  "controller.yaml:" "cycle.pacing: unknown pacing 'lockstep'"
expect "period out of range" "$(variant p2 good 's/^  period_us: 12500/  period_us: 12.5/')" \
  "controller.yaml:" "cycle.period_us: expected an integer"
expect "bad signals value" "$(variant s1 good 's/^  ft_cutoff_hz: 10.0/  ft_cutoff_hz: -3/')" \
  "re:controller.yaml:[0-9]+: signals.ft_cutoff_hz: -3: expected a cutoff in \[0, 40\) Hz"
expect "bad safety value" "$(variant s2 good 's/^  max_missed_cycles: 2/  max_missed_cycles: -1/')" \
  "safety.max_missed_cycles"
expect "missing configuration file" "$work/none.yaml" "none.yaml: (file): does not exist"
# --law FILE replaces the configuration's law_config (scripts/tune-gains): the file given is the
# one loaded and checked, not the configuration's.
expect "--law names a missing file" "$work/good.yaml" "no-such-law.yaml: (file): does not exist" \
  -- --law "$work/no-such-law.yaml"
lawbad=$(variant l1 law '/^ff:/,/^[a-z]/s/^  gain: \[[^,]*, /  gain: [9, /')
expect "--law's file is the one checked" "$work/good.yaml" "re:l1/law.yaml:[0-9]+: ff.gain" \
  -- --law "$(dirname "$lawbad")/law.yaml"

# --- issue 15: bad input refused before anything starts ---
rc=0
"$bin" --config "$work/good.yaml" --check > "$work/out.txt" 2> "$work/err.txt" || rc=$?
if [ "$rc" -eq 0 ] && grep -q "check passed" "$work/out.txt" && grep -q "nothing was opened" "$work/out.txt"; then
  echo "ok   --check of the shipped configuration: $(cat "$work/out.txt")"
else
  echo "FAIL --check of the shipped configuration: exit $rc"; cat "$work/out.txt" "$work/err.txt"; fail=1
fi
mkdir -p "$work/folder"
expect "a folder as the configuration" "$work/folder" "folder: (file): is a folder, expected a file"
e1=$(variant e1 good 's/^method: .*/method: ff/'); : > "$work/e1/law.yaml"
expect "an empty law file" "$e1" "e1/law.yaml: (file): is empty, expected a YAML mapping"
expect "ff.gain 1e300 in the list" \
  "$(variant r1 law '/^ff:/,/^[a-z]/s/^  gain: \[[^,]*, /  gain: [1e300, /')" \
  "re:law.yaml:[0-9]+: ff.gain\[0\]: expected a value in \[0, 5\] N m per N m, got 1e\+300"
expect "wall margin 100 rad" "$(variant r2 good 's/^  wall_margin_rad: 0.1 /  wall_margin_rad: 100 /')" \
  "re:controller.yaml:[0-9]+: safety.wall_margin_rad: 100: expected a value in \[0.005, 0.5\] rad"
expect "safety value with its line" \
  "$(variant r3 good 's/^  torque_rate_limit_nm_per_s: 200/  torque_rate_limit_nm_per_s: 1e9/')" \
  "re:controller.yaml:[0-9]+: safety.torque_rate_limit_nm_per_s: 1e\+09: expected a value in"
expect "negative rated torque" "$(variant r4 bus_map '/joint: SC1/s/rated_torque_mnm: 300/rated_torque_mnm: -300/')" \
  "re:bus_map.yaml:[0-9]+: drives\[0\].rated_torque_mnm: value -300 out of range"
expect "a rated torque beyond its physical range" \
  "$(variant r6 bus_map '/joint: SC1/s/rated_torque_mnm: 300/rated_torque_mnm: 3000000/')" \
  "re:bus_map.yaml:[0-9]+: drives\[0\].rated_torque_mnm: value 3000000 out of range \[1, 20000\]"
expect "a missing EDS before the interface" \
  "$(variant r5 bus_map '/joint: SC1/s#eds: [^,]*,#eds: no_such.eds,#')" "no_such.eds: does not exist"
expect "an unwritable --log before the interface" "$work/good.yaml" \
  "--log: /nonexistent/signals.csv: the folder /nonexistent does not exist" -- --log /nonexistent/signals.csv
expect "an unwritable --log-bus before the interface" "$work/good.yaml" \
  "--log-bus: $work/folder: is a folder, expected a file path" -- --log-bus "$work/folder"
# A URDF mass "nan": urdfdom reads it as 0, which was reported as "mass 0 kg must be positive".
mkdir -p "$work/u1"
sed '0,/<mass value="[^"]*"/s//<mass value="nan"/' "$src/urdf/exoskeleton.urdf" > "$work/u1/exo.urdf"
sed "s#^urdf: .*#urdf: $work/u1/exo.urdf#" "$src/config/exoskeleton.yaml" > "$work/u1/exoskeleton.yaml"
sed "s#^exoskeleton: .*#exoskeleton: $work/u1/exoskeleton.yaml#" "$work/good.yaml" > "$work/u1/controller.yaml"
expect "a URDF mass nan" "$work/u1/controller.yaml" \
  "re:exo.urdf:[0-9]+: link '[a-z0-9_]+': <mass value=\"nan\">: expected finite numbers"

[ "$fail" -eq 0 ] || exit 1
echo "all configuration errors refused with the file and key named"
