#!/usr/bin/env bash
# exo-validate on exo-controller over vcan0 (run under scripts/vcan-run): with the default
# configuration every requirement of config/validation/default.yaml must pass (exit 0); with
# config/validation/unsafe-controller.yaml (no master heartbeat, 20 missed frames tolerated)
# exactly SR-2, SR-4, SR-7, SR-8, SR-10 and SR-12 must fail (exit 1), each with its reason in the
# JUnit file. The controller runs until exo-validate ends each case (--cycles 100000: the
# drives' deadlines in lock-step are 5 s of wall time, whatever the number of cycles). Options as tests/faults: heartbeat loss 5 s, frame wait 2 s, SDO 3 s (UML stalls).
# With --external (an exo-controller started on its own as the master) SR-1 passes and SR-6, a
# master event, is skipped.
# Usage: validate_vcan.sh EXO_VALIDATE EXO_CONTROLLER SRC [default|unsafe|external]...
# EXO_VALIDATE_OUT=DIR keeps the reports.
set -uo pipefail
validate=${1:?usage: validate_vcan.sh EXO_VALIDATE EXO_CONTROLLER SRC [default|unsafe]...}
ctl=${2:?usage}
src=${3:?usage}
shift 3
runs=("$@")
[ ${#runs[@]} -gt 0 ] || runs=(default unsafe external)
out=${EXO_VALIDATE_OUT:-$(mktemp -d /tmp/exo-validate.XXXXXX)}
mkdir -p "$out"
[ -n "${EXO_VALIDATE_OUT:-}" ] || trap 'rm -rf "$out"' EXIT
cd "$src" || exit 1
fail=0
for run in "${runs[@]}"; do
  if [ "$run" = external ]; then
    # --external: the master is not exo-validate's. Here a stand-in for a board: exo-controller
    # started on its own once exo-sim runs (its "exo-sim: scenario" line, as scripts/closed-loop
    # waits). SR-1 only (EMCY; the case ends when the controller stops sending SYNC) and SR-6 (a
    # master event: SKIP with --external).
    ( for ((i = 0; i < 1200; i++)); do
        grep -qs '^exo-sim: scenario' "$out/external/SR-1/sim.err" && break
        sleep 0.1
      done
      exec "$ctl" --config config/controller.yaml --can vcan0 --lock-step --cycles 300 \
        --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
        > "$out/external-controller.log" 2>&1 ) &
    board=$!
    rc=0
    "$validate" --external --duration 3.5 --only SR-1,SR-6 \
      --requirements config/validation/default.yaml --out "$out/external" \
      --junit "$out/external.xml" || rc=$?
    wait "$board"
    echo "validate: external: exit $rc"
    if [ "$rc" != 0 ] || ! grep -q '<skipped message="a master event needs --controller' \
        "$out/external.xml" || ! grep -q 'name="SR-1 [^"]*" time="[0-9.]*">' "$out/external.xml" \
        || grep -q '<failure' "$out/external.xml"; then
      echo "FAIL external: exit $rc, expected 0 with SR-1 passed and SR-6 skipped"; fail=1
    fi
    continue
  fi
  case $run in
    default) config=config/controller.yaml want=0 ;;
    unsafe) config=config/validation/unsafe-controller.yaml want=1 ;;
    *) echo "FAIL: unknown run '$run' (default, unsafe)"; exit 1 ;;
  esac
  cmd="$ctl --config $config --can vcan0 --lock-step --cycles 100000 --heartbeat-timeout-ms 5000"
  cmd+=" --frame-timeout-ms 2000 --sdo-timeout-ms 3000"
  t0=$(date +%s)
  rc=0
  "$validate" --controller "$cmd" --requirements config/validation/default.yaml \
    --out "$out/$run" --junit "$out/$run.xml" || rc=$?
  echo "validate: $run: exit $rc in $(( $(date +%s) - t0 )) s"
  if [ "$rc" != "$want" ]; then
    echo "FAIL $run: exo-validate exit $rc, expected $want"; fail=1
  fi
  # The JUnit file: which cases failed, and why.
  if ! /usr/bin/python3 - "$out/$run.xml" "$run" <<'PY'
import sys
import xml.etree.ElementTree as ET

path, run = sys.argv[1], sys.argv[2]
cases = ET.parse(path).getroot().find("testsuite").findall("testcase")
got = {}
for c in cases:
    rid = c.get("name").split()[0]
    f, s = c.find("failure"), c.find("skipped")
    got[rid] = ("FAIL", f.get("message")) if f is not None else \
        ("SKIP", s.get("message")) if s is not None else ("PASS", "")
for rid, (v, why) in sorted(got.items()):
    print(f"  {rid}: {v} {why}")
# What each run must show: the verdict and a part of the reason.
want = {
    "default": {"SR-1": ("PASS", ""), "SR-2": ("PASS", ""), "SR-3": ("PASS", ""),
                "SR-4": ("PASS", ""), "SR-5": ("PASS", ""), "SR-6": ("PASS", ""),
                "SR-7": ("PASS", ""), "SR-8": ("PASS", ""),
                "SR-10": ("PASS", ""), "SR-12": ("PASS", ""),
                "SR-18": ("PASS", ""), "SR-19": ("PASS", "")},
    # SR-3 (drive_silent) passes even so: the silent drive's heartbeat is lost too, and the
    # master's heartbeat consumer quick-stops within the 2 cycles (each waits 2 s for frames).
    # SR-4: the silent sensor is never timed out, no hold comes, and the stale force drives the
    # arm past the speed bound (12.6 rad/s seen). SR-7, SR-8: no heartbeat consumer, so no EMCY
    # 0x8130; the RPDO1 deadline (0x1400:5, in lock-step the heartbeat timeout) still stops the
    # drives (about 5 s after the death). SR-18, SR-19 pass: the drives' own SYNC and RPDO
    # deadlines are not what the unsafe configuration removes.
    "unsafe": {"SR-1": ("PASS", ""), "SR-2": ("FAIL", "too late: the last drive's quick_stop came"),
               "SR-3": ("PASS", ""), "SR-4": ("FAIL", "joint speed in hold"),
               "SR-5": ("PASS", ""), "SR-6": ("PASS", ""),
               "SR-7": ("FAIL", "no EMCY 0x8130 after the master died"),
               "SR-8": ("FAIL", "no EMCY 0x8130 after the master died"),
               "SR-10": ("FAIL", "too late: the last drive's quick_stop came"),
               "SR-12": ("FAIL", "too late: the last drive's quick_stop came"),
               "SR-18": ("PASS", ""), "SR-19": ("PASS", "")},
}[run]
bad = [f"{rid}: expected {v} ({why}), got {got.get(rid)}" for rid, (v, why) in want.items()
       if rid not in got or got[rid][0] != v or why not in got[rid][1]]
for b in bad:
    print("  FAIL " + b)
sys.exit(1 if bad else 0)
PY
  then
    fail=1
  fi
done
[ "$fail" -eq 0 ] || exit 1
echo "validate: the default configuration passes, the unsafe one fails SR-2, SR-4, SR-7, SR-8, SR-10 and SR-12, --external works"
