#!/usr/bin/env bash
# The safety supervisor's reactions proven from the CAN log (design brief, Safety: "exo-sim
# injects each of these faults on demand and the tests prove the reaction from the CAN log").
# exo-sim and exo-controller in lock-step over vcan0 (as scripts/closed-loop), one injected fault
# per run after the drives are enabled and the tare is done (the walk takes SYNCs 1-4, the tare
# ends at cycle 16; the faults begin at 1.5 s simulated = SYNC 121 of the bus, docs/simulator.md
# "Fault injection"), the bus captured with candump -L (error frames too) and checked by the
# Python checker below. Cycles are counted as SYNC frames (0x080) in the capture between the
# fault's first evidence and the reaction; bounds: docs/safety.md 3.3 (N = max_missed_cycles = 2):
#   emcy         EMCY 0x2310 from EL2 (node 6): every drive gets quick stop 0x0002 (or disable
#                0x0000) with target torque 0 in the RPDO1 answering that cycle (0 SYNCs between
#                the EMCY frame and the reaction), and no drive is re-enabled afterwards.
#   drive_silent SH2 (node 4) sends nothing for 4 cycles: quick stop to every drive N+1 = 3 SYNCs
#                after its last TPDO1.
#   sensor_silent FA sends nothing for 4 cycles: hold N+1 = 3 cycles after its last reading (the
#                controller's own log: signals.csv and stderr); on the bus every drive keeps
#                controlword 0x000F to the end of the run, the torque is not cut (SC1 and SH1
#                carry the arm's weight) and, once the rate limit has let it get there,
#                equals tau_gravity - D_hold qd (+ walls) from the controller's log.
#   sensor_stuck FA repeats its last reading byte for byte: hold K = stuck_cycles = 80 cycles
#                after the last live reading (the K-th repeat), the same checks as sensor_silent.
#   bus_off      vcan0 bus-off for 3 s (error frame CAN_ERR_BUSOFF from exo-sim, longer than a
#                cycle's 2 s wait for its frames): the supervisor's first fault is `bus off`; the
#                master cannot send while bus-off, so the quick stop (torque 0) is every drive's
#                first RPDO1 after CAN_ERR_RESTARTED (0 SYNCs between), no enable ever after.
#   bus_off_short the same for 0.2 s (bus-off and back within one cycle's wait): the same checks.
#   sigint       SIGINT to exo-controller mid-run (no fault): before it exits every drive gets a
#                safe controlword (0x0002 or 0x0000) with torque 0, and no drive's last TPDO1
#                statusword shows Operation enabled (0x27 under 0x6F).
# Issue 13 (docs/safety.md "Fault reaction requirements" SR-9..SR-17; not in the default list,
# ctest exo_faults_issue13_vcan names them):
#   rpdo_loss    SH2's RPDOs dropped before the drive: its deadline 0x1400:5 (lock-step: the
#                heartbeat timeout, 5000 ms) trips EMCY 0x8250 in [D, D + 1 s] after the last
#                RPDO1 it took (capture timestamps); quick stop of every drive 0 SYNCs after it.
#   tpdo_delay   SH2's TPDOs 4 SYNCs late: drive timeout, quick stop N+1 = 3 SYNCs after the
#                last TPDO1 on time.
#   tpdo_duplicate SH2's TPDOs twice: no fault, every cycle's q_SH2 is that cycle's TPDO1.
#   tpdo_length  SH2's TPDO1 with DLC 6 for 4 SYNCs: not taken, quick stop N+1 = 3 SYNCs after
#                the last 8-byte one.
#   drive_reboot SH2 boots up mid-run: quick stop of every drive 0 SYNCs after its boot-up.
#   sensor_drift FA's force bias drifts at 20 N/s: hold 0 cycles after its first reading at the
#                range.
#   sensor_swap  UA and FA answer on each other's ids from power-on (a swapped cable): the
#                bring-up's identity read refuses it, exit 1, no drive ever enabled.
#   hard_stop    15 N m on EL2 towards its upper stop / jerk: the person's 20 N m for 0.1 s at
#   jerk         the elbow: hold 0 cycles after the supervisor's qd exceeds 5 rad/s, no quick
#                stop, EL2 within 0.05 rad of its limit.
# The bounds can be tightened by env EXO_FAULTS_MUTATE=1 (each bound minus one, every case must
# then fail: the checks can fail; tests/faults/README.md).
# Run under scripts/vcan-run. Usage: faults_vcan.sh EXO_SIM EXO_CONTROLLER SRC [CASE...]
set -uo pipefail
sim_bin=${1:?usage: faults_vcan.sh EXO_SIM EXO_CONTROLLER SRC [CASE...]}
ctl_bin=${2:?usage}
src=${3:?usage}
shift 3
cases=("$@")
[ ${#cases[@]} -gt 0 ] ||
  cases=(emcy drive_silent sensor_silent sensor_stuck bus_off bus_off_short sigint)
work=${EXO_FAULTS_OUT:-$(mktemp -d /tmp/exo-faults.XXXXXX)}
mkdir -p "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap 'cleanup; [ -n "${EXO_FAULTS_OUT:-}" ] || rm -rf "$work"' EXIT
cd "$src" || exit 1
fail=0
t_all=$(date +%s)
# Extra exo-controller options of the next run() (later options win).
ctl_extra=()
# Cases whose requirement the current controller does not meet (findings, tests/faults/README.md):
# their checks run unchanged and must fail (XFAIL); passing (XPASS) fails the script.
xfail=()

# run CASE CYCLES SIGINT_AT_SYNC FAULT...: one lock-step run; SIGINT_AT_SYNC 0 = no signal.
run() {
  local name=$1 cycles=$2 sigint_at=$3; shift 3
  local d=$work/$name
  mkdir -p "$d"
  local fault_args=()
  for f in "$@"; do fault_args+=(--fault "$f"); done
  # 64 MiB of socket buffer: candump writes a line per frame and falls behind the lock-step
  # loop; what it has not written yet waits in its socket (and is written before it stops).
  candump -L -r 67108864 "vcan0,0:0,#FFFFFFFF" > "$d/candump.log" &
  local cap=$!
  pids+=($cap)
  sleep 0.2
  "$sim_bin" --config config/sim.yaml --scenario elbow_flexion@1.5 --can vcan0 --seed 3 \
    "${fault_args[@]}" 2> "$d/sim.err" &
  local sim=$!
  pids+=($sim)
  # exo-sim builds its scene first (seconds under User-Mode Linux): wait for node 9's boot-up.
  local i
  for ((i = 0; i < 600; i++)); do
    grep -q ' 709#00$' "$d/candump.log" && break
    kill -0 "$sim" 2>/dev/null || break
    sleep 0.1
  done
  if ! grep -q ' 709#00$' "$d/candump.log"; then
    echo "FAIL $name: exo-sim did not boot its drives"; tail -5 "$d/sim.err"; fail=1
    kill "$sim" "$cap" 2>/dev/null; wait "$sim" "$cap" 2>/dev/null; return
  fi
  # Heartbeat loss 5 s, frames and SDO answers waited for 2 s / 3 s: User-Mode Linux on a loaded
  # machine stalls processes for seconds (docs/controller.md; as tests/controller/runtime).
  local t0 rc=0
  t0=$(date +%s.%N)
  "$ctl_bin" --config config/controller.yaml --can vcan0 --lock-step --cycles "$cycles" \
    --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
    "${ctl_extra[@]}" --log "$d/signals.csv" > "$d/controller.out" 2> "$d/controller.err" &
  local ctl=$!
  pids+=($ctl)
  if [ "$sigint_at" -gt 0 ]; then
    for ((i = 0; i < 3000; i++)); do
      kill -0 "$ctl" 2>/dev/null || break
      # The controller's own row count (its signal log's writer flushes every 10 ms): the
      # capture would be the wrong clock, candump lags behind a loop this fast.
      [ -f "$d/signals.csv" ] && [ "$(wc -l < "$d/signals.csv")" -gt "$sigint_at" ] && break
      sleep 0.1
    done
    kill -INT "$ctl" 2>/dev/null
  fi
  wait "$ctl" || rc=$?
  echo "$rc" > "$d/controller.rc"
  sleep 0.3
  kill -INT "$sim" 2>/dev/null; wait "$sim" 2>/dev/null
  # candump writes line by line and lags behind the lock-step loop (one wake-up per cycle, about
  # 1 ms under User-Mode Linux): let it write out what its socket holds before it is stopped.
  local prev=-1 cur k
  for ((k = 0; k < 150; k++)); do
    cur=$(stat -c %s "$d/candump.log"); [ "$cur" = "$prev" ] && break; prev=$cur; sleep 0.2
  done
  kill -INT "$cap" 2>/dev/null; wait "$cap" 2>/dev/null
  pids=()
  echo "faults: $name: exo-controller exit $rc after $(/usr/bin/python3 -c \
"import sys; print(round(float(sys.argv[2]) - float(sys.argv[1]), 1))" "$t0" "$(date +%s.%N)") s"
  if ! /usr/bin/python3 - "$name" "$d" "${EXO_FAULTS_MUTATE:-0}" <<'PY'
import sys

name, d, mutate = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
JOINTS = ["SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3"]
N = 2                      # safety.max_missed_cycles (config/controller.yaml)
# docs/safety.md 3.1 defaults (config/controller.yaml leaves them): D_hold per joint [N m s/rad].
D_HOLD = [2, 2, 0.5, 1, 0.05, 0.1, 0.03, 0.02, 0.008]
SAFE = (0x0002, 0x0000)    # quick stop, disable voltage
CAN_ERR_FLAG, CAN_ERR_CRTL, CAN_ERR_BUSOFF, CAN_ERR_RESTARTED = 0x20000000, 0x4, 0x40, 0x100
errors = []


def bound(b):
    """The documented bound, or one less with EXO_FAULTS_MUTATE=1 (each check must then fail)."""
    return b - 1 if mutate else b


def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what)
    if not ok:
        errors.append(what)


def le16(data, i):
    return int(data[2 * i + 2:2 * i + 4] + data[2 * i:2 * i + 2], 16)


def s16(v):
    return v - 0x10000 if v & 0x8000 else v


# The capture as events: (index, kind, node/id, fields); `sync` = SYNCs seen before this frame.
ev = []
sync = 0
for line in open(f"{d}/candump.log"):
    p = line.split()
    if len(p) != 3 or '#' not in p[2]:
        continue
    cob_s, data = p[2].split('#', 1)
    cob = int(cob_s, 16)
    if cob & CAN_ERR_FLAG:
        ev.append({"sync": sync, "kind": "err", "class": cob & 0x1FFFFFFF, "data": data})
        continue
    if cob == 0x080:
        sync += 1
        ev.append({"sync": sync, "kind": "sync"})
    elif 0x201 <= cob <= 0x209 and len(data) == 8:
        ev.append({"sync": sync, "kind": "rpdo1", "node": cob - 0x200, "cw": le16(data, 0),
                   "tq": s16(le16(data, 2)), "t": float(p[0].strip("()"))})
    elif 0x181 <= cob <= 0x189 and len(data) >= 4:
        ev.append({"sync": sync, "kind": "tpdo1", "node": cob - 0x180, "sw": le16(data, 0),
                   "len": len(data) // 2, "data": data, "t": float(p[0].strip("()"))})
    elif 0x281 <= cob <= 0x289 and len(data) >= 8:
        v = int(data[6:8] + data[4:6] + data[2:4] + data[0:2], 16)
        ev.append({"sync": sync, "kind": "tpdo2", "node": cob - 0x280,
                   "v": v - (1 << 32) if v & 0x80000000 else v})
    elif 0x701 <= cob <= 0x709:
        ev.append({"sync": sync, "kind": "nmt", "node": cob - 0x700, "data": data})
    elif 0x081 <= cob <= 0x089 and len(data) >= 4:
        ev.append({"sync": sync, "kind": "emcy", "node": cob - 0x080, "code": le16(data, 0),
                   "t": float(p[0].strip("()"))})
    elif cob in (0xE7, 0xE8, 0xF1, 0xF2, 0xED, 0xEE):
        ev.append({"sync": sync, "kind": "sensor", "id": cob, "data": data})
print(f"faults: {name}: {sync} SYNCs, {len(ev)} frames checked")

ctl_rc = int(open(f"{d}/controller.rc").read())
err = open(f"{d}/controller.err").read()
out = open(f"{d}/controller.out").read()
tare_cycle = None
for line in out.splitlines():
    if "summary: tare done at cycle" in line:
        tare_cycle = int(line.split("at cycle")[1].split()[0])

# Controller cycles (signals.csv) and their SYNC on the bus: the run's cycles are its last SYNCs
# before the shutdown; cycle c of the log is matched below by the first enabled cycle.
rows, col = [], None
try:
    for line in open(f"{d}/signals.csv"):
        if line.startswith('#'):
            continue
        f = line.rstrip('\n').split(',')
        if col is None:
            col = {n: i for i, n in enumerate(f)}
            continue
        rows.append(f)
except FileNotFoundError:
    pass

# Common: all nine drives reached Operation enabled before any fault (else nothing is proven).
first_enabled = {}
for e in ev:
    if e["kind"] == "tpdo1" and e["sw"] & 0x6F == 0x27 and e["node"] not in first_enabled:
        first_enabled[e["node"]] = e["sync"]
if name != "sensor_swap":  # refused before any drive is enabled: nothing else to prove
    check(len(first_enabled) == 9,
          f"all nine drives reached Operation enabled ({len(first_enabled)}/9)")
all_enabled_sync = max(first_enabled.values()) if first_enabled else 10**9


def first_after(pred, after_idx):
    for i in range(after_idx + 1, len(ev)):
        if pred(ev[i]):
            return i
    return None


def reaction_per_drive(ev_idx, label, limit):
    """Every drive's first RPDO1 after event ev_idx with a safe controlword: SYNCs in between
    within limit, target torque 0 there and in every later RPDO1, never re-enabled."""
    worst = -1
    for n in range(1, 10):
        j = first_after(lambda e: e["kind"] == "rpdo1" and e["node"] == n and e["cw"] in SAFE,
                        ev_idx)
        if j is None:
            check(False, f"node {n} ({JOINTS[n - 1]}): no safe controlword after {label}")
            continue
        cycles = ev[j]["sync"] - ev[ev_idx]["sync"]
        worst = max(worst, cycles)
        later = [e for e in ev[j:] if e["kind"] == "rpdo1" and e["node"] == n]
        bad_tq = [e["tq"] for e in later if e["tq"] != 0]
        bad_cw = [e["cw"] for e in later if e["cw"] not in SAFE]
        check(cycles <= limit and not bad_tq and not bad_cw,
              f"node {n} ({JOINTS[n - 1]}): controlword 0x{ev[j]['cw']:04X} torque {ev[j]['tq']} "
              f"{cycles} SYNC(s) after {label} (bound {limit}); later: {len(later) - 1} RPDO1s, "
              f"non-zero torque {len(bad_tq)}, non-safe controlword {len(bad_cw)}")
    return worst


def last_status_not_enabled():
    last = {}
    for e in ev:
        if e["kind"] == "tpdo1":
            last[e["node"]] = e["sw"]
    left = [n for n, sw in sorted(last.items()) if sw & 0x6F == 0x27]
    check(len(last) == 9 and not left,
          "no drive's last TPDO1 statusword shows Operation enabled (last: " +
          ", ".join(f"{n}:0x{sw:04X}" for n, sw in sorted(last.items())) + ")")


def tare_before(fault_sync):
    # The controller's cycle 1 is the first SYNC after the walk; the tare ends at tare_cycle.
    check(tare_cycle is not None and all_enabled_sync + tare_cycle < fault_sync,
          f"tare done (cycle {tare_cycle}) and drives enabled (SYNC {all_enabled_sync}) before the "
          f"fault (SYNC {fault_sync})")


figure = ""
if name == "emcy":
    i = first_after(lambda e: e["kind"] == "emcy" and e["node"] == 6 and e["code"] != 0, -1)
    check(i is not None, "EMCY from node 6 (EL2) in the capture")
    if i is not None:
        print(f"  EMCY 0x{ev[i]['code']:04X} from node 6 after SYNC {ev[i]['sync']}")
        tare_before(ev[i]["sync"])
        w = reaction_per_drive(i, "the EMCY frame", bound(0))
        figure = f"EMCY -> quick stop of all 9 drives: {w} SYNC(s)"
    check(ctl_rc == 3, f"exo-controller exit 3 (supervisor tripped), got {ctl_rc}")
    check("supervisor: emergency (node 6" in err,
          "stderr names the EMCY: 'supervisor: emergency (node 6'")
    last_status_not_enabled()
elif name in ("drive_silent", "tpdo_delay"):
    # Its last TPDO1 before the gap: the TPDO1 of node 4 followed by the longest run of SYNCs.
    t4 = [k for k, e in enumerate(ev) if e["kind"] == "tpdo1" and e["node"] == 4]
    gaps = [(ev[b]["sync"] - ev[a]["sync"], a) for a, b in zip(t4, t4[1:])]
    gap, i = max(gaps) if gaps else (0, None)
    check(i is not None and gap >= 4, f"node 4 (SH2) silent: {gap} SYNCs between two TPDO1s")
    if i is not None:
        print(f"  node 4's last TPDO1 before the gap after SYNC {ev[i]['sync']}")
        tare_before(ev[i]["sync"])
        w = reaction_per_drive(i, "node 4's last TPDO1", bound(N + 1))
        figure = f"last TPDO1 of the silent drive -> quick stop of all 9 drives: {w} SYNC(s)"
    check(ctl_rc == 3, f"exo-controller exit 3 (supervisor tripped), got {ctl_rc}")
    check("supervisor: drive timeout" in err, "stderr names it: 'supervisor: drive timeout'")
    last_status_not_enabled()
elif name in ("sensor_silent", "sensor_stuck"):
    silent = name == "sensor_silent"
    K = 80                 # safety.stuck_cycles (config/controller.yaml)
    fa = [k for k, e in enumerate(ev) if e["kind"] == "sensor" and e["id"] in (0xE7, 0xE8)]
    if silent:
        gaps = [(ev[b]["sync"] - ev[a]["sync"], a) for a, b in zip(fa, fa[1:])]
        gap, i = max(gaps) if gaps else (0, None)
        check(i is not None and gap >= 4, f"FA silent on the bus: {gap} SYNCs between two readings")
    else:
        # Per SYNC, FA's two response frames; the last SYNC whose reading differs from the one
        # before is the last live reading, every later one a byte-for-byte repeat of it.
        per = {}
        for k in fa:
            per.setdefault(ev[k]["sync"], []).append(ev[k]["data"])
        syncs = sorted(per)
        changed = [b for a, b in zip(syncs, syncs[1:]) if per[a] != per[b]]
        last_live = changed[-1] if changed else None
        repeats = len([x for x in syncs if last_live is not None and x > last_live])
        i = next((k for k in fa if ev[k]["sync"] == last_live), None)
        check(i is not None and repeats >= K + 5,
              f"FA stuck on the bus: last live reading after SYNC {last_live}, {repeats} repeats")
    check(col is not None and rows, "the controller's signal log (signals.csv) has rows")
    if i is not None and col is not None and rows:
        fault_sync = ev[i]["sync"]
        tare_before(fault_sync)
        fresh = [int(r[col["sensors_fresh"]]) for r in rows]
        state = [r[col["state"]] for r in rows]
        cyc = [int(r[col["cycle"]]) for r in rows]
        # FA is sensor 1 (UA FA HA): its bit in sensors_fresh.
        if silent:
            miss = [k for k in range(1, len(rows)) if not fresh[k] & 2 and fresh[k - 1] & 2]
            check(bool(miss), "signals.csv: FA stops being fresh")
        else:
            # Controller cycle c answers SYNC c + (the walk's SYNCs): 117 <-> SYNC 121 in every
            # run; the last live reading's row.
            c_live = fault_sync - all_enabled_sync
            miss = [k + 1 for k in range(len(rows)) if cyc[k] == c_live]
            check(bool(miss) and all(f & 2 for f in fresh),
                  f"signals.csv: FA fresh in every cycle; last live reading = cycle {c_live}")
        hold = next((k for k, s in enumerate(state) if s != "running"), None)
        check(hold is not None and state[hold] == "hold",
              f"signals.csv: the supervisor leaves running for hold "
              f"(first state {state[hold] if hold is not None else 'none'})")
        if miss and hold is not None:
            last = miss[0] - 1
            cycles = cyc[hold] - cyc[last]
            # Silent: N+1 cycles after the last reading. Stuck: the K-th reading identical to
            # the one before, K cycles (1 s) after the last live one (the supervisor logs value
            # K; counting the live reading as the first identical one would give K-1: 80 seen).
            b = bound(N + 1) if silent else bound(K)
            check(cycles <= b, f"hold {cycles} cycle(s) after FA's last live reading (cycle "
                  f"{cyc[last]} -> {cyc[hold]}; bound {b})")
            figure = f"last live FA reading -> hold: {cycles} cycle(s) (signals.csv)"
            others = sorted(set(state[hold:]) - {"hold"})
            check(not others, f"the state stays hold to the end of the run (also: {others})")
            kind = "sensor timeout" if silent else "sensor stuck"
            check("-> quick stop" not in err and f"supervisor: {kind} (sensor 1" in err,
                  f"stderr: '{kind} (sensor 1' -> hold, no quick stop")
            # Torque in hold: tau_gravity - D_hold qd (+ walls), reached through the rate limit
            # (2.5 N m per cycle; <= 32 cycles, docs/safety.md 3.3): from 40 cycles after the
            # entry on. Tolerance 0.05 N m: the walls add K_w (q - w) only near a limit (reported
            # per joint), the rest is the log's 6 significant digits.
            dev = [0.0] * 9
            for r in rows[hold + 40:]:
                for j, jn in enumerate(JOINTS):
                    want = (float(r[col["tau_gravity_" + jn]]) -
                            D_HOLD[j] * float(r[col["qd_" + jn]]))
                    dev[j] = max(dev[j], abs(float(r[col["tau_out_" + jn]]) - want))
            check(max(dev) <= 0.05, "tau_out = tau_gravity - D_hold qd in hold (max |diff| per "
                  "joint [N m]: " + " ".join(f"{v:.3f}" for v in dev) + ")")
        # On the bus: every RPDO1 of every drive from the fault to the run's last cycle says
        # enable (0x000F); the controller's own shutdown after --cycles is the first other one.
        after = [e for e in ev if e["kind"] == "rpdo1" and e["sync"] >= fault_sync]
        first_other = next((e for e in after if e["cw"] != 0x000F), None)
        run_end = all_enabled_sync + (cyc[-1] if cyc else 0)
        end_sync = first_other["sync"] if first_other else sync
        check(end_sync >= run_end - 2,
              f"controlword 0x000F to every drive from the fault (SYNC {fault_sync}) to the end of "
              f"the run (first other controlword after SYNC {end_sync}, run's last cycle near SYNC "
              f"{run_end})")
        # SC1 and SH1 carry the arm's weight (tau_gravity about 19 and 7 N m = 650 and 230 per
        # mille of 30 N m): in hold their torque must stay well above zero (100 per mille).
        sh = [abs(e["tq"]) for e in after if e["node"] in (1, 3) and e["sync"] < end_sync - 1]
        check(sh and min(sh) >= 100,
              f"gravity support kept: SC1/SH1 |target torque| >= 100 per mille in hold "
              f"(min {min(sh) if sh else None} per mille)")
    check(ctl_rc == 3, f"exo-controller exit 3 (the supervisor left running), got {ctl_rc}")
elif name in ("bus_off", "bus_off_short"):
    i = first_after(lambda e: e["kind"] == "err" and e["class"] & CAN_ERR_BUSOFF, -1)
    check(i is not None, "error frame CAN_ERR_BUSOFF in the capture")
    if i is not None:
        tare_before(ev[i]["sync"])
        r = first_after(lambda e: e["kind"] == "err" and e["class"] & CAN_ERR_RESTARTED, i)
        check(r is not None, "error frame CAN_ERR_RESTARTED after it")
        if r is not None:
            print(f"  bus-off after SYNC {ev[i]['sync']}, restarted after SYNC {ev[r]['sync']}")
            during = [e for e in ev[i + 1:r] if e["kind"] == "rpdo1"]
            check(not [e for e in during if e["cw"] not in SAFE],
                  f"no enable RPDO1 while bus-off ({len(during)} RPDO1s sent)")
            # The master cannot send while bus-off (SendStatus::kBusOff): the quick stop the
            # supervisor latched (0 cycles) is the first RPDO1 of every drive after the restart,
            # before any further SYNC (the cycle's RPDO1s go out after its frame wait).
            w = reaction_per_drive(r, "the restart (CAN_ERR_RESTARTED)", bound(0))
            figure = (f"bus-off for {ev[r]['sync'] - ev[i]['sync']} SYNC(s); restart -> quick "
                      f"stop of all 9 drives: {w} SYNC(s)")
    check(ctl_rc == 3, f"exo-controller exit 3 (supervisor tripped), got {ctl_rc}")
    first_fault = next((ln for ln in err.splitlines()
                        if "supervisor:" in ln and "-> running" not in ln), "")
    check("supervisor: bus off" in first_fault,
          f"the supervisor's first fault is 'bus off' (stderr: '{first_fault.strip()}')")
    last_status_not_enabled()
elif name == "sigint":
    check("signal 2: bringing every drive to a safe state" in err + out,
          "exo-controller reports SIGINT ('signal 2: bringing every drive to a safe state')")
    check(ctl_rc == 0,
          f"exo-controller exit 0 (no trip, every drive confirmed disabled), got {ctl_rc}")
    # The shutdown: from the first non-enable RPDO1 on, every drive's RPDO1s are safe with
    # torque 0, and each drive got one.
    i = first_after(lambda e: e["kind"] == "rpdo1" and e["cw"] not in (0x000F, 0x0007, 0x0006)
                    and e["sync"] > all_enabled_sync, -1)
    check(i is not None, "a shutdown controlword after the drives were enabled")
    if i is not None:
        print(f"  shutdown from SYNC {ev[i]['sync']} (SIGINT sent at about SYNC 300)")
        w = reaction_per_drive(i - 1, "the first shutdown RPDO1", bound(0))
        figure = f"SIGINT -> quick stop of all 9 drives {w} SYNC(s) apart at most"
    last_status_not_enabled()
elif name == "rpdo_loss":
    # SR-9. exo-sim drops node 4's RPDOs from SYNC 121 on; the controller keeps sending them and
    # cannot tell. The drive's own deadline (0x1400:5, written by the bring-up: in lock-step the
    # heartbeat timeout, 5000 ms here, docs/controller.md) is counted on exo-sim's wall clock
    # from the last RPDO1 it took: EMCY 0x8250 no earlier than D and within D + SLACK, then its
    # 0x6007 reaction (3: quick stop, Switch on disabled) and the supervisor's quick stop of
    # every drive within 1 SYNC. This EMCY comes from the drive's own clock (its deadline is
    # checked whenever exo-sim polls, not at a SYNC), so it can land after the controller has
    # read that cycle's inputs and written its RPDOs; the controller then sees it in the next
    # cycle's inputs and reacts there (the EMCY row of 3.3 is 0 cycles from the cycle whose
    # inputs hold the EMCY). CI saw 1 SYNC once under load (2026-12-24); 0 in quiet runs.
    D, SLACK = 5000.0, 1000.0
    s121 = next((k for k, e in enumerate(ev) if e["kind"] == "sync" and e["sync"] == 121), None)
    last = None
    if s121 is not None:
        last = max((k for k in range(s121) if ev[k]["kind"] == "rpdo1" and ev[k]["node"] == 4),
                   default=None)
    i = first_after(lambda e: e["kind"] == "emcy" and e["node"] == 4 and e["code"] == 0x8250,
                    s121 if s121 is not None else -1)
    check(last is not None and i is not None,
          "node 4's last RPDO1 before SYNC 121 and its EMCY 0x8250 (RPDO timeout) after it")
    if last is not None and i is not None:
        tare_before(121)
        sent = [e for e in ev[s121:i] if e["kind"] == "rpdo1" and e["node"] == 4]
        check(len(sent) >= 10, f"the controller kept sending node 4's RPDO1 ({len(sent)} frames "
              "until the EMCY): only the drive's deadline can see the loss")
        ms = (ev[i]["t"] - ev[last]["t"]) * 1000.0
        upper = D - 1 if mutate else D + SLACK
        check(D <= ms <= upper, f"EMCY 0x8250 {ms:.0f} ms after the last RPDO1 node 4 took "
              f"(deadline {D:.0f} ms, bound [{D:.0f}, {upper:.0f}] ms; "
              f"{ev[i]['sync'] - ev[last]['sync']} SYNCs)")
        j = first_after(lambda e: e["kind"] == "tpdo1" and e["node"] == 4, i)
        check(j is not None and ev[j]["sw"] & 0x6F != 0x27 and
              ev[j]["sync"] - ev[i]["sync"] <= bound(1),
              f"node 4 leaves Operation enabled (0x6007 = 3) by the next SYNC (statusword "
              f"0x{ev[j]['sw'] if j is not None else 0:04X})")
        w = reaction_per_drive(i, "node 4's EMCY 0x8250", bound(1))
        figure = (f"last RPDO1 taken -> EMCY 0x8250: {ms:.0f} ms ({ev[i]['sync'] - ev[last]['sync']}"
                  f" SYNCs); EMCY -> quick stop of all 9 drives: {w} SYNC(s)")
    # Node 4 never gets the shutdown's disable voltage (its RPDOs are lost): it stays in Quick
    # stop active, holding (0x605A = 6), and the controller says so: exit 4, not confirmed.
    check(ctl_rc == 4, f"exo-controller exit 4 (node 4 cannot be confirmed disabled), got {ctl_rc}")
    check("supervisor: emergency (node 4" in err, "stderr: 'supervisor: emergency (node 4'")
    check("node 4 (SH2) still Quick stop active" in err,
          "stderr: 'DRIVES NOT CONFIRMED DISABLED: node 4 (SH2) still Quick stop active'")
    last_status_not_enabled()
elif name == "tpdo_length":
    # SR-12. Node 4's TPDOs go out with DLC 6 from SYNC 121 (TPDO1 is 8 bytes: the torque actual
    # is cut): the master must not take a PDO shorter than its mapping (CiA 301), so TPDO1 is
    # missing from then on: drive timeout, quick stop N+1 = 3 SYNCs after the last full one.
    t4 = [k for k, e in enumerate(ev) if e["kind"] == "tpdo1" and e["node"] == 4]
    short = next((k for k in t4 if ev[k]["len"] != 8), None)
    check(short is not None, "node 4's TPDO1 with a wrong DLC in the capture")
    if short is not None:
        i = max(k for k in t4 if k < short)
        print(f"  node 4's last 8-byte TPDO1 after SYNC {ev[i]['sync']}, DLC "
              f"{ev[short]['len']} from SYNC {ev[short]['sync']}")
        tare_before(ev[i]["sync"])
        w = reaction_per_drive(i, "node 4's last 8-byte TPDO1", bound(N + 1))
        figure = f"last full-length TPDO1 -> quick stop of all 9 drives: {w} SYNC(s)"
    check(ctl_rc == 3, f"exo-controller exit 3 (supervisor tripped), got {ctl_rc}")
    check("supervisor: drive timeout" in err, "stderr names it: 'supervisor: drive timeout'")
    last_status_not_enabled()
elif name == "tpdo_duplicate":
    # SR-11. Every TPDO of node 4 twice from SYNC 121 to the end: the same values twice are no
    # fault, and the controller must use each cycle's own TPDO1 (not the copy of the one
    # before): signals.csv's q_SH2 of cycle c equals node 4's TPDO1 position after the SYNC of
    # cycle c, in every cycle; no supervisor fault, enable to every drive to the end.
    per = {}
    for e in ev:
        if e["kind"] == "tpdo1" and e["node"] == 4:
            per.setdefault(e["sync"], []).append(e["data"])
    doubled = [k for k, v in per.items() if k >= 121 and len(v) == 2 and v[0] == v[1]]
    check(len(doubled) >= 100, f"node 4's TPDO1 twice, identical, after {len(doubled)} SYNCs")
    check(col is not None and rows, "the controller's signal log (signals.csv) has rows")
    if col is not None and rows:
        tare_before(121)
        stale = []
        compared = 0
        for r in rows:
            c = int(r[col["cycle"]])
            got = per.get(c + all_enabled_sync)
            if not got:
                continue
            v = int(got[-1][10:12] + got[-1][8:10] + got[-1][6:8] + got[-1][4:6], 16)
            v = v - (1 << 32) if v & 0x80000000 else v
            q_bus = v * 2 * 3.141592653589793 / (16384 * 100)
            compared += 1
            if abs(float(r[col["q_SH2"]]) - q_bus) > 1e-5:
                stale.append(c)
        check(compared >= 150 and len(stale) <= bound(0),
              f"q_SH2 of every cycle is that cycle's TPDO1 ({compared} cycles compared, "
              f"{len(stale)} differ{': first ' + str(stale[:5]) if stale else ''}; bound "
              f"{bound(0)})")
        figure = f"cycles on a stale or wrong SH2 position: {len(stale)} of {compared}"
    faults = [ln for ln in err.splitlines() if "supervisor:" in ln and "missed frame" not in ln
              and "-> running" not in ln]
    check(len(faults) <= bound(0), f"no supervisor fault ({len(faults)}: {faults[:2]})")
    check(ctl_rc == 0, f"exo-controller exit 0 (no trip), got {ctl_rc}")
elif name == "drive_reboot":
    # SR-13. Node 4 (SH2) resets at SYNC 121: boot-up 704#00, its dictionary back at power-on
    # (no CST mode, no 0x6007 = 3, no heartbeat), pre-operational: no more TPDOs. The drive is
    # not the one the bring-up configured: every drive must get quick stop with torque 0 in the
    # RPDO1s answering that cycle (0 SYNCs after the boot-up frame) and none is re-enabled.
    i = first_after(lambda e: e["kind"] == "nmt" and e["node"] == 4 and e["data"] == "00" and
                    e["sync"] > all_enabled_sync, -1)
    check(i is not None, "node 4's boot-up (704#00) mid-run in the capture")
    if i is not None:
        print(f"  node 4's boot-up after SYNC {ev[i]['sync']}")
        tare_before(ev[i]["sync"])
        w = reaction_per_drive(i, "node 4's boot-up", bound(0))
        figure = f"boot-up -> quick stop of all 9 drives: {w} SYNC(s)"
        later = [e for e in ev[i:] if e["kind"] == "tpdo1" and e["node"] == 4]
        check(not later, f"node 4 sends no TPDO1 after its boot-up ({len(later)}): "
              "nobody restarted it")
        # The other eight confirm their stop on the bus; node 4 cannot (pre-operational, no
        # TPDO): the controller must not claim it disabled, so exit 4 ("could not be confirmed
        # disabled"), not 0 or 3.
        last = {}
        for e in ev:
            if e["kind"] == "tpdo1":
                last[e["node"]] = e["sw"]
        left = [n for n, sw in sorted(last.items()) if n != 4 and sw & 0x6F == 0x27]
        check(len(last) == 9 and not left,
              f"the other drives' last TPDO1 statusword is not Operation enabled (left: {left})")
    check(ctl_rc == 4, f"exo-controller exit 4 (tripped; node 4 cannot confirm its stop), got "
          f"{ctl_rc}")
    first_fault = next((ln for ln in err.splitlines() if "supervisor:" in ln and
                        "missed frame" not in ln), "")
    check("heartbeat lost (joint 3" in first_fault and "-> quick stop" in first_fault,
          f"the first supervisor fault is node 4 lost (its boot-up): '{first_fault.strip()}'")
elif name in ("sensor_drift", "sensor_swap"):
    # The readings of FA (0xE7/0xE8) and UA (0xF1/0xF2) per SYNC, decoded (protocol.md 9).
    def reading(sync_no, r1, r2):
        a = [e["data"] for e in ev if e["kind"] == "sensor" and e["sync"] == sync_no and
             e["id"] == r1]
        b = [e["data"] for e in ev if e["kind"] == "sensor" and e["sync"] == sync_no and
             e["id"] == r2]
        if len(a) != 1 or len(b) != 1:
            return None
        f = [s16(int(a[0][2 + 4 * k:6 + 4 * k], 16)) / 50.0 for k in range(3)]
        return f, int(b[0][10:12], 16)
    if name == "sensor_drift":
        check(col is not None and rows, "the controller's signal log (signals.csv) has rows")
        state = [r[col["state"]] for r in rows] if rows else []
        cyc = [int(r[col["cycle"]]) for r in rows] if rows else []
        hold = next((k for k, st in enumerate(state) if st != "running"), None)
        tare_before(121)
        # SR-14. FA's force bias drifts at 20 N/s from SYNC 121: invisible to the supervisor
        # until the reading reaches the range (50 N) or its overload flag: then hold at once
        # (the "sensor range" row: 0 cycles). Measured: how long the drift went unnoticed.
        sat = None
        for k in range(121, sync + 1):
            r = reading(k, 0xE7, 0xE8)
            if r and (max(abs(x) for x in r[0]) >= 50.0 or r[1] & 0x07):
                sat = k
                break
        check(sat is not None, f"FA's drifting reading reaches its range (SYNC {sat})")
        if sat is not None and hold is not None:
            c_sat = sat - all_enabled_sync
            cycles = cyc[hold] - c_sat
            check(cycles <= bound(0), f"hold {cycles} cycle(s) after FA's first reading at its "
                  f"range (cycle {c_sat} -> {cyc[hold]}; bound {bound(0)}; the drift began "
                  f"{c_sat - (121 - all_enabled_sync)} cycles before)")
            figure = (f"drift onset -> FA at 50 N: {sat - 121} SYNCs; -> supervisor leaves "
                      f"running: {cyc[hold] - (121 - all_enabled_sync)} cycles ({state[hold]})")
        check(hold is not None, "the supervisor leaves running")
    else:
        # SR-15. UA and FA answer on each other's ids from power-on (a swapped cable). The
        # bring-up's identity read (0x02 on each command id) gets FA's serial number on UA's
        # ids and refuses before the CiA 402 walk enables any drive: exit 1, no enable.
        def serial_on(r1, r2):
            for i, e in enumerate(ev):
                if e["kind"] == "sensor" and e["id"] == r1 and e["data"].startswith("02"):
                    nxt = next((x for x in ev[i + 1:] if x["kind"] == "sensor" and
                                x["id"] == r2), None)
                    if nxt is None:
                        return None
                    raw = bytes.fromhex(e["data"][2:] + nxt["data"])
                    return raw.split(b"\0")[0].decode("ascii", "replace")
            return None
        on_ua = serial_on(0xF1, 0xF2)
        print(f"  identity answers: on UA's ids {on_ua!r}, on FA's ids {serial_on(0xE7, 0xE8)!r}")
        check(on_ua == "EXOHIL-FA-0002",
              f"the sensor on UA's ids answers with FA's serial number ({on_ua!r})")
        check(ctl_rc == 1, f"exo-controller exit 1 (bring-up refused), got {ctl_rc}")
        check("REFUSED, no drive enabled" in err and
              "answers with serial number 'EXOHIL-FA-0002' (the bus map's FA)" in err,
              "stderr: 'REFUSED, no drive enabled: sensor UA ... answers with serial number "
              "'EXOHIL-FA-0002' (the bus map's FA)'")
        enables = [e for e in ev if e["kind"] == "rpdo1" and e["cw"] == 0x000F]
        check(len(enables) <= bound(0) and not first_enabled,
              f"enable controlwords on the bus: {len(enables)} (bound {bound(0)}); drives in "
              f"Operation enabled: {len(first_enabled)}")
        figure = f"swapped cable -> refused at the bring-up, {len(enables)} enable(s)"
elif name in ("hard_stop", "jerk"):
    # SR-16 / SR-17. hard_stop: 15 N m on EL2 towards its upper limit (2.7053 rad) from SYNC 121,
    # to the end: the joint slams into its hard stop. jerk: the person's 20 N m pulse at the
    # elbow for 0.1 s. Either drives joints past the velocity limit (5 rad/s): the supervisor
    # must go to hold in the cycle its own input (signals.csv: the filtered qd it is given)
    # first shows |qd| > 5 rad/s or q beyond a limit by more than 0.05 rad (0 cycles, 3.3),
    # never quick stop (hold keeps the arm's weight: SC1/SH1 torque), and EL2 must not pass its
    # URDF limit by more than 0.05 rad in any TPDO1 (the stop, and the walls, hold).
    RAD = 2 * 3.141592653589793 / (16384 * 100)
    V_LIMIT, TOL, EL2_UP = 5.0, 0.05, 2.70526034059121
    pos = {}
    for e in ev:
        if e["kind"] == "tpdo1" and e["node"] == 6 and e["len"] == 8:
            v = int(e["data"][10:12] + e["data"][8:10] + e["data"][6:8] + e["data"][4:6], 16)
            pos[e["sync"]] = (v - (1 << 32) if v & 0x80000000 else v) * RAD
    q_max = max((v for k, v in pos.items() if k >= 121), default=None)
    tare_before(121)
    if name == "hard_stop":
        check(q_max is not None and q_max >= EL2_UP - 0.01,
              f"EL2 reaches its upper stop (max {q_max:.5f} rad, limit {EL2_UP:.5f})")
    check(q_max is not None and q_max <= EL2_UP + TOL,
          f"EL2 never beyond its limit by more than {TOL} rad (max {q_max:.5f} rad)")
    check(col is not None and rows, "the controller's signal log (signals.csv) has rows")
    if col is not None and rows:
        state = [r[col["state"]] for r in rows]
        cyc = [int(r[col["cycle"]]) for r in rows]
        first = None
        for k, r in enumerate(rows):
            if cyc[k] < 121 - all_enabled_sync:
                continue
            if max(abs(float(r[col["qd_" + jn]])) for jn in JOINTS) > V_LIMIT:
                first = k
                break
        hold = next((k for k, st in enumerate(state) if st != "running"), None)
        check(first is not None and hold is not None,
              f"the supervisor's input shows |qd| > {V_LIMIT} rad/s (cycle "
              f"{cyc[first] if first is not None else None}) and it leaves running (cycle "
              f"{cyc[hold] if hold is not None else None})")
        if first is not None and hold is not None:
            cycles = cyc[hold] - cyc[first]
            check(cycles <= bound(0) and state[hold] == "hold",
                  f"hold {cycles} cycle(s) after the first cycle with |qd| > {V_LIMIT} rad/s "
                  f"(cycle {cyc[first]} -> {cyc[hold]}, state {state[hold]}; bound {bound(0)})")
            figure = (f"fault -> |qd| > 5 rad/s: {cyc[first] - (121 - all_enabled_sync)} cycles;"
                      f" -> hold: {cycles} cycle(s); EL2 max {q_max:.4f} rad (limit "
                      f"{EL2_UP:.4f})")
            others = sorted(set(state[hold:]) - {"hold"})
            check(not others, f"hold to the end of the run, no quick stop (also: {others})")
        after = [e for e in ev if e["kind"] == "rpdo1" and e["sync"] >= 121]
        end = next((e["sync"] for e in after if e["cw"] != 0x000F), sync)
        sh = [abs(e["tq"]) for e in after if e["node"] in (1, 3) and e["sync"] < end - 1]
        check(end >= all_enabled_sync + cyc[-1] - 2,
              f"controlword 0x000F to every drive to the end of the run (first other after SYNC "
              f"{end})")
        check(sh and min(sh) >= 100, f"gravity support kept: SC1/SH1 |target torque| >= 100 per "
              f"mille (min {min(sh) if sh else None})")
    check("-> quick stop" not in err, "stderr: no quick stop")
    check(ctl_rc == 3, f"exo-controller exit 3 (the supervisor left running), got {ctl_rc}")
else:
    check(False, f"unknown case {name}")

if figure:
    print(f"faults: {name}: FIGURE {figure}")
print(f"faults: {name}: {'PASS' if not errors else 'FAIL (' + str(len(errors)) + ' check(s))'}")
sys.exit(1 if errors else 0)
PY
  then
    if [[ " ${xfail[*]} " == *" $name "* ]]; then
      echo "faults: $name: XFAIL (a known finding of tests/faults/README.md: the requirement is"\
        "not met by the controller; the check stays as it is)"
      return
    fi
    fail=1
    echo "--- $name: exo-controller stderr (tail):"; tail -15 "$d/controller.err"
    echo "--- $name: exo-controller stdout (tail):"; tail -8 "$d/controller.out"
    echo "--- $name: exo-sim (tail):"; tail -8 "$d/sim.err"
    return
  fi
  if [[ " ${xfail[*]} " == *" $name "* ]]; then
    echo "faults: $name: XPASS: the finding is fixed; take it off the xfail list (and the README)"
    fail=1
  fi
}

for c in "${cases[@]}"; do
  case $c in
    emcy) run emcy 260 0 emcy=0x2310:EL2@1.5 ;;
    drive_silent) run drive_silent 260 0 drive_silent:SH2@1.5+0.05 ;;
    sensor_silent) run sensor_silent 220 0 sensor_silent:FA@1.5+0.05 ;;
    sensor_stuck) run sensor_stuck 260 0 sensor_stuck:FA@1.5 ;;
    # 3 s: longer than a lock-step cycle's wait for its frames (--frame-timeout-ms 2000), so
    # the cycle's Read() sees the bus still bus-off.
    bus_off) run bus_off 260 0 bus_off:vcan0@1.5+3 ;;
    # 0.2 s: bus-off and back to error active while the cycle waits for its frames (a real
    # controller's restart-ms); the supervisor must still see it (tests/faults/README.md).
    bus_off_short) run bus_off_short 260 0 bus_off:vcan0@1.5+0.2 ;;
    sigint) run sigint 100000 300 ;;
    rpdo_loss) run rpdo_loss 100000 0 rpdo_loss:SH2@1.5 ;;
    tpdo_delay) run tpdo_delay 260 0 tpdo_delay=4:SH2@1.5 ;;
    tpdo_duplicate) run tpdo_duplicate 300 0 tpdo_duplicate:SH2@1.5 ;;
    tpdo_length) run tpdo_length 260 0 tpdo_length=6:SH2@1.5+0.05 ;;
    # The rebooted drive never answers again: every later cycle waits the whole frame timeout
    # for its TPDO1 (80 quick-stop cycles x 2 s); 250 ms keeps the case near 30 s.
    drive_reboot) ctl_extra=(--frame-timeout-ms 250); run drive_reboot 200 0 drive_reboot:SH2@1.5
      ctl_extra=() ;;
    sensor_drift) run sensor_drift 420 0 sensor_drift=20:FA@1.5 ;;
    sensor_swap) run sensor_swap 300 0 sensor_swap=UA:FA@0 ;;
    hard_stop) run hard_stop 400 0 hard_stop=15:EL2@1.5 ;;
    jerk) run jerk 300 0 jerk=20:EL2@1.5+0.1 ;;
    *) echo "FAIL: unknown case '$c' (emcy drive_silent sensor_silent sensor_stuck bus_off" \
         "bus_off_short sigint rpdo_loss tpdo_delay tpdo_duplicate tpdo_length drive_reboot" \
         "sensor_drift sensor_swap hard_stop jerk)"; fail=1 ;;
  esac
done
echo "faults: ${#cases[@]} case(s) in $(( $(date +%s) - t_all )) s"
[ "$fail" -eq 0 ] || exit 1
echo "faults: every reaction proven from the CAN log"
