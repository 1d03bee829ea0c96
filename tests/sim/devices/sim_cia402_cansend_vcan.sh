#!/usr/bin/env bash
# exo-sim's nine emulated drives walked through their CiA 402 states by hand with can-utils
# cansend on vcan0 (no master program), an injected drive fault and its reset, all checked from
# candump -L ("the emulated drives go through their CiA 402 states driven by can-utils
# cansend, and candump shows their TPDOs on every SYNC"):
#   - SDO 0x6060 = 10 (CST) to each node, answered 0x60; NMT start 000#0100;
#   - per cycle: RPDO1 (controlword, target torque 0) to every node, then SYNC 080#;
#     SYNC 1 controlword 0x0000 -> Switch on disabled (0x0040, mask 0x004F),
#     SYNC 2 0x0006 shutdown -> Ready to switch on (0x0021, mask 0x006F),
#     SYNC 3 0x0007 switch on -> Switched on (0x0023), SYNC 4..5 0x000F -> Operation enabled
#     (0x0027);
#   - exo-sim --fault emcy=0x2310:EL2@0.0625 (SYNC 6 = 0.0625 s / 12.5 ms + 1): EMCY
#     086#1023030000000000 after SYNC 6, node 6's TPDO1 shows Fault (0x0008, mask 0x004F; the
#     reaction completes within the SYNC) at SYNC 6 and 7 while the others stay enabled;
#   - SYNC 8 fault reset 0x0080 to node 6 -> Switch on disabled and EMCY 086#0000000000000000;
#     SYNC 9..11 0x0006, 0x0007, 0x000F bring it back to Operation enabled;
#   - every SYNC is answered by TPDO1 and TPDO2 of all nine drives, after the SYNC;
#   - exo-sim --fault bus_passive:vcan0@0.1+0.025 (SYNC 9, ends at SYNC 11): candump (error
#     mask all) shows the error frame CAN_ERR_CRTL rx/tx passive (20000004#0030...) after
#     SYNC 9 and CAN_ERR_CRTL active (20000004#0040...) after SYNC 11: error frames reach
#     every other socket on vcan, as a controller's would.
# UML on a loaded machine is slow: every wait is generous.
# Run under scripts/vcan-run. Usage: sim_cia402_cansend_vcan.sh EXO_SIM SOURCE_DIR
set -euo pipefail
sim=${1:?usage}; src=${2:?usage}
work=$(mktemp -d /tmp/exo-sim-cansend.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT

candump -L -r 8388608 vcan0,0:0,#FFFFFFFF > "$work/live.log" &
pids+=($!)
sleep 0.3
"$sim" --config "$src/config/sim.yaml" --scenario elbow_flexion@1.5 --can vcan0 \
  --fault emcy=0x2310:EL2@0.0625 --fault bus_passive:vcan0@0.1+0.025 2> "$work/sim.err" &
simpid=$!
pids+=($simpid)

# Waits (up to $2 s) until the capture has at least $3 lines matching the extended regex $1.
await_count() {
  local i n
  for ((i = 0; i < $2 * 10; i++)); do
    n=$(grep -c -E -- "$1" "$work/live.log" 2>/dev/null || true)
    [ "${n:-0}" -ge "$3" ] && return 0
    kill -0 "$simpid" 2>/dev/null || { echo "FAIL: exo-sim exited"; cat "$work/sim.err"; exit 1; }
    sleep 0.1
  done
  echo "FAIL: fewer than $3 frames matching '$1' within $2 s"; tail -20 "$work/live.log"
  cat "$work/sim.err"; exit 1
}

await_count ' 709#00$' 120 1
echo "exo-sim booted its drives"
for n in 1 2 3 4 5 6 7 8 9; do
  cansend vcan0 "60$n#2F6060000A000000"          # 0x6060 = 10 (cyclic synchronous torque)
  await_count " 58$n#6060600000000000\$" 30 1
done
echo "0x6060 = 10 confirmed by all nine drives"
cansend vcan0 000#0100                           # NMT start, all nodes
sleep 0.5

syncs=0
# cycle CW [NODE6_CW]: RPDO1 to every node (node 6 may get its own), then SYNC; waits for the
# TPDO1 of all nine drives.
cycle() {
  local cw=$1 cw6=${2:-$1} n c
  for n in 1 2 3 4 5 6 7 8 9; do
    c=$cw; [ "$n" -eq 6 ] && c=$cw6
    cansend vcan0 "20$n#${c:2:2}${c:0:2}0000"
  done
  cansend vcan0 080#
  syncs=$((syncs + 1))
  for n in 1 2 3 4 5 6 7 8 9; do await_count " 18$n#" 30 "$syncs"; done
  await_count " 28[1-9]#" 30 $((syncs * 9))
}
cycle 0000          # SYNC 1: Switch on disabled
cycle 0006          # SYNC 2: Ready to switch on
cycle 0007          # SYNC 3: Switched on
cycle 000F          # SYNC 4: Operation enabled
cycle 000F          # SYNC 5
cycle 000F          # SYNC 6: the injected fault: node 6 Fault
cycle 000F          # SYNC 7: Fault
cycle 000F 0080     # SYNC 8: fault reset (rising edge of bit 7) -> Switch on disabled
cycle 000F 0006     # SYNC 9
cycle 000F 0007     # SYNC 10
cycle 000F 000F     # SYNC 11: Operation enabled again
echo "$syncs SYNCs sent by cansend"
sleep 0.5
kill -INT "$simpid"
rc=0; wait "$simpid" || rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: exo-sim exit status $rc after SIGINT"; cat "$work/sim.err"; exit 1; }
kill -INT "${pids[0]}" 2>/dev/null || true
wait "${pids[0]}" 2>/dev/null || true
grep -E "fault emcy" "$work/sim.err" || true

/usr/bin/python3 - "$work/live.log" <<'PY'
import sys
frames = []
for line in open(sys.argv[1]):
    parts = line.split()
    if len(parts) == 3 and '#' in parts[2]:
        i, d = parts[2].split('#')
        frames.append((int(i, 16), d))
sync_pos = [i for i, (f, d) in enumerate(frames) if f == 0x080]
bad = []
def after(k, cob):
    """Frames with id cob between SYNC k (1-based) and SYNC k+1."""
    lo = sync_pos[k - 1]
    hi = sync_pos[k] if k < len(sync_pos) else len(frames)
    return [d for f, d in frames[lo + 1:hi] if f == cob]
def sw(k, n):
    t = after(k, 0x180 + n)
    if len(t) != 1:
        bad.append(f"SYNC {k}: {len(t)} TPDO1 of node {n}")
        return None
    return int(t[0][2:4] + t[0][0:2], 16)
STATES = {  # name: (mask, value), CiA 402 / canopen-facts.md
    'SOD': (0x4F, 0x40), 'RTSO': (0x6F, 0x21), 'SO': (0x6F, 0x23), 'OE': (0x6F, 0x27),
    'FRA': (0x4F, 0x0F), 'F': (0x4F, 0x08)}
common = ['SOD', 'RTSO', 'SO', 'OE', 'OE', 'OE', 'OE', 'OE', 'OE', 'OE', 'OE']
node6 = ['SOD', 'RTSO', 'SO', 'OE', 'OE', 'F', 'F', 'SOD', 'RTSO', 'SO', 'OE']
if len(sync_pos) != len(common):
    sys.exit(f"FAIL: {len(sync_pos)} SYNCs captured, expected {len(common)}")
for k in range(1, len(common) + 1):
    for n in range(1, 10):
        want = (node6 if n == 6 else common)[k - 1]
        s = sw(k, n)
        mask, value = STATES[want]
        if s is not None and (s & mask) != value:
            bad.append(f"SYNC {k} node {n}: statusword 0x{s:04X}, expected {want} "
                       f"(0x{value:04X} under mask 0x{mask:04X})")
        if len(after(k, 0x280 + n)) != 1:
            bad.append(f"SYNC {k}: no single TPDO2 of node {n}")
emcy = {k: after(k, 0x086) for k in range(1, len(common) + 1)}
if emcy[6] != ['1023030000000000']:
    bad.append(f"SYNC 6: EMCY of node 6 {emcy[6]}, expected 0x2310 register 0x03")
if emcy[8] != ['0000000000000000']:
    bad.append(f"SYNC 8: EMCY of node 6 {emcy[8]}, expected the error reset")
others = [k for k in emcy if k not in (6, 8) and emcy[k]]
if others:
    bad.append(f"unexpected EMCY of node 6 after SYNC {others}")
for n in range(1, 10):
    if n != 6 and any(f == 0x080 + n for f, d in frames):
        bad.append(f"EMCY from node {n}")
errs = {k: after(k, 0x20000004) for k in range(1, len(common) + 1)}
if errs[9] != ['0030000000000000'] or errs[11] != ['0040000000000000']:
    bad.append(f"error frames after SYNC 9 / 11: {errs[9]} / {errs[11]}, expected "
               "CAN_ERR_CRTL passive (0x30) / active (0x40)")
if sum(len(v) for v in errs.values()) != 2:
    bad.append(f"error frames: {errs}")
if bad:
    print("\n".join("FAIL: " + b for b in bad))
    sys.exit(1)
print(f"{len(sync_pos)} SYNCs: every drive's TPDO1 and TPDO2 after each; states "
      "SOD -> RTSO -> SO -> OE for all nine; node 6: EMCY 0x2310, "
      "Fault, fault reset -> SOD + EMCY 0x0000, back to OE; error frames passive at SYNC 9, "
      "active at SYNC 11")
for k in range(1, len(common) + 1):
    print(f"  SYNC {k:2}: " + " ".join(f"{sw(k, n):04X}" for n in range(1, 10)))
PY
