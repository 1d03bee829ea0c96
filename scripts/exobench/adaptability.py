"""The paper's adaptability experiment (seed paper, "Adaptability"): four single-joint and two
compound pendulum motions at 0.5 to 3.5 rad/s in 0.5 steps, five back-and-forth cycles each, with
ff, vmc and bas (the paper's "Ours" here is BAS: "the adaptability of our BAS mechanism"), five
subjects. The measure is the maximum of the assistant component (the cuff torques Ty, Tz, paper
table "force component") per motion and speed: the mean over the subjects of each run's maximum
|AC| with the largest deviation of a subject from it as the error bar; for the compound motions
the two cuffs' maxima stacked (T^e below, T^s above), as the paper's bar charts.

Which component each motion reads (the paper's figure caption lists T^e_z, T^e_y, T^s_z, T^s_y
for (a)..(d) and T^e_z + T^s_z, T^e_y + T^s_y for the compound motions (e), (f)); the reading
taken here, written down in docs/experiments.md: a motion's AC is the torque about the axis of
the motion at the cuff of the segment it swings (cuff frames: x along the segment, y anterior,
z lateral): elbow flexion swings the forearm about its lateral axis, T^e_z; shoulder flexion the
upper arm about its lateral axis, T^s_z; shoulder rotation (elbow at 90 deg) the forearm about
its anterior axis, T^e_y; abduction the upper arm about its anterior axis, T^s_y. That makes the
compound sums the sums of their joints' components, as the caption's (e) and (f) state; the
caption's list for (a)..(d) in its own order would make (e) sum a component neither of its
joints has."""

import json
import math
from pathlib import Path

from . import bench, metrics

NAME = "adaptability"
METHODS = ("ff", "vmc", "bas")
DEFAULT_METHODS = METHODS
QUICK_METHODS = ("ff", "bas")
DEFAULT_TRIALS = 1  # the paper: each volunteer once per motion, speed and method
SPEEDS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
QUICK_SPEEDS = (3.5,)
QUICK_S = 3.0

# motion (scenario file) -> [(column, sensor, axis index into fx fy fz tx ty tz)], the paper's
# panel label
MOTIONS = {
    "elbow_flexion": ([("T^e_z", "FA", 5)], "El. Fl./Ex."),
    "shoulder_flexion": ([("T^s_z", "UA", 5)], "Sh. Fl./Ex."),
    "shoulder_rotation": ([("T^e_y", "FA", 4)], "Sh. IR./ER."),
    "shoulder_abduction": ([("T^s_y", "UA", 4)], "Sh. Ad./Ab."),
    "arm_lift": ([("T^e_z", "FA", 5), ("T^s_z", "UA", 5)], "arm lift"),
    "arm_outward_swing": ([("T^e_y", "FA", 4), ("T^s_y", "UA", 4)], "arm outward swing"),
}
QUICK_MOTIONS = ("elbow_flexion", "arm_lift")
TORQUE_RANGE_NM = 5.0  # the RFT's torque range; a tared value is within twice it


def _duration(ctx, motion, speed):
    """Task seconds of `motion` at `speed`: cycles x 2 pi |amplitude| / speed."""
    s = ctx.scenarios[motion]
    return s["cycles"] * 2 * math.pi * math.radians(abs(s["amplitude_deg"])) / speed


def plan(ctx, methods, subjects, trials, quick):
    """motion x speed x method x subject x trial, in that order; seed 1000 subject + trial (the
    same donning for every motion, speed and method of a subject's trial)."""
    specs = []
    for motion in (QUICK_MOTIONS if quick else MOTIONS):
        for v in (QUICK_SPEEDS if quick else SPEEDS):
            window = min(QUICK_S, _duration(ctx, motion, v)) if quick else _duration(ctx, motion, v)
            for m in methods:
                for s in subjects:
                    for t in range(1, trials + 1):
                        specs.append(bench.RunSpec(
                            NAME, f"{motion}@{v:g}-{m}-s{s}-t{t}", len(specs), m, s, t,
                            f"{motion}@{v:g}", window, seed=1000 * s + t,
                            label={"motion": motion, "speed": v}))
    return specs


def analyse(spec, ctx):
    """Per AC column of the motion: the maximum |tared value| over the task window."""
    run = bench.measure(spec, ctx)
    peaks, samples = {}, 0
    for col, sensor, axis in MOTIONS[spec.label["motion"]][0]:
        vals = [v for _, v in bench.component(run, sensor, axis)]
        peaks[col] = metrics.max_abs(vals)
        samples = len(vals)
    return {"first_sync": run.first_sync, "last_sync": run.last_sync,
            "start_sync": run.start_sync, "samples": samples, "peak": peaks,
            "dropped_frames": run.log.dropped}


def table(results):
    """{motion: {speed: {method: {column: [mean over subjects, largest |deviation|]}}}}."""
    out = {}
    for motion in MOTIONS:
        for v in SPEEDS:
            for m in METHODS:
                runs = [r for r in results
                        if r["motion"] == motion and r["speed"] == v and r["method"] == m]
                if not runs:
                    continue
                cell = {}
                for col, _, _ in MOTIONS[motion][0]:
                    vals = [r["peak"][col] for r in runs]
                    mean = sum(vals) / len(vals)
                    cell[col] = [mean, max(abs(x - mean) for x in vals)]
                out.setdefault(motion, {}).setdefault(f"{v:g}", {})[m] = cell
    return out


def _total(cell):
    return sum(v[0] for v in cell.values())


def check(results):
    bad = []
    for r in results:
        for col, v in r["peak"].items():
            if not bench.finite_within([v], 2 * TORQUE_RANGE_NM):
                bad.append(f"{r['name']}: {col}: {v} not finite or beyond 2 x the range")
        if r["samples"] == 0:
            bad.append(f"{r['name']}: no samples")
    return bad


def ranking(t):
    """(cells where bas has the smallest AC of the methods run, cells compared)."""
    best = cells = 0
    for speeds in t.values():
        for by_method in speeds.values():
            if "bas" not in by_method or len(by_method) < 2:
                continue
            cells += 1
            if min(by_method, key=lambda m: _total(by_method[m])) == "bas":
                best += 1
    return best, cells


def summary(t):
    out = []
    for motion, speeds in t.items():
        out.append(f"{motion}: " + "; ".join(
            f"{v} rad/s " + ", ".join(f"{m} {_total(c):.3f}" for m, c in by.items())
            for v, by in speeds.items()))
    return out


def report(results, out_dir, quick, failures):
    out_dir = Path(out_dir)
    t = table(results)
    (out_dir / "table.json").write_text(json.dumps(t, indent=1))
    subjects = sorted({r["subject"] for r in results})
    lines = ["# Adaptability (pendulum motions at 0.5 to 3.5 rad/s)", "",
             f"{len(results)} runs; subjects {subjects}"
             f"{' (--quick: a few seconds of two motions at one speed)' if quick else ''}. "
             "Measured from each run's bus log alone, tared as exo-controller tares: per run "
             "the maximum |assistant component| [N m] over the task (five back-and-forth "
             "cycles); per cell the mean over the subjects, +- the largest deviation of a "
             "subject from it. Compound motions: the forearm cuff's component + the upper-arm "
             "cuff's. Which component each motion reads: docs/experiments.md.", ""]
    for motion, speeds in t.items():
        cols = [c for c, _, _ in MOTIONS[motion][0]]
        methods = [m for m in METHODS if any(m in by for by in speeds.values())]
        lines += [f"## {MOTIONS[motion][1]} ({motion}: {' + '.join(f'${c}$' for c in cols)})",
                  "", "| speed [rad/s] | " + " | ".join(methods) + " | lowest |",
                  "|---|" + "---|" * (len(methods) + 1)]
        for v, by in speeds.items():
            cells = []
            for m in methods:
                if m not in by:
                    cells.append("")
                    continue
                parts = " + ".join(f"{by[m][c][0]:.3f}" for c in cols)
                err = max(by[m][c][1] for c in cols)
                cells.append(f"{parts} (+-{err:.3f})" if len(cols) == 1 else
                             f"{parts} = {_total(by[m]):.3f} (+-{err:.3f})")
            low = min(by, key=lambda m: _total(by[m]))
            lines.append(f"| {v} | " + " | ".join(cells) + f" | {low} |")
        lines.append("")
    best, cells = ranking(t)
    lines += [f"Ranking: bas has the lowest assistant component in {best} of {cells} "
              "motion x speed cells; the paper: in all (its bar charts, figure "
              "\"guidao_curve\"; the paper gives no numbers, its supplementary material (E) is "
              "not part of the seed).", ""]
    trend = _trend(t)
    if trend:
        lines += [trend, ""]
    lines += bench.failed_runs(failures)
    if _plot(t, out_dir / "bars.png"):
        lines += bench.figure("assistant component per speed", "bars.png",
                              "Bars: the mean over subjects of the maximum assistant component, "
                              "error bars the largest deviation; compound motions stacked (dark: "
                              "forearm cuff, light: upper arm cuff), as the paper's figure.")
    (out_dir / "report.md").write_text("\n".join(lines))
    return t


def _trend(t):
    """The paper: AC grows with speed. Counts the motion x method series that grow from the
    slowest to the fastest speed run."""
    grow = total = 0
    for speeds in t.values():
        vs = sorted(speeds, key=float)
        if len(vs) < 2:
            continue
        for m in METHODS:
            if m in speeds[vs[0]] and m in speeds[vs[-1]]:
                total += 1
                grow += _total(speeds[vs[-1]][m]) > _total(speeds[vs[0]][m])
    if total == 0:
        return ""
    return (f"Speed: the assistant component is larger at the fastest speed than at the slowest "
            f"in {grow} of {total} motion x method series; the paper: in all.")


def _plot(t, path):
    plt = bench.matplotlib_pyplot()
    if plt is None or not t:
        return False
    motions = list(t)
    fig, axes = plt.subplots(math.ceil(len(motions) / 2), 2, figsize=(11, 3.2 * math.ceil(
        len(motions) / 2)), squeeze=False)
    colours = {"ff": "tab:blue", "vmc": "tab:green", "bas": "tab:red"}
    for ax, motion in zip(axes.flat, motions):
        speeds = sorted(t[motion], key=float)
        cols = [c for c, _, _ in MOTIONS[motion][0]]
        methods = [m for m in METHODS if any(m in t[motion][v] for v in speeds)]
        w = 0.8 / len(methods)
        for i, m in enumerate(methods):
            xs = [k + (i - (len(methods) - 1) / 2) * w for k in range(len(speeds))]
            bottom = [0.0] * len(speeds)
            for j, c in enumerate(cols):
                h = [t[motion][v][m][c][0] if m in t[motion][v] else 0 for v in speeds]
                e = [t[motion][v][m][c][1] if m in t[motion][v] else 0 for v in speeds]
                ax.bar(xs, h, w, bottom=bottom, color=colours[m], alpha=1.0 if j == 0 else 0.45,
                       yerr=e, capsize=2, label=m if j == 0 else None, error_kw={"lw": 0.7})
                bottom = [b + x for b, x in zip(bottom, h)]
        ax.set_xticks(range(len(speeds)), speeds)
        ax.set_xlabel("peak speed [rad/s]", fontsize=8)
        ax.set_ylabel(" + ".join(f"${c}$" for c in cols) + " [N m]", fontsize=8)
        ax.set_title(MOTIONS[motion][1], fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(motions):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return True
