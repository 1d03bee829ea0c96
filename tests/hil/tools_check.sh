#!/usr/bin/env bash
# exo-drive-emu and exo-bringup check everything they read before the interface is opened
# (docs/architecture.md "Bad input"; issue 15): --check passes on the shipped bus map without
# CAN, and a missing EDS, a folder or an empty file as the bus map, and a fault on a node that is
# not emulated are refused with exit status 2 and a message naming the file, whether or not
# --check is given (the interface named here does not exist, so a message about it means the
# input was not checked first). exo-candecode and exo-candiff refuse a folder as their log
# (they read it as an empty log, exit 0 and 1, before 2026-12-24).
# Usage: tools_check.sh EXO_DRIVE_EMU EXO_BRINGUP SOURCE_DIR EXO_CANDECODE EXO_CANDIFF
set -uo pipefail
emu=${1:?usage}; bringup=${2:?usage}; src=${3:?usage}; decode=${4:?usage}; diff=${5:?usage}
work=$(mktemp -d /tmp/exo-tools-check.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail=0
# expect STATUS REGEX CMD...: CMD must exit STATUS with its output matching REGEX.
expect() {
  local want=$1 regex=$2; shift 2
  "$@" > "$work/out" 2>&1 </dev/null; local rc=$?
  if [ "$rc" -ne "$want" ] || ! grep -qE -- "$regex" "$work/out"; then
    echo "FAIL: $* -> exit $rc (want $want):"; head -3 "$work/out"; fail=1
  else
    echo "ok: $(basename "$1") ${*:2} -> $(head -1 "$work/out")" | cut -c1-220
  fi
}
for tool in "$emu" "$bringup"; do
  expect 0 "check passed: .*bus_map.yaml.*nothing was opened" "$tool" --can vcan0 --check
done
sed -e "s#\.\./devices/#$src/config/devices/#" -e "/joint: EL2/s#eds: [^,]*,#eds: no_such.eds,#" \
  "$src/config/can/bus_map.yaml" > "$work/map.yaml"
cmp -s "$work/map.yaml" "$src/config/can/bus_map.yaml" && { echo "FAIL: the EDS edit changed nothing"; fail=1; }
mkdir -p "$work/folder"
: > "$work/empty.yaml"
for tool in "$emu" "$bringup"; do
  expect 2 "no_such.eds" "$tool" --can vcan0 --bus-map "$work/map.yaml"
  expect 2 "folder: \(file\): is a folder, expected a file" "$tool" --can vcan0 --bus-map "$work/folder"
  expect 2 "empty.yaml: \(file\): is empty" "$tool" --can vcan0 --bus-map "$work/empty.yaml" --check
done
expect 2 "--fault: node 44 is not one of the drives emulated on vcan0" "$emu" --can vcan0 --fault 44:2310@1
expect 2 "folder: \(file\): is a folder, expected a file" "$decode" "$work/folder"
expect 2 "folder: \(file\): is a folder, expected a file" "$diff" "$work/folder" "$work/folder"
exit $fail
