#!/usr/bin/env bash
# exo-bench's quick sweep (flexibility, one subject, one trial, ff and bas+fcm, 5 s of the lap)
# on the real binaries over vcan0 (run under scripts/vcan-run): every run measured from its bus
# log, every measure finite and within the sensors' range (exo-bench's own check, exit 0), the
# report and its table written, and a second analysis of the same logs gives the same table;
# then the same sweep as two shards (--shard 1/2, 2/2: the same seeds run again) merged
# (exo-bench merge) gives a table identical to the unsharded one.
# Usage: quick_vcan.sh EXO_SIM EXO_CONTROLLER SRC
set -uo pipefail
sim=${1:?usage}; ctl=${2:?usage}; src=${3:?usage}
out=$(mktemp -d /tmp/exo-bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
cd "$src" || exit 1
rc=0
/usr/bin/python3 scripts/exo-bench flexibility --quick --inside --sim "$sim" --controller "$ctl" \
  --out "$out" || rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: exo-bench exit $rc"; exit 1; }
for i in 1 2; do
  /usr/bin/python3 scripts/exo-bench flexibility --quick --inside --sim "$sim" --controller "$ctl" \
    --shard "$i/2" --out "$out/shard$i" > "$out/shard$i.log" 2>&1 ||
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
/usr/bin/python3 - "$out" "$src" <<'PY'
import json, math, sys
from pathlib import Path
out, src = Path(sys.argv[1]), Path(sys.argv[2])
sys.path.insert(0, str(src / "scripts"))
from exobench import canlog, flexibility
t = json.loads((out / "flexibility/table.json").read_text())
bad = []
if sorted(t) != ["bas+fcm", "ff"]:
    bad.append(f"methods in the table: {sorted(t)}")
for m, cols in t.items():
    for c, (mav, mad) in cols.items():
        if not (math.isfinite(mav) and math.isfinite(mad) and 0 <= mav < 50 and 0 <= mad < 50):
            bad.append(f"{m} {c}: MAV {mav} MAD {mad}")
report = (out / "flexibility/report.md").read_text()
for needle in ("| ff (bench) |", "| ff (paper) | 13.44 / 11.27", "Ranking:"):
    if needle not in report:
        bad.append(f"report.md lacks '{needle}'")
# The measures come from the logs alone: analysing the kept logs again gives the same table.
import yaml
bus_map = yaml.safe_load((src / "config/can/bus_map.yaml").read_text())
counts = canlog.counts_per_rad_from_bus_map(bus_map)
tare = yaml.safe_load((src / "config/controller.yaml").read_text())["signals"]["tare_samples"]
results = []
for f in sorted((out / "flexibility/runs").glob("*/result.json")):
    r = json.loads(f.read_text())
    again = flexibility.analyse(f.parent, src / "config/can/exohil.dbc", counts, tare,
                                r["last_sync"] - r["start_sync"] + 1)
    if again["series"] != r["series"]:
        bad.append(f"{f.parent.name}: a second analysis of bus.log differs")
    results.append(r)
print(f"quick sweep: {len(results)} runs; " + "; ".join(
    f"{m}: F^s_y {cols['F^s_y'][0]:.2f}/{cols['F^s_y'][1]:.2f} N" for m, cols in t.items()))
for b in bad:
    print("FAIL", b)
sys.exit(1 if bad else 0)
PY
