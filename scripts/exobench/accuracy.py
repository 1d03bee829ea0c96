"""The paper's accuracy experiment (seed paper, "Accuracy"): tracing a square and a circle within
15 s, starting at the bottom-left corner, with ff, vmc and bas+fcm ("Ours"). The paper scanned
the drawn traces and measured them along radial lines from the reference's centre: on each line
the distance between its crossing with the drawn trace and with the reference; mean and standard
deviation in mm, and the error along the position (counter-clockwise from the start).

Here the drawn trace is the pencil tip: the hand point of the simulated arm (exo-sim's ground
truth hand_p_*, what the paper measured off the bus, on paper), projected onto the drawing plane
(the pencil's height above the sheet is not drawn); the reference is the task's reference path
(ref_p_*). 360 radial lines, one per degree."""

import json
import math
from pathlib import Path

from . import bench, metrics

NAME = "accuracy"
METHODS = ("ff", "vmc", "bas+fcm")
DEFAULT_METHODS = METHODS
QUICK_METHODS = ("ff", "bas+fcm")
DEFAULT_TRIALS = 1
SHAPES = ("trace_square", "trace_circle")
QUICK_S = 5.0
LINES = 360
MAX_ERROR_MM = 200.0  # a crossing further off than the whole 20 cm figure is not a trace

# The paper's table "Mean and standard deviation in accuracy experiments" [mm] ("Ours" is
# bas+fcm): its published numbers, for the comparison.
PAPER = {"trace_square": {"ff": (3.314, 2.267), "vmc": (3.600, 2.260), "bas+fcm": (2.401, 1.445)},
         "trace_circle": {"ff": (3.539, 1.933), "vmc": (3.011, 2.399), "bas+fcm": (2.733, 1.253)}}


def _duration(ctx, shape):
    return float(ctx.scenarios[shape]["duration_s"])


def plan(ctx, methods, subjects, trials, quick):
    specs = []
    for shape in SHAPES:
        window = QUICK_S if quick else _duration(ctx, shape)
        for m in methods:
            for s in subjects:
                for t in range(1, trials + 1):
                    specs.append(bench.RunSpec(NAME, f"{shape}-{m}-s{s}-t{t}", len(specs), m, s,
                                               t, shape, window, seed=1000 * s + t,
                                               label={"shape": shape}))
    return specs


def plane_coordinates(plane, p):
    """(u, v) of the point p = (x, y, z) in the drawing plane (docs/scenarios.md: frontal u =
    right (-y), v = up; sagittal u = forward, v = up; horizontal u = forward, v = left)."""
    x, y, z = p
    return {"frontal": (-y, z), "sagittal": (x, z), "horizontal": (x, y)}[plane]


def analyse(spec, ctx):
    """The drawn trace against the reference along radial lines; the run's bus log is checked
    to cover the window (the controller ran it) like every experiment's."""
    run = bench.measure(spec, ctx)
    sc = ctx.scenarios[spec.label["shape"]]
    cols = [f"{w}_p_{a}" for w in ("ref", "hand") for a in "xyz"]
    truth = bench.read_truth(Path(spec.folder) / "truth.csv", cols)
    rows = [i for i, k in enumerate(truth["sync"]) if run.first_sync <= k <= run.last_sync]
    plane = sc.get("plane", "horizontal")
    ref = [plane_coordinates(plane, [truth[f"ref_p_{a}"][i] for a in "xyz"]) for i in rows]
    drawn = [plane_coordinates(plane, [truth[f"hand_p_{a}"][i] for a in "xyz"]) for i in rows]
    centre = plane_coordinates(plane, sc["center_m"])
    errors = [(pos, 1000 * e) for pos, e in metrics.radial_errors(ref, drawn, centre, LINES)]
    if not errors:
        raise ValueError(f"{spec.folder}: no radial line crosses both traces")
    mean, std = metrics.mean_std([e for _, e in errors])
    return {"first_sync": run.first_sync, "last_sync": run.last_sync, "mean_mm": mean,
            "std_mm": std, "errors": errors, "reference": ref, "drawn": drawn,
            "centre": list(centre), "dropped_frames": run.log.dropped}


def table(results):
    """{shape: {method: [mean, std] [mm] over every radial line of every run}}."""
    out = {}
    for shape in SHAPES:
        for m in METHODS:
            runs = [r for r in results if r["shape"] == shape and r["method"] == m]
            if runs:
                out.setdefault(shape, {})[m] = list(metrics.mean_std(
                    [e for r in runs for _, e in r["errors"]]))
    return out


def check(results):
    bad = []
    for r in results:
        errs = [e for _, e in r["errors"]]
        if not errs:
            bad.append(f"{r['name']}: no radial line measured")
        elif not bench.finite_within(errs, MAX_ERROR_MM):
            bad.append(f"{r['name']}: an error not finite or beyond {MAX_ERROR_MM} mm")
    return bad


def summary(t):
    return [f"{shape}: " + ", ".join(f"{m} {v[0]:.2f}/{v[1]:.2f} mm" for m, v in by.items())
            for shape, by in t.items()]


def report(results, out_dir, quick, failures):
    out_dir = Path(out_dir)
    t = table(results)
    (out_dir / "table.json").write_text(json.dumps(t, indent=1))
    lines = ["# Accuracy (tracing a square and a circle within 15 s)", "",
             f"{len(results)} runs; subjects {sorted({r['subject'] for r in results})}"
             f"{' (--quick: the first seconds of each trace)' if quick else ''}. The drawn "
             "trace is the pencil tip (the hand point, exo-sim's ground truth: what the paper "
             f"measured on paper), against the reference along {LINES} radial lines from its "
             "centre; mean and standard deviation [mm] over every line of every run of a "
             "method. Paper: its table (\"Ours\" = bas+fcm).", "",
             "| Method | square mean | square std | circle mean | circle std |",
             "|---|---|---|---|---|"]
    for m in METHODS:
        if not any(m in by for by in t.values()):
            continue
        bench_cells, paper_cells = [], []
        for shape in SHAPES:
            v = t.get(shape, {}).get(m)
            bench_cells += [f"{v[0]:.3f}", f"{v[1]:.3f}"] if v else ["", ""]
            paper_cells += [f"{PAPER[shape][m][0]:g}", f"{PAPER[shape][m][1]:g}"]
        lines.append(f"| {m} (bench) | " + " | ".join(bench_cells) + " |")
        lines.append(f"| {m} (paper) | " + " | ".join(paper_cells) + " |")
    lines.append("")
    for shape, by in t.items():
        if len(by) > 1:
            low = min(by, key=lambda m: by[m][0])
            lines.append(f"Ranking, {shape}: the smallest mean error has {low} "
                         f"({', '.join(f'{m} {v[0]:.3f}' for m, v in by.items())} mm); the "
                         "paper: bas+fcm.")
    lines.append("")
    lines += bench.failed_runs(failures)
    if _plot(results, out_dir / "traces.png"):
        lines += bench.figure("traces and errors", "traces.png",
                              "Top: each method's first run's drawn trace over the reference "
                              "(dotted). Bottom: the error along the position, counter-clockwise "
                              "from the start, mean over the runs of a method.")
    (out_dir / "report.md").write_text("\n".join(lines))
    return t


def _plot(results, path):
    plt = bench.matplotlib_pyplot()
    if plt is None or not results:
        return False
    colours = {"ff": "tab:blue", "vmc": "tab:red", "bas+fcm": "tab:green"}  # the paper's
    shapes = [s for s in SHAPES if any(r["shape"] == s for r in results)]
    fig, axes = plt.subplots(2, len(shapes), figsize=(5.5 * len(shapes), 8), squeeze=False)
    for col, shape in enumerate(shapes):
        top, bottom = axes[0][col], axes[1][col]
        runs = [r for r in results if r["shape"] == shape]
        ref = runs[0]["reference"]
        top.plot([1000 * u for u, _ in ref], [1000 * v for _, v in ref], "k:", lw=1,
                 label="reference")
        for m in METHODS:
            mine = [r for r in runs if r["method"] == m]
            if not mine:
                continue
            d = mine[0]["drawn"]
            top.plot([1000 * u for u, _ in d], [1000 * v for _, v in d], color=colours[m], lw=1,
                     label=m)
            by_pos = {}
            for r in mine:
                for pos, e in r["errors"]:
                    by_pos.setdefault(round(pos, 6), []).append(e)
            ps = sorted(by_pos)
            bottom.plot([100 * p for p in ps], [sum(by_pos[p]) / len(by_pos[p]) for p in ps],
                        color=colours[m], lw=1, label=m)
        top.set_aspect("equal")
        top.set_title(shape, fontsize=9)
        top.set_xlabel("u [mm]", fontsize=8)
        top.set_ylabel("v [mm]", fontsize=8)
        top.legend(fontsize=7)
        bottom.set_xlabel("position [% of the loop, counter-clockwise from the start]", fontsize=8)
        bottom.set_ylabel("error [mm]", fontsize=8)
        bottom.grid(alpha=0.3)
        bottom.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return True
