#!/usr/bin/env bash
# The F/T tare measures zero load (issue 17 item 3; docs/safety.md "The tare"): exo-sim and
# exo-controller in lock-step over vcan0 (as scripts/closed-loop), bas+fcm, elbow_flexion@1.5,
# with the person's hold lengthened to 2 s (human.hold_s; every other key as config/sim.yaml) so
# that the arm rests in the cuffs for 1.2 s after the straps have engaged (straps.attach_s 0.45 s,
# engage_s 0.1 s), and trial seed 1 (its donning offsets preload the straps when they close). Checks, from the controller's signal log (signals.csv: the tared, low-pass
# filtered wrench w_<cuff>_<axis>) joined on the SYNC number with exo-sim's ground truth
# (truth.csv: ft_<cuff>_<axis>, the true strap wrench in the same sensor frame, before noise):
#   1. the tare is done before the straps engage (its SYNC's simulated time < attach_s);
#   2. before attach_s the true strap wrench is exactly zero (the donning phase);
#   3. at rest after the engagement (t in [attach_s + engage_s + 0.25 s, hold_s - 0.05 s]) the
#      sensed and the true force agree within 0.5 N on every axis of every cuff, row by row,
#      the truth passed through the controller's own 10 Hz low-pass (the sensor's noise is
#      0.05 N SD, quantum 0.02 N; 0.5 N is the issue's figure for "within the sensor's
#      accuracy at rest"), torques within 0.05 N m; the means over the window are printed;
#   4. the straps carry a load there (some true force axis above 0.5 N at some cuff: the trial's
#      donning offsets), else 3 would hold trivially.
# Then the negative control, the set-up before issue 17 (straps engaged from t = 0, the loose
# tare of 30 N / 3 N m / 0.3 rad): the same comparison must FAIL by more than 0.5 N on some axis
# (the tare took the exoskeleton's sag into the straps as zero), so the check can tell.
# Run under scripts/vcan-run. Usage: tare_zero_load_vcan.sh EXO_SIM EXO_CONTROLLER SRC
set -uo pipefail
exo_sim=${1:?usage} exo_ctl=${2:?usage} src=${3:?usage}
work=$(mktemp -d /tmp/exo-tare.XXXXXX)
trap 'rm -rf "$work"' EXIT
hold_s=2.0

# configs LABEL ATTACH_S TARE_LOOSE: sim.yaml and controller.yaml copies with absolute paths.
configs() {
  /usr/bin/python3 - "$src" "$work/$1" "$2" "$3" "$hold_s" <<'PY'
import os, re, sys
src, out, attach, loose, hold = sys.argv[1:6]
os.makedirs(out, exist_ok=True)
cfg = os.path.join(src, "config")
sim = open(os.path.join(cfg, "sim.yaml")).read()
for key, rel in (("bus_map", "can/bus_map.yaml"), ("exoskeleton", "exoskeleton.yaml"),
                 ("subjects", "subjects.yaml"), ("scenarios", "scenarios")):
    sim = re.sub(rf"(\n  {key}:) *\S+", rf"\1 {os.path.join(cfg, rel)}", sim, count=1)
sim = re.sub(r"\n  hold_s: *\S+", f"\n  hold_s: {hold}", sim, count=1)
sim = re.sub(r"\n  attach_s: *\S+", f"\n  attach_s: {attach}", sim, count=1)
if float(attach) == 0.0:
    sim = re.sub(r"\n  engage_s: *\S+", "\n  engage_s: 0", sim, count=1)
open(os.path.join(out, "sim.yaml"), "w").write(sim)
ctl = open(os.path.join(cfg, "controller.yaml")).read()
for key in ("bus_map", "exoskeleton", "law_config"):
    ctl = re.sub(rf"\n{key}: *(\S+)", lambda m: f"\n{key}: {os.path.join(cfg, m.group(1))}", ctl,
                 count=1)
if loose == "1":
    for key, v in (("tare_max_force_spread_n", 30.0), ("tare_max_torque_spread_nm", 3.0),
                   ("tare_max_joint_motion_rad", 0.3)):
        ctl = re.sub(rf"\n  {key}: *\S+", f"\n  {key}: {v}", ctl, count=1)
open(os.path.join(out, "controller.yaml"), "w").write(ctl)
PY
}

# run LABEL: exo-sim + exo-controller, 200 cycles (2.5 s simulated).
run() {
  local d="$work/$1"
  "$exo_sim" --config "$d/sim.yaml" --scenario elbow_flexion@1.5 --can vcan0 --seed 3 --trial-seed 1 \
    --log-truth "$d/truth.csv" 2> "$d/sim.err" &
  local sim=$!
  for ((i = 0; i < 600; i++)); do
    grep -q '^exo-sim: scenario' "$d/sim.err" && break
    kill -0 "$sim" 2>/dev/null || break
    sleep 0.1
  done
  local rc=0
  "$exo_ctl" --config "$d/controller.yaml" --can vcan0 --method bas+fcm --lock-step --cycles 200 \
    --heartbeat-timeout-ms 5000 --frame-timeout-ms 2000 --sdo-timeout-ms 3000 \
    --log "$d/signals.csv" > "$d/controller.out" 2> "$d/controller.err" || rc=$?
  sleep 0.2
  kill -INT "$sim" 2>/dev/null; wait "$sim" 2>/dev/null
  [ "$rc" = 0 ] || { echo "FAIL $1: exo-controller exit $rc"; cat "$d/controller.err"; return 1; }
}

# compare LABEL EXPECT(agree|differ) ATTACH_S ENGAGE_S
compare() {
  /usr/bin/python3 - "$work/$1" "$2" "$3" "$4" "$hold_s" <<'PY'
import sys
d, expect, attach, engage, hold = sys.argv[1], sys.argv[2], *map(float, sys.argv[3:6])
def table(path):
    header, rows = None, []
    for line in open(path):
        if line.startswith('#'):
            continue
        if header is None:
            header = line.strip().split(','); continue
        rows.append(line.strip().split(','))
    return {n: i for i, n in enumerate(header)}, rows
tc, truth = table(f"{d}/truth.csv")
sc, sig = table(f"{d}/signals.csv")
truth = {int(r[tc["sync"]]): r for r in truth if r[tc["cycles_since_sync"]] == "0"}
ok = True
# The controller counts cycles from its activation, exo-sim SYNCs from the first one of the
# bring-up (the CiA 402 walk's): the offset is where the logged joint positions (encoder
# counts) match the true ones best; the exoskeleton moves in the walk's sag, the strap
# engagement and the person's lead-in, so the match is unique.
joints = [n[2:] for n in sc if n.startswith("q_")]
def mismatch(off):
    e = [sum((float(r[sc["q_" + j]]) - float(truth[int(r[sc["cycle"]]) + off][tc["exo_q_" + j]])) ** 2
             for j in joints) for r in sig if int(r[sc["cycle"]]) + off in truth]
    return sum(e) / len(e) if len(e) > 100 else float("inf")
ranked = sorted((mismatch(off), off) for off in range(0, 40))
offset = ranked[0][1]
print(f"     SYNC = controller cycle + {offset} (mean squared q mismatch {ranked[0][0]:.3g} rad^2, "
      f"next best {ranked[1][0]:.3g} at +{ranked[1][1]})")
def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok = ok and cond
tare_cycle = None
for line in open(f"{d}/controller.out"):
    if "summary: tare done at cycle" in line:
        tare_cycle = int(line.split("at cycle")[1].split()[0])
axes = ["fx", "fy", "fz", "tx", "ty", "tz"]
rows = [(r, truth[int(r[sc["cycle"]]) + offset]) for r in sig
        if int(r[sc["cycle"]]) + offset in truth]
tare_row = [t for s, t in rows if s[sc["signals"]] == "1"]  # the first tared cycle
tare_t = float(tare_row[0][tc["t_s"]]) if tare_row else float("inf")
lo, hi = attach + engage + 0.25, hold - 0.05
if expect == "agree":
    check(tare_cycle is not None and tare_t < attach,
          f"tare done (cycle {tare_cycle}, simulated t {tare_t:.4f} s) before the straps engage at {attach} s")
    pre = [t for s, t in rows if float(t[tc["t_s"]]) < attach]
    worst_pre = max((abs(float(t[tc[f"strap_{c}_{a}"]])) for t in pre for c in ("UA", "FA", "HA")
                     for a in axes), default=float("nan"))
    check(len(pre) > 0 and worst_pre == 0.0, f"true strap wrench before attach_s: max |.| {worst_pre}")
# The sensed wrench is low-pass filtered by the controller (signals.ft_cutoff_hz, 10 Hz,
# second-order Butterworth by the bilinear transform with pre-warping, docs/safety.md 2.2), from
# rest at zero at its first tared cycle: the truth goes through the same filter from the same
# cycle (it is 0 then: before attach_s), so the comparison is like with like (the raw truth
# leads the filtered reading by its lag: up to 0.7 N row by row in the settling straps).
import math
period, fc = 0.0125, 10.0
k = math.tan(math.pi * fc * period)
n = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
b0, b1, b2 = k * k * n, 2.0 * k * k * n, k * k * n
a1, a2 = 2.0 * (k * k - 1.0) * n, (1.0 - math.sqrt(2.0) * k + k * k) * n
tared = [(s, t) for s, t in rows if s[sc["signals"]] == "1"]
filtered = {}
for c in ("UA", "FA", "HA"):
    for a in axes:
        x1 = x2 = y1 = y2 = 0.0
        for s, t in tared:
            x = float(t[tc[f"ft_{c}_{a}"]])
            y = b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
            x2, x1, y2, y1 = x1, x, y1, y
            filtered[(int(s[sc["cycle"]]), c, a)] = y
win = [(s, t) for s, t in tared if lo <= float(t[tc["t_s"]]) <= hi]
check(len(win) >= 80, f"{len(win)} rest rows with t in [{lo:.2f}, {hi:.2f}] s")
worst, loaded = 0.0, 0.0
for c in ("UA", "FA", "HA"):
    for i, a in enumerate(axes):
        diff = max(abs(float(s[sc[f"w_{c}_{a}"]]) - filtered[(int(s[sc["cycle"]]), c, a)])
                   for s, t in win)
        mean_true = sum(float(t[tc[f"ft_{c}_{a}"]]) for _, t in win) / len(win)
        mean_sensed = sum(float(s[sc[f"w_{c}_{a}"]]) for s, _ in win) / len(win)
        unit = "N" if i < 3 else "N m"
        print(f"     {c} {a}: true {mean_true:8.3f} sensed {mean_sensed:8.3f} {unit} (means), "
              f"max |sensed - filtered true| {diff:.3f} {unit}")
        if i < 3:
            worst = max(worst, diff)
            loaded = max(loaded, max(abs(float(t[tc[f"ft_{c}_{a}"]])) for _, t in win))
        elif expect == "agree":
            check(diff <= 0.05, f"{c} {a} within 0.05 N m")
if expect == "agree":
    check(worst <= 0.5, f"sensed = true force within 0.5 N per axis at rest (worst {worst:.3f} N)")
    check(loaded > 0.5, f"the straps carry load at rest (largest true axis {loaded:.3f} N)")
else:
    check(worst > 0.5, f"negative control: the old tare is biased by more than 0.5 N (worst {worst:.3f} N)")
sys.exit(0 if ok else 1)
PY
}

fail=0
configs new 0.45 0
configs old 0 1
run new || fail=1
run old || fail=1
echo "== tare before the straps engage (config/sim.yaml, config/controller.yaml)"
compare new agree 0.45 0.1 || fail=1
echo "== negative control: strapped from t = 0, loose tare"
compare old differ 0 0 || fail=1
[ "$fail" -eq 0 ] || exit 1
echo "tare at zero load: sensed = true strap force within 0.5 N at rest"
