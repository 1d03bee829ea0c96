#!/usr/bin/env bash
# exo-bench's quick sweep (every experiment: one subject, one trial, two methods, a few seconds
# of each task) on the real binaries over vcan0 (run under scripts/vcan-run): every run measured
# from its logs, every measure finite and within its physical range (exo-bench's own check,
# exit 0), every report and table written, and a second analysis of the kept logs gives the
# same measures; then the flexibility sweep as two shards (--shard 1/2, 2/2: the same seeds run
# again) merged (exo-bench merge) gives a table identical to the unsharded one (the same seeds
# give the same table).
# Every subject runs in its own fitted exoskeleton (exo-fit-exoskeleton, OUT/fit/subjectN/), and
# each run keeps the exoskeleton it ran with.
# Usage: quick_vcan.sh EXO_SIM EXO_CONTROLLER EXO_KINEMATICS SRC EXO_FIT_EXOSKELETON
set -uo pipefail
sim=${1:?usage}; ctl=${2:?usage}; kin=${3:?usage}; src=${4:?usage}; fit=${5:?usage}
out=$(mktemp -d /tmp/exo-bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
cd "$src" || exit 1
bins=(--inside --sim "$sim" --controller "$ctl" --kinematics "$kin" --fit-tool "$fit")
rc=0
/usr/bin/python3 scripts/exo-bench all --quick "${bins[@]}" --out "$out" || rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: exo-bench all --quick exit $rc"; exit 1; }
for i in 1 2; do
  /usr/bin/python3 scripts/exo-bench flexibility --quick "${bins[@]}" --shard "$i/2" \
    --out "$out/shard$i" > "$out/shard$i.log" 2>&1 ||
    { echo "FAIL: shard $i/2"; tail -5 "$out/shard$i.log"; exit 1; }
done
/usr/bin/python3 scripts/exo-bench merge flexibility --out "$out/merged" "$out/shard1" \
  "$out/shard2" || { echo "FAIL: exo-bench merge"; exit 1; }
if ! cmp -s "$out/flexibility/table.json" "$out/merged/flexibility/table.json"; then
  echo "FAIL: shards 1/2 + 2/2 merged differ from the unsharded sweep"
  diff "$out/flexibility/table.json" "$out/merged/flexibility/table.json" | head -20
  exit 1
fi
echo "quick sweep: shards 1/2 + 2/2 merged = the unsharded table (the same seeds, run again)"
/usr/bin/python3 - "$out" "$src" "$kin" <<'PY'
import json, math, sys
from pathlib import Path
out, src, kin = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
sys.path.insert(0, str(src / "scripts"))
from exobench import accuracy, adaptability, bench, fatigue, flexibility, speed
ctx = bench.Context.load(src, kinematics=kin)
bad = []
needles = {"flexibility": ["| ff (bench) |", "| ff (paper) | 13.44 / 11.27", "Ranking:"],
           "adaptability": ["| speed [rad/s] | ff | bas | lowest |", "Ranking: bas"],
           "accuracy": ["| ff (paper) | 3.314 | 2.267 | 3.539 | 1.933 |", "Ranking, trace_circle"],
           "speed": ["| bas+fcm (paper) |", "| ff (bench) |"],
           "fatigue": ["| WO Exo (paper) | 312 | 95.75", "Mean activation relative to WO Exo"]}
index = (out / "index.md").read_text()
# Subject 1's fit: the volunteer table's upper arm and forearm (config/subjects.yaml).
fit_text = (out / "fit/subject1/exoskeleton.yaml").read_text()
for n in ("length: 0.318", "length: 0.261", "length: 0.16625"):
    if n not in fit_text:
        bad.append(f"fit/subject1/exoskeleton.yaml lacks '{n}'")
for e in (flexibility, adaptability, accuracy, speed, fatigue):
    d = out / e.NAME
    if f"[{e.NAME}]({e.NAME}/report.md)" not in index:
        bad.append(f"index.md lacks {e.NAME}")
    report = (d / "report.md").read_text()
    for n in needles[e.NAME]:
        if n not in report:
            bad.append(f"{e.NAME}/report.md lacks '{n}'")
    results = []
    for f in sorted((d / "runs").glob("*/result.json")):
        r = json.loads(f.read_text())
        results.append(r)
        if not (f.parent / "exoskeleton.yaml").exists():
            bad.append(f"{e.NAME}/{f.parent.name}: no exoskeleton.yaml (the fit it ran with)")
        # The measures come from the logs alone: analysing the kept logs again gives them again.
        again = e.analyse(bench.spec_of(r, f.parent), ctx)
        for k, v in again.items():
            if r[k] != json.loads(json.dumps(v)):
                bad.append(f"{e.NAME}/{f.parent.name}: a second analysis differs in {k}")
    methods = sorted({r["method"] for r in results})
    if len(methods) < 2:
        bad.append(f"{e.NAME}: methods {methods}, expected two")
    bad += [f"{e.NAME}: {b}" for b in e.check(results)]
    t = json.loads((d / "table.json").read_text())
    print(f"quick sweep: {e.NAME}: {len(results)} runs of {', '.join(methods)}; "
          + "; ".join(e.summary(t)))
for b in bad:
    print("FAIL", b)
sys.exit(1 if bad else 0)
PY
