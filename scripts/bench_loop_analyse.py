#!/usr/bin/python3
"""The figures of scripts/bench-loop, from one run's files or from all runs.

  bench_loop_analyse.py run DIR PERIOD_US CYCLES TRACED   one run: prints one line, writes DIR/result.json
  bench_loop_analyse.py summary RESULTS                   medians over the runs listed in RESULTS
                                                          ("HZ DIR" lines)

A run's DIR holds ctl.out (exo-controller's summary), bus.log (candump -l text), ctx (context
switch samples: "epoch sim_vol sim_invol ctl_vol ctl_invol") and, when traced, sim.strace and
ctl.strace (strace -f -ttt). The steady loop is SYNCs 30 % .. 90 % of the bus log's SYNCs.
"""
import json
import re
import statistics
import sys
from collections import Counter

SYNC_ID = "080"


def percentile(values, q):
    if not values:
        return float("nan")
    s = sorted(values)
    k = min(len(s) - 1, max(0, int(round(q * (len(s) - 1)))))
    return s[k]


def read_bus_log(path):
    """(stamp [s], id text) of every frame, in file order."""
    out = []
    try:
        with open(path) as fh:
            for line in fh:
                p = line.split()
                if len(p) != 3 or not p[0].startswith("(") or "#" not in p[2]:
                    continue
                out.append((float(p[0][1:-1]), p[2].split("#", 1)[0]))
    except FileNotFoundError:
        pass
    return out


def controller_summary(path):
    text = open(path).read()
    m = re.search(r"summary: method \S+, (\d+) cycles \(.*?\), run time ([0-9.]+) s", text)
    if not m:
        raise SystemExit(f"bench-loop: no summary in {path}")
    return int(m.group(1)), float(m.group(2))


def count_strace(path, t0, t1):
    """System calls by name started in [t0, t1) (strace -f -ttt lines: 'PID EPOCH name(...')."""
    c = Counter()
    rx = re.compile(r"^(?:\d+\s+)?(\d+\.\d+)\s+([a-z_0-9]+)\(")
    with open(path, errors="replace") as fh:
        for line in fh:
            if "resumed>" in line[:60]:
                continue
            m = rx.match(line)
            if not m:
                continue
            t = float(m.group(1))
            if t0 <= t < t1:
                c[m.group(2)] += 1
    return c


def run(d, period_us, cycles, traced):
    res = {"period_us": period_us, "traced": traced}
    n, wall = controller_summary(f"{d}/ctl.out")
    res["cycles"] = n
    res["wall_s"] = wall
    res["rtf"] = n * period_us * 1e-6 / wall if wall > 0 else float("nan")
    frames = read_bus_log(f"{d}/bus.log")
    syncs = [t for t, i in frames if i == SYNC_ID]
    line = f"real-time factor {res['rtf']:.2f} ({n} cycles in {wall:.2f} s)"
    if len(syncs) >= 20:
        a, b = int(0.3 * len(syncs)), int(0.9 * len(syncs))
        t0, t1 = syncs[a], syncs[b]
        dts = [(syncs[k + 1] - syncs[k]) * 1e3 for k in range(a, b)]
        res["cycle_ms_median"] = statistics.median(dts)
        res["cycle_ms_p99"] = percentile(dts, 0.99)
        res["cycle_ms_max"] = max(dts)
        win = [f for f in frames if t0 <= f[0] < t1]
        res["frames_per_cycle"] = len(win) / (b - a)
        res["window_cycles"] = b - a
        line += (f"; per cycle {res['cycle_ms_median']:.3f} ms median, {res['cycle_ms_p99']:.3f} p99,"
                 f" {res['cycle_ms_max']:.3f} max; {res['frames_per_cycle']:.1f} frames")
        # Context switches between the samples nearest the window's ends.
        try:
            samples = [list(map(float, l.split())) for l in open(f"{d}/ctx") if len(l.split()) == 5]
        except FileNotFoundError:
            samples = []
        # A sample whose read of /proc raced with the process is short (a zero): keep only
        # samples that are monotonic in every counter.
        clean = []
        for smp in samples:
            if all(v > 0 for v in smp[1:]) and (not clean or all(a >= b for a, b in zip(smp, clean[-1]))):
                clean.append(smp)
        inside = [smp for smp in clean if t0 <= smp[0] <= t1]
        if len(inside) >= 2:
            s0, s1 = inside[0], inside[-1]
            k = sum(1 for t in syncs if s0[0] <= t < s1[0])
            if k > 0:
                res["ctx_per_cycle"] = {
                    "sim_voluntary": (s1[1] - s0[1]) / k, "sim_involuntary": (s1[2] - s0[2]) / k,
                    "ctl_voluntary": (s1[3] - s0[3]) / k, "ctl_involuntary": (s1[4] - s0[4]) / k}
                c = res["ctx_per_cycle"]
                line += (f"; context switches per cycle: exo-sim {c['sim_voluntary']:.2f} voluntary +"
                         f" {c['sim_involuntary']:.2f}, exo-controller {c['ctl_voluntary']:.2f} +"
                         f" {c['ctl_involuntary']:.2f}")
        if traced:
            res["syscalls_per_cycle"] = {}
            for who in ("sim", "ctl"):
                cnt = count_strace(f"{d}/{who}.strace", t0, t1)
                per = {k: v / (b - a) for k, v in cnt.most_common()}
                res["syscalls_per_cycle"][who] = per
                total = sum(per.values())
                top = ", ".join(f"{k} {v:.2f}" for k, v in list(per.items())[:8])
                line += f"\n      system calls per cycle, {'exo-sim' if who == 'sim' else 'exo-controller'}: {total:.2f} ({top})"
    with open(f"{d}/result.json", "w") as fh:
        json.dump(res, fh, indent=1)
    print(line)


def summary(results):
    by_rate = {}
    for l in open(results):
        hz, d = l.split()
        by_rate.setdefault(hz, []).append(json.load(open(f"{d}/result.json")))
    for hz, rs in by_rate.items():
        med = lambda k: statistics.median(r[k] for r in rs if k in r) if any(k in r for r in rs) else float("nan")
        period = rs[0]["period_us"]
        print(f"  {hz} Hz ({period / 1000:g} ms cycle), {len(rs)} runs of {rs[0]['cycles']} cycles: "
              f"median real-time factor {med('rtf'):.2f}; per cycle {med('cycle_ms_median'):.3f} ms median,"
              f" {med('cycle_ms_p99'):.3f} p99, {med('cycle_ms_max'):.3f} max; "
              f"{med('frames_per_cycle'):.1f} frames")
        ctx = [r["ctx_per_cycle"] for r in rs if "ctx_per_cycle" in r]
        if ctx:
            m = {k: statistics.median(c[k] for c in ctx) for k in ctx[0]}
            print(f"      context switches per cycle (median): exo-sim {m['sim_voluntary']:.2f} voluntary"
                  f" + {m['sim_involuntary']:.2f} involuntary, exo-controller {m['ctl_voluntary']:.2f}"
                  f" + {m['ctl_involuntary']:.2f}")


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "run" and len(sys.argv) == 6:
        run(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "1")
    elif len(sys.argv) == 3 and sys.argv[1] == "summary":
        summary(sys.argv[2])
    else:
        raise SystemExit(__doc__)
