"""The paper's fatigue experiment (seed paper, "Fatigue"): on the flexibility task (the slider
track), the activation of biceps brachii (BB) and anterior deltoid (AD) without the exoskeleton,
with it unpowered ("WO Control"), with ff and with bas+fcm ("Ours"): max, mean and standard
deviation as in the paper's table.

The paper measured EMG (off the bus); here the activation is the simulated person's (exo-sim's
ground truth act_bb, act_ad [% MVC]: the human model's elbow- and shoulder-flexion torques mapped
onto the two muscles, docs/scenarios.md). The paper's numbers are unnormalised EMG amplitudes, so
only their ratios to "without the exoskeleton" compare with the bench's.

Conditions: wo_exo = exo-sim --unstrapped (the straps carry nothing: the person's arm alone) with
the controller passive; unpowered = the controller passive (--passive: drives enabled, zero
torque); ff and bas+fcm = the controller's methods."""

import json
from pathlib import Path

from . import bench, metrics

NAME = "fatigue"
METHODS = ("wo_exo", "unpowered", "ff", "bas+fcm")
DEFAULT_METHODS = METHODS
QUICK_METHODS = ("wo_exo", "bas+fcm")
DEFAULT_TRIALS = 1  # the paper: "the first set of the flexibility experiment"
SCENARIO = "slider_track"
QUICK_S = 5.0
MUSCLES = (("BB", "act_bb"), ("AD", "act_ad"))

# How each condition runs: (controller --method, extra controller args, extra exo-sim args).
CONDITIONS = {"wo_exo": ("ff", ["--passive"], ["--unstrapped"]),
              "unpowered": ("ff", ["--passive"], []),
              "ff": ("ff", [], []),
              "bas+fcm": ("bas+fcm", [], [])}
LABELS = {"wo_exo": "WO Exo", "unpowered": "WO Control", "ff": "W Exo (FF)",
          "bas+fcm": "W Exo (ours)"}

# The paper's table (max, mean, std of the EMG amplitude, unnormalised).
PAPER = {"unpowered": {"BB": (1491, 215.56, 201.18), "AD": (564.75, 163.16, 93.61)},
         "ff": {"BB": (347, 110.88, 40.85), "AD": (185, 52.01, 21.99)},
         "wo_exo": {"BB": (312, 95.75, 41.43), "AD": (160, 52.90, 20.85)},
         "bas+fcm": {"BB": (280, 85.53, 41.20), "AD": (141, 45.09, 15.84)}}


def plan(ctx, methods, subjects, trials, quick):
    window = QUICK_S if quick else float(ctx.scenarios[SCENARIO]["duration_s"])
    specs = []
    for c in methods:
        method, ctl, sim = CONDITIONS[c]
        for s in subjects:
            for t in range(1, trials + 1):
                sp = bench.RunSpec(NAME, f"{c}-s{s}-t{t}", len(specs), c, s, t, SCENARIO, window,
                                   seed=1000 * s + t, extra_sim=list(sim), extra_ctl=list(ctl),
                                   label={"controller_method": method})
                specs.append(sp)
    return specs


def analyse(spec, ctx):
    """The two muscles' activation over the task window (the bus log checked to cover it)."""
    run = bench.measure(spec, ctx)
    truth = bench.read_truth(Path(spec.folder) / "truth.csv", [c for _, c in MUSCLES])
    rows = [i for i, k in enumerate(truth["sync"]) if run.first_sync <= k <= run.last_sync]
    out = {"first_sync": run.first_sync, "last_sync": run.last_sync, "series": {}}
    for muscle, col in MUSCLES:
        out["series"][muscle] = [truth[col][i] for i in rows]
    return out


def table(results):
    """{condition: {muscle: [max, mean, std] [% MVC]}} over the samples of its runs."""
    out = {}
    for c in METHODS:
        runs = [r for r in results if r["method"] == c]
        if runs:
            out[c] = {}
            for muscle, _ in MUSCLES:
                vals = [v for r in runs for v in r["series"][muscle]]
                out[c][muscle] = [max(vals), *metrics.mean_std(vals)]
    return out


def check(results):
    bad = []
    for r in results:
        for muscle, vals in r["series"].items():
            if not vals:
                bad.append(f"{r['name']}: {muscle}: no samples")
            elif not bench.finite_within(vals, 100.0) or min(vals) < 0:
                bad.append(f"{r['name']}: {muscle}: an activation outside 0..100 % MVC")
    return bad


def summary(t):
    return [f"{c}: " + ", ".join(f"{mu} max {v[0]:.1f} mean {v[1]:.2f} std {v[2]:.2f} %MVC"
                                 for mu, v in by.items()) for c, by in t.items()]


def report(results, out_dir, quick, failures):
    out_dir = Path(out_dir)
    t = table(results)
    (out_dir / "table.json").write_text(json.dumps(t, indent=1))
    lines = ["# Fatigue (muscle activation on the slider task)", "",
             f"{len(results)} runs; subjects {sorted({r['subject'] for r in results})}"
             f"{' (--quick: part of the lap)' if quick else ''}. Activation of biceps brachii "
             "(BB) and anterior deltoid (AD) [% MVC] of the simulated person over the task "
             "(exo-sim's ground truth: the paper measured it by EMG, off the bus), samples of a "
             "condition's runs pooled. The paper's values are unnormalised EMG amplitudes: "
             "compare the ratios to WO Exo.", "",
             "| Condition | BB max | BB mean | BB std | AD max | AD mean | AD std |",
             "|---|---|---|---|---|---|---|"]
    for c in METHODS:
        if c not in t:
            continue
        lines.append(f"| {LABELS[c]} (bench) | " + " | ".join(
            f"{x:.2f}" for mu, _ in MUSCLES for x in t[c][mu]) + " |")
        lines.append(f"| {LABELS[c]} (paper) | " + " | ".join(
            f"{x:g}" for mu, _ in MUSCLES for x in PAPER[c][mu]) + " |")
    lines.append("")
    if "wo_exo" in t:
        lines += ["Mean activation relative to WO Exo, bench (paper): " + "; ".join(
            f"{LABELS[c]}: " + ", ".join(
                f"{mu} {t[c][mu][1] / t['wo_exo'][mu][1]:.2f} "
                f"({PAPER[c][mu][1] / PAPER['wo_exo'][mu][1]:.2f})"
                for mu, _ in MUSCLES if t["wo_exo"][mu][1] > 0)
            for c in METHODS if c in t and c != "wo_exo"), ""]
    if "bas+fcm" in t and len(t) > 1:
        below = [f"{LABELS[c]}" for c in t if c != "bas+fcm" and
                 all(t["bas+fcm"][mu][1] < t[c][mu][1] for mu, _ in MUSCLES)]
        lines += [f"Ranking: bas+fcm's mean activation of both muscles is below "
                  f"{', '.join(below) or 'no other condition'}; the paper: below all three.", ""]
    lines += bench.failed_runs(failures)
    if _plot(results, out_dir / "activation.png", period=results[0]["period_s"] if results
             else 0.0125):
        lines += bench.figure("activation", "activation.png",
                              "Activation over the task, each condition's first run.")
    (out_dir / "report.md").write_text("\n".join(lines))
    return t


def _plot(results, path, period):
    plt = bench.matplotlib_pyplot()
    if plt is None or not results:
        return False
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for ax, (muscle, _) in zip(axes, MUSCLES):
        for c in METHODS:
            mine = [r for r in results if r["method"] == c]
            if mine:
                s = mine[0]["series"][muscle]
                ax.plot([i * period for i in range(len(s))], s, lw=0.9, label=LABELS[c])
        ax.set_ylabel(f"{muscle} [% MVC]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[-1].set_xlabel("task time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return True
