"""The paper's flexibility experiment (seed paper, "Flexibility"): the slider along the rounded
square track, one lap in about 20 s, five methods x five subjects x five trials; the measure is
the MAV / MAD of each major component of the interaction force (paper table "flexibility"), and
the figure the mean curve of the major components per method with the spread as a band."""

import json
import math
from pathlib import Path

from . import bench, metrics

SCENARIO = "slider_track"
METHODS = ("ff", "vmc", "bas", "fcm", "bas+fcm")

# The paper's table (MAV / MAD [N, N m]), for the report's comparison: the paper's published
# numbers, not results of this bench.
PAPER = {
    "ff": {"F^s_y": (13.44, 11.27), "F^s_z": (13.19, 9.44), "F^e_y": (13.53, 10.49),
           "F^e_z": (8.11, 8.21), "F^w_y": (3.60, 2.12), "F^w_z": (6.03, 5.86),
           "T^w_x": (0.10, 0.07)},
    "vmc": {"F^s_y": (9.59, 8.869), "F^s_z": (12.289, 7.33), "F^e_y": (10.939, 8.35),
            "F^e_z": (12.32, 8.02), "F^w_y": (1.82, 1.11), "F^w_z": (2.35, 2.38),
            "T^w_x": (0.10, 0.096)},
    "bas": {"F^s_y": (8.44, 7.99), "F^s_z": (11.11, 5.44), "F^e_y": (11.11, 9.72),
            "F^e_z": (10.33, 10.28), "F^w_y": (5.36, 2.95), "F^w_z": (2.30, 2.14),
            "T^w_x": (0.29, 0.17)},
    "fcm": {"F^s_y": (7.89, 5.91), "F^s_z": (4.12, 4.11), "F^e_y": (7.57, 7.44),
            "F^e_z": (6.89, 7.13), "F^w_y": (2.88, 2.41), "F^w_z": (1.76, 0.63),
            "T^w_x": (0.096, 0.084)},
    "bas+fcm": {"F^s_y": (3.62, 3.64), "F^s_z": (2.63, 2.64), "F^e_y": (5.34, 4.73),
                "F^e_z": (4.98, 3.46), "F^w_y": (2.70, 1.14), "F^w_z": (1.56, 1.41),
                "T^w_x": (0.083, 0.071)},
}
COLUMNS = [c for c, _, _ in metrics.MAJOR]

NAME = "flexibility"
DEFAULT_METHODS = METHODS
QUICK_METHODS = ("ff", "bas+fcm")
DEFAULT_TRIALS = 5
QUICK_S = 5.0  # --quick: the first 5 s of the lap


def plan(ctx, methods, subjects, trials, quick):
    """methods x subjects x trials runs of the slider task, in that order; each trial's seed
    1000 subject + trial (its sensor noise, donning and motor noise), the same for every method
    (a paired comparison: every method meets the same donnings)."""
    window = QUICK_S if quick else float(ctx.scenarios[SCENARIO]["duration_s"])
    specs = []
    for m in methods:
        for s in subjects:
            for t in range(1, trials + 1):
                specs.append(bench.RunSpec(NAME, f"{m}-s{s}-t{t}", len(specs), m, s, t, SCENARIO,
                                           window, seed=1000 * s + t))
    return specs


def analyse(spec, ctx):
    """The run's measures from its bus log alone: {column: [values]} of the tared major
    components over the task window. Raises ValueError when the run cannot be measured."""
    run = bench.measure(spec, ctx)
    series = {c: bench.component(run, s, a) for c, s, a in metrics.MAJOR}
    return {"first_sync": run.first_sync, "last_sync": run.last_sync,
            "start_sync": run.start_sync, "bias": run.bias,
            "series": {c: [v for _, v in pts] for c, pts in series.items()},
            "syncs": [k for k, _ in series[COLUMNS[0]]], "dropped_frames": run.log.dropped}


def summary(t):
    return [f"{m}: " + ", ".join(f"{c} {v[0]:.2f}/{v[1]:.2f}" for c, v in cols.items())
            for m, cols in t.items()]


def table(results):
    """{method: {column: (MAV, MAD)}} over every run of the method, samples pooled (the paper's
    table is over its 25 runs per method)."""
    out = {}
    for method in sorted({r["method"] for r in results}, key=METHODS.index):
        runs = [r for r in results if r["method"] == method]
        out[method] = {c: metrics.mav_mad([v for r in runs for v in r["series"][c]])
                       for c in COLUMNS}
    return out


def check(results, force_range_n=50.0, torque_range_nm=5.0):
    """Every measure finite and within the sensors' range (a value beyond it is not physical:
    the RFT clips at its range). Returns the problems found."""
    bad = []
    for r in results:
        for c in COLUMNS:
            bound = torque_range_nm if c.startswith("T") else force_range_n
            vals = r["series"][c]
            if not vals:
                bad.append(f"{r['name']}: {c}: no samples")
            elif any(not math.isfinite(v) or abs(v) > 2 * bound for v in vals):
                # tared: a reading at +range minus a bias at -range is 2 x range at most
                bad.append(f"{r['name']}: {c}: a value not finite or beyond 2 x the range")
    return bad


def report(results, out_dir, quick, failures):
    """out_dir/report.md (the paper's table layout, simulated beside the paper's numbers),
    out_dir/table.json, out_dir/curves.png (mean curve per method, min..max band)."""
    out_dir = Path(out_dir)
    t = table(results) if results else {}
    (out_dir / "table.json").write_text(json.dumps(
        {m: {c: list(v) for c, v in cols.items()} for m, cols in t.items()}, indent=1))
    lines = ["# Flexibility (slider along the rounded square track)", ""]
    subjects = sorted({r["subject"] for r in results})
    trials = sorted({r["trial"] for r in results})
    lines += [f"{len(results)} runs: methods {', '.join(t)}; subjects {subjects}; trials "
              f"{trials}{' (--quick: part of the lap)' if quick else ''}. Measured from each "
              "run's bus log alone (canmatrix + config/can/exohil.dbc), tared as exo-controller "
              "tares; MAV / MAD of each major component [N, N m] over the task window, samples "
              "of all runs of a method pooled. Paper: the seed paper's table (25 runs per "
              "method, five volunteers).", ""]
    lines += ["| Method | " + " | ".join(f"${c}$" for c in COLUMNS) + " |",
              "|---|" + "---|" * len(COLUMNS)]
    for m, cols in t.items():
        lines.append(f"| {m} (bench) | " +
                     " | ".join(f"{cols[c][0]:.2f} / {cols[c][1]:.2f}" for c in COLUMNS) + " |")
        p = PAPER[m]
        lines.append(f"| {m} (paper) | " +
                     " | ".join(f"{p[c][0]:g} / {p[c][1]:g}" for c in COLUMNS) + " |")
    if "ff" in t and "bas+fcm" in t:
        lines += ["", "Reduction ff -> bas+fcm of the MAV per component, bench (paper): " +
                  ", ".join(f"{c} {100 * (1 - t['bas+fcm'][c][0] / t['ff'][c][0]):.0f} % "
                            f"({100 * (1 - PAPER['bas+fcm'][c][0] / PAPER['ff'][c][0]):.0f} %)"
                            for c in COLUMNS if t["ff"][c][0] > 0)]
        lower = [c for c in COLUMNS if t["bas+fcm"][c][0] < t["ff"][c][0]]
        lines += ["", f"Ranking: bas+fcm below ff in {len(lower)} of {len(COLUMNS)} components "
                  f"({', '.join(lower) or 'none'}); the paper: all 7."]
    if len(t) > 1:
        lowest = {c: min(t, key=lambda m: t[m][c][0]) for c in COLUMNS}
        wins = sum(1 for c in COLUMNS if lowest[c] == "bas+fcm")
        lines += ["", "Lowest MAV per component: " +
                  ", ".join(f"{c} {m}" for c, m in lowest.items()) +
                  f"; bas+fcm lowest in {wins} of {len(COLUMNS)} (the paper: 7 of 7)."]
    lines.append("")
    lines += bench.failed_runs(failures)
    if _plot(results, out_dir / "curves.png"):
        lines += bench.figure("mean curves", "curves.png",
                              "Mean of each major component over the runs of a method against "
                              "the task time; the band spans the runs' minimum to maximum.")
    (out_dir / "report.md").write_text("\n".join(lines))
    return t


def _plot(results, path):
    plt = bench.matplotlib_pyplot()
    if plt is None or not results:
        return False
    fig, axes = plt.subplots(len(COLUMNS), 1, sharex=True, figsize=(9, 12))
    for m in [m for m in METHODS if any(r["method"] == m for r in results)]:
        runs = [r for r in results if r["method"] == m]
        for ax, c in zip(axes, COLUMNS):
            n = min(len(r["series"][c]) for r in runs)
            if n == 0:
                continue
            t = [i * runs[0]["period_s"] for i in range(n)]
            cols = [[r["series"][c][i] for r in runs] for i in range(n)]
            mean = [sum(v) / len(v) for v in cols]
            line, = ax.plot(t, mean, lw=1, label=m)
            ax.fill_between(t, [min(v) for v in cols], [max(v) for v in cols],
                            color=line.get_color(), alpha=0.2)
            ax.set_ylabel(f"${c}$ [{'N m' if c.startswith('T') else 'N'}]", fontsize=8)
            ax.grid(alpha=0.3)
    axes[0].legend(ncol=5, fontsize=7)
    axes[-1].set_xlabel("task time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return True
