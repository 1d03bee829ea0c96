#!/usr/bin/python3
"""The judgement of one scripts/soak run (docs/soak.md), from the files the run left in DIR.

  soak_analyse.py DIR --ctl-rc N --sim-rc N --sim-alive 0|1 --t-start T --t-ctl T --t-ctl-end T
                  --t-end T --sim-time S --rate HZ --cycles N --method M --scenario S
                  --rss-bound-mib X --sample-period S

Reads DIR/samples.raw ("epoch sim_s rss hwm anon fds" of exo-sim, then of exo-controller; "-"
where a value was not there), controller.out (the summary), controller.err (faults and warnings
as they happened), sim.err (exo-sim's reports, its master losses, warnings, faults and its
totals). Writes samples.csv, events.csv, summary.txt (key=value) and soak.png; prints the
verdict. Exit 0 when the run passed, 1 when it failed.

The bounds: the warm-up is the first WARMUP_FRACTION of the requested simulated time (bring-up,
tare, the allocator's and the page cache's first touches). After it, VmRSS of each process may
grow by at most --rss-bound-mib (last sample - first sample after the warm-up) and the count of
open file descriptors may not grow at all (no sample above the first after the warm-up).
"""
import argparse
import csv
import math
import re
import sys

WARMUP_FRACTION = 0.10
MIN_SAMPLES_AFTER_WARMUP = 3
PROCS = ("sim", "ctl")
NAMES = {"sim": "exo-sim", "ctl": "exo-controller"}
FIELDS = ("rss", "hwm", "anon", "fds")


def num(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_samples(path, t0):
    rows = []
    try:
        with open(path) as fh:
            for line in fh:
                p = line.split()
                if len(p) != 10:
                    continue
                r = {"wall_s": num(p[0]) - t0, "sim_s": num(p[1])}
                for i, proc in enumerate(PROCS):
                    for j, f in enumerate(FIELDS):
                        r[f"{proc}_{f}"] = num(p[2 + 4 * i + j])
                rows.append(r)
    except FileNotFoundError:
        pass
    return rows


def read_lines(path):
    try:
        with open(path, errors="replace") as fh:
            return [line.rstrip("\n") for line in fh]
    except FileNotFoundError:
        return []


def controller_summary(lines):
    res = {}
    for line in lines:
        if "summary:" not in line:
            continue
        s = line.split("summary:", 1)[1].strip()
        m = re.match(r"method \S+(?: \(passive\))?, (\d+) cycles \(([\d.]+) s at ([\d.]+) Hz", s)
        if m:
            res["cycles"] = int(m.group(1))
            res["sim_s"] = float(m.group(2))
            m2 = re.search(r"run time ([\d.]+) s", s)
            if m2:
                res["run_s"] = float(m2.group(1))
        m = re.match(r"missed frames: TPDO1 (\d+), TPDO2 (\d+), sensor readings (\d+); "
                     r"incomplete cycles (\d+); real-time overruns (\d+)", s)
        if m:
            for k, v in zip(("missed_tpdo1", "missed_tpdo2", "missed_sensor", "incomplete_cycles",
                             "realtime_overruns"), m.groups()):
                res[k] = int(v)
        m = re.match(r"supervisor faults (\d+), warnings (\d+), final state (\S+) \(cause (.*)\), "
                     r"first trip at cycle (\d+)", s)
        if m:
            res["faults"] = int(m.group(1))
            res["warnings"] = int(m.group(2))
            res["final_state"] = m.group(3)
            res["final_cause"] = m.group(4)
            res["first_trip_cycle"] = int(m.group(5))
        m = re.match(r"tare (\S+) at cycle (\d+) \((\d+) restart", s)
        if m:
            res["tare"] = m.group(1)
            res["tare_restarts"] = int(m.group(3))
    for line in lines:
        m = re.search(r"every drive disabled \(statusword confirmed, (\d+) shutdown cycles\)", line)
        if m:
            res["shutdown_cycles"] = int(m.group(1))
    return res


def sim_totals(lines):
    res = {}
    for line in lines:
        if not line.startswith("exo-sim: stopped"):
            continue
        for key, pat in (("cycles", r"cycles (\d+)"), ("sim_s", r"simulated ([\d.]+) s"),
                         ("tx_failed", r"tx failed (\d+)"), ("faults_begun", r"faults begun (\d+)"),
                         ("overcurrent_trips", r"over-current trips (\d+)"),
                         ("master_losses", r"master losses (\d+)"),
                         ("cycles_without_sync", r"cycles without SYNC (\d+)"),
                         ("syncs_dropped", r"SYNCs dropped (\d+)"),
                         ("rpdos_dropped", r"RPDOs dropped (\d+)"),
                         ("drive_reboots", r"drive reboots (\d+)")):
            m = re.search(pat, line)
            if m:
                res[key] = float(m.group(1)) if key == "sim_s" else int(m.group(1))
    return res


# What the processes print on stderr that is not an event.
CTL_BENIGN = (re.compile(r"^exo-controller: note: "),)
# A tare window the controller refused and restarts at start-up: since issue 17 the tare runs
# while the drives hold the still unstrapped exoskeleton after its fall through the CiA 402
# walk, with strict stillness checks, and restarts until it holds still (docs/safety.md 2.1):
# a note of the start-up, not an event of the soak (the tare's completion is in the summary).
CTL_NOTE = re.compile(r"^exo-controller: \[cycle \d+\] tare refused \(.*\), restarting")
SIM_EVENT = re.compile(r"^exo-sim: (no SYNC for|SYNC back|WARNING|fault )")
SIM_NOTE = re.compile(r"^exo-sim: scenario \S+ complete at simulated ([\d.]+) s")


def events(ctl_err, sim_err, period_s, offset_s):
    """(simulated s or nan, process, text, counts) of every event; notes count False."""
    ev = []
    for line in ctl_err:
        if not line.strip() or any(p.match(line) for p in CTL_BENIGN):
            continue
        m = re.match(r"^exo-controller: \[cycle (\d+)\] (.*)$", line)
        t = int(m.group(1)) * period_s + offset_s if m else math.nan
        ev.append((t, "exo-controller", line.split("exo-controller: ", 1)[-1],
                   not CTL_NOTE.match(line)))
    for line in sim_err:
        if SIM_EVENT.match(line):
            m = re.search(r"simulated ([\d.]+)", line)
            ev.append((float(m.group(1)) if m else math.nan, "exo-sim",
                       line.split("exo-sim: ", 1)[-1], True))
        m = SIM_NOTE.match(line)
        if m:
            ev.append((float(m.group(1)), "exo-sim", line.split("exo-sim: ", 1)[-1], False))
    return ev


def lsq_slope(xs, ys):
    n = len(xs)
    if n < 2:
        return math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else math.nan


def fmt(v):
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.3f}".rstrip("0").rstrip(".") if abs(v) < 1e6 else f"{v:.0f}"
    return str(v)


def plot(path, samples, ev, warmup_s, bound_kib, title):
    """RSS, its change since the warm-up's end against the bound, fds; over simulated time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(10, 8), sharex=True,
                                        gridspec_kw={"height_ratios": [3, 2, 2]})
    # Distinct markers and dashes: equal values (the fd counts often are) stay visible.
    styles = {"sim": ("tab:blue", "o", "-"), "ctl": ("tab:orange", "s", "--")}
    for proc in PROCS:
        pts = [(r["sim_s"] / 60, r[f"{proc}_rss"], r[f"{proc}_fds"]) for r in samples
               if not math.isnan(r["sim_s"]) and not math.isnan(r[f"{proc}_rss"])]
        if not pts:
            continue
        x = [p[0] for p in pts]
        colour, marker, dash = styles[proc]
        kw = {"ms": 3, "lw": 1, "color": colour, "marker": marker, "ls": dash, "mfc": "none"}
        ax1.plot(x, [p[1] / 1024 for p in pts], label=f"{NAMES[proc]}", **kw)
        base = next((p[1] for p in pts if p[0] * 60 >= warmup_s), None)
        if base is not None:
            after = [p for p in pts if p[0] * 60 >= warmup_s]
            ax2.plot([p[0] for p in after], [p[1] - base for p in after],
                     label=f"{NAMES[proc]}", **kw)
        ax3.plot(x, [p[2] for p in pts], label=f"{NAMES[proc]}", **kw)
    ax2.axhline(bound_kib, color="red", lw=1, ls="--", label=f"bound (+{bound_kib:.0f} KiB)")
    ax2.set_ylim(-0.25 * bound_kib, 1.25 * bound_kib)
    for ax in (ax1, ax2, ax3):
        ax.axvspan(0, warmup_s / 60, color="0.9", zorder=0)
        for t, who, text, counts in ev:
            if not math.isnan(t):
                ax.axvline(t / 60, color="red" if counts else "0.5", lw=0.8,
                           ls="-" if counts else ":")
        ax.grid(alpha=0.3)
    ax1.text(warmup_s / 120, 0.04, "warm-up", transform=ax1.get_xaxis_transform(), ha="center",
             fontsize=8, color="0.4")
    n_ev = sum(1 for e in ev if e[3])
    if n_ev:
        ax1.plot([], [], color="red", lw=0.8, label=f"events ({n_ev})")
    ax1.set_ylabel("VmRSS [MiB]")
    ax2.set_ylabel("VmRSS change since\nthe warm-up [KiB]")
    ax3.set_ylabel("open file descriptors")
    ax3.set_xlabel("simulated time [min]")
    for ax in (ax1, ax2, ax3):
        ax.legend(loc="center right", fontsize=8)
    ax1.set_ylim(bottom=0)
    ax3.set_ylim(0, max([r[f"{p}_fds"] for r in samples for p in PROCS
                         if not math.isnan(r[f"{p}_fds"])] + [1]) + 2)
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    for k in ("ctl-rc", "sim-rc", "sim-alive", "cycles", "rate"):
        ap.add_argument(f"--{k}", type=int, required=True)
    for k in ("t-start", "t-ctl", "t-ctl-end", "t-end", "sim-time", "rss-bound-mib",
              "sample-period"):
        ap.add_argument(f"--{k}", type=float, required=True)
    ap.add_argument("--method", required=True)
    ap.add_argument("--scenario", required=True)
    a = ap.parse_args()
    d = a.dir
    period_s = 1.0 / a.rate
    samples = read_samples(f"{d}/samples.raw", a.t_ctl)
    ctl_out, ctl_err, sim_err = (read_lines(f"{d}/{f}") for f in
                                 ("controller.out", "controller.err", "sim.err"))
    cs = controller_summary(ctl_out)
    st = sim_totals(sim_err)
    # exo-sim's clock also counts the bring-up's and the shutdown's SYNCs: the controller's cycle
    # k is at exo-sim's simulated k T + offset.
    offset_s = 0.0
    if "cycles" in st and "cycles" in cs:
        offset_s = max(0, st["cycles"] - cs["cycles"] - cs.get("shutdown_cycles", 0)) * period_s
    ev = events(ctl_err, sim_err, period_s, offset_s)

    res = {"scenario": a.scenario, "method": a.method, "rate_hz": a.rate,
           "sim_time_requested_s": a.sim_time, "cycles_requested": a.cycles,
           "wall_s": round(a.t_end - a.t_start, 2),
           "controller_wall_s": round(a.t_ctl_end - a.t_ctl, 2),
           "controller_exit": a.ctl_rc, "sim_exit": a.sim_rc,
           "sim_alive_at_end": a.sim_alive}
    res["cycles"] = cs.get("cycles", 0)
    res["sim_time_reached_s"] = cs.get("sim_s", 0.0)
    res["sim_time_exo_sim_s"] = st.get("sim_s", math.nan)
    if "run_s" in cs and cs.get("cycles"):
        res["loop_wall_per_cycle_ms"] = round(cs["run_s"] / cs["cycles"] * 1e3, 4)
        res["real_time_factor"] = round(cs["sim_s"] / cs["run_s"], 2) if cs["run_s"] > 0 else 0
    for k in ("missed_tpdo1", "missed_tpdo2", "missed_sensor", "incomplete_cycles"):
        res[k] = cs.get(k, -1)
    missed = [cs.get(k) for k in ("missed_tpdo1", "missed_tpdo2", "missed_sensor",
                                  "incomplete_cycles")]
    res["missed_cycles"] = cs.get("incomplete_cycles", -1)
    res["supervisor_faults"] = cs.get("faults", -1)
    res["supervisor_warnings"] = cs.get("warnings", -1)
    res["supervisor_final_state"] = cs.get("final_state", "?")
    res["tare"] = cs.get("tare", "?")
    for k in ("master_losses", "cycles_without_sync", "faults_begun", "overcurrent_trips",
              "drive_reboots", "tx_failed"):
        res[f"sim_{k}"] = st.get(k, -1)
    res["events"] = sum(1 for e in ev if e[3])

    # Memory and descriptors: start (first sample), end (last), max; after the warm-up.
    warmup_s = WARMUP_FRACTION * a.sim_time
    res["warmup_s"] = warmup_s
    res["samples"] = len(samples)
    after = [r for r in samples if not math.isnan(r["sim_s"]) and r["sim_s"] >= warmup_s
             and not any(math.isnan(r[f"{p}_rss"]) for p in PROCS)]
    res["samples_after_warmup"] = len(after)
    bound_kib = a.rss_bound_mib * 1024
    res["rss_growth_bound_kib"] = fmt(bound_kib)
    reasons = []
    for proc in PROCS:
        name = NAMES[proc]
        have = [r for r in samples if not math.isnan(r[f"{proc}_rss"])]
        if not have:
            reasons.append(f"{name}: no sample")
            continue
        for f in FIELDS:
            vals = [r[f"{proc}_{f}"] for r in have if not math.isnan(r[f"{proc}_{f}"])]
            if vals:
                res[f"{proc}_{f}_start"] = int(vals[0])
                res[f"{proc}_{f}_end"] = int(vals[-1])
                res[f"{proc}_{f}_max"] = int(max(vals))
        if len(after) < MIN_SAMPLES_AFTER_WARMUP:
            continue
        base, last = after[0], after[-1]
        growth = last[f"{proc}_rss"] - base[f"{proc}_rss"]
        anon_growth = last[f"{proc}_anon"] - base[f"{proc}_anon"]
        res[f"{proc}_rss_after_warmup_kib"] = int(base[f"{proc}_rss"])
        res[f"{proc}_rss_growth_kib"] = int(growth)
        res[f"{proc}_anon_growth_kib"] = fmt(anon_growth)
        res[f"{proc}_rss_max_after_warmup_kib"] = int(max(r[f"{proc}_rss"] for r in after))
        slope = lsq_slope([r["sim_s"] for r in after], [r[f"{proc}_rss"] for r in after])
        res[f"{proc}_rss_slope_kib_per_h"] = fmt(slope * 3600)
        if growth > bound_kib:
            reasons.append(f"{name}: VmRSS grew by {growth:.0f} KiB after the warm-up "
                           f"(bound {bound_kib:.0f} KiB)")
        fd0 = base[f"{proc}_fds"]
        fd_max = max(r[f"{proc}_fds"] for r in after)
        res[f"{proc}_fds_after_warmup"] = int(fd0)
        res[f"{proc}_fds_growth"] = int(fd_max - fd0)
        if fd_max > fd0:
            reasons.append(f"{name}: open file descriptors grew from {fd0:.0f} to {fd_max:.0f} "
                           "after the warm-up")
    if len(after) < MIN_SAMPLES_AFTER_WARMUP:
        reasons.append(f"only {len(after)} samples of both processes after the warm-up "
                       f"(need {MIN_SAMPLES_AFTER_WARMUP}: a longer --sim-time or a shorter "
                       "--sample-period)")

    if a.ctl_rc != 0:
        reasons.append(f"exo-controller exited {a.ctl_rc}")
    if not a.sim_alive:
        reasons.append("exo-sim died before the controller's run ended")
    elif a.sim_rc != 0:
        reasons.append(f"exo-sim exited {a.sim_rc}")
    if res["cycles"] < a.cycles:
        reasons.append(f"{res['cycles']} of {a.cycles} cycles ({res['sim_time_reached_s']} of "
                       f"{a.sim_time:g} s simulated)")
    if None in missed:
        reasons.append("no missed-frame summary from exo-controller")
    elif sum(missed) > 0:
        reasons.append(f"missed frames TPDO1 {missed[0]}, TPDO2 {missed[1]}, sensor {missed[2]}; "
                       f"incomplete cycles {missed[3]}")
    if cs.get("faults", 1) or cs.get("warnings", 1):
        reasons.append(f"supervisor faults {cs.get('faults', '?')}, warnings "
                       f"{cs.get('warnings', '?')} (final state {res['supervisor_final_state']})")
    for k in ("master_losses", "faults_begun", "overcurrent_trips", "drive_reboots", "tx_failed"):
        if st.get(k, 0) != 0:
            reasons.append(f"exo-sim: {k.replace('_', ' ')} {st[k]}")
    if "cycles" not in st:
        reasons.append("no totals from exo-sim")
    if res["events"]:
        reasons.append(f"{res['events']} event(s), the first: {next(e for e in ev if e[3])[2]}")
    res["verdict"] = "fail" if reasons else "pass"
    res["reasons"] = "; ".join(reasons) if reasons else "none"

    # Files.
    with open(f"{d}/samples.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["wall_s", "sim_s"] + [f"{p}_{f}{'_kib' if f != 'fds' else ''}"
                                          for p in PROCS for f in FIELDS])
        for r in samples:
            w.writerow([fmt(round(r["wall_s"], 3)), fmt(r["sim_s"])] +
                       [fmt(r[f"{p}_{f}"]) if math.isnan(r[f"{p}_{f}"]) else int(r[f"{p}_{f}"])
                        for p in PROCS for f in FIELDS])
    with open(f"{d}/events.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sim_s", "process", "counts", "text"])
        for t, who, text, counts in ev:
            w.writerow([f"{t:.4f}" if not math.isnan(t) else "", who, int(counts), text])
    with open(f"{d}/summary.txt", "w") as fh:
        for k, v in res.items():
            fh.write(f"{k}={fmt(v)}\n")
    title = (f"soak: {a.scenario}, {a.method}, {a.rate} Hz, {res['sim_time_reached_s']:g} s "
             f"simulated in {res['controller_wall_s']:g} s wall: {res['verdict'].upper()}")
    try:
        plot(f"{d}/soak.png", samples, ev, warmup_s, bound_kib, title)
    except Exception as e:  # the verdict stands without its figure
        print(f"soak: no plot ({e})", file=sys.stderr)

    def kib(proc, what):
        return res.get(f"{proc}_rss_{what}", "?")
    print(f"soak: {a.scenario}, {a.method} at {a.rate} Hz: {res['cycles']}/{a.cycles} cycles "
          f"({res['sim_time_reached_s']:g} s simulated) in {res['controller_wall_s']:g} s "
          f"(run {res['wall_s']:g} s), {len(samples)} samples")
    print(f"soak:   missed frames TPDO1 {res['missed_tpdo1']}, TPDO2 {res['missed_tpdo2']}, sensor "
          f"{res['missed_sensor']}; incomplete cycles {res['incomplete_cycles']}; supervisor "
          f"faults {res['supervisor_faults']}, warnings {res['supervisor_warnings']}; events "
          f"{res['events']}")
    for proc in PROCS:
        print(f"soak:   {NAMES[proc]}: VmRSS start {kib(proc, 'start')} KiB, end "
              f"{kib(proc, 'end')}, max {kib(proc, 'max')}; growth after the warm-up "
              f"{res.get(f'{proc}_rss_growth_kib', '?')} KiB (bound {bound_kib:.0f}); fds start "
              f"{res.get(f'{proc}_fds_start', '?')}, end {res.get(f'{proc}_fds_end', '?')}, max "
              f"{res.get(f'{proc}_fds_max', '?')}")
    print(f"soak: verdict {res['verdict']}" + (f": {res['reasons']}" if reasons else ""))
    return 1 if reasons else 0


if __name__ == "__main__":
    sys.exit(main())
