"""The paper's speed experiment (seed paper, "Speed"): subject 1's fast punch and fast circle in the
air with bas+fcm; each joint's maximum speed, the end effector's maximum linear and angular
speed, in the paper's table layout, and the end effector's speed over time as a figure.

All from the bus: each joint's speed is its drive's TPDO2 velocity actual (0x606C) at the joint,
the end effector's (the hand cuff, frame cuff_ha) is the model's forward kinematics of the
drives' positions and velocities (TPDO1 0x6064, TPDO2 0x606C) through exo-kinematics (exo::model,
the controller's own model): v = J_v(q) qd, w = J_w(q) qd in base axes."""

import json
import math
import subprocess
from pathlib import Path

from . import bench, canlog, metrics

NAME = "speed"
METHODS = ("ff", "vmc", "bas", "fcm", "bas+fcm")
DEFAULT_METHODS = ("bas+fcm",)
QUICK_METHODS = ("ff", "bas+fcm")
DEFAULT_TRIALS = 1
DEFAULT_SUBJECTS = (1,)  # the paper: volunteer #1
MOTIONS = ("punch", "fast_circle")
QUICK_S = 3.0
MAX_JOINT_SPEED = 30.0  # rad/s: far beyond any joint's (the drives' 0x607F is lower)
MAX_LINEAR_SPEED = 20.0  # m/s

# The paper's table "Each joint Max speed (rad/s), max linear (m/s), and angular speed (rad/s)":
# theta_2 .. theta_9 (it gives no theta_1), over both motions.
PAPER_JOINTS = {"SC2": 3.251, "SH1": 2.444, "SH2": 6.631, "EL1": 9.319, "EL2": 8.152,
                "WR1": 4.364, "WR2": 3.521, "WR3": 2.973}
PAPER_LINEAR = 5.721
PAPER_ANGULAR = 9.372


def plan(ctx, methods, subjects, trials, quick):
    specs = []
    for motion in MOTIONS:
        window = QUICK_S if quick else float(ctx.scenarios[motion]["duration_s"])
        for m in methods:
            for s in subjects:
                for t in range(1, trials + 1):
                    specs.append(bench.RunSpec(NAME, f"{motion}-{m}-s{s}-t{t}", len(specs), m, s,
                                               t, motion, window, seed=1000 * s + t,
                                               label={"motion": motion}))
    return specs


def hand_twists(ctx, exoskeleton, rows):
    """exo-kinematics over rows of 9 positions + 9 velocities through the exoskeleton
    configuration `exoskeleton` (the run's fit): [(v [m/s] x3, w [rad/s] x3)]."""
    text = "".join(",".join(f"{x:.9g}" for x in r) + "\n" for r in rows)
    p = subprocess.run([str(ctx.kinematics), "--exoskeleton", str(exoskeleton)], input=text,
                       capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise ValueError(f"exo-kinematics exited {p.returncode}: {p.stderr.strip()}")
    out = []
    for line in p.stdout.splitlines()[1:]:
        f = [float(x) for x in line.split(",")]
        out.append((f[7:10], f[10:13]))
    return out


def analyse(spec, ctx):
    run = bench.measure(spec, ctx)
    log = run.log
    ks = [k for k in range(run.first_sync, run.last_sync + 1)
          if all(k in log.position[j] and k in log.velocity[j] for j in canlog.JOINTS)]
    if not ks:
        raise ValueError(f"{spec.folder}: no SYNC of the window with every drive's TPDOs")
    joints = {j: metrics.max_abs([log.velocity[j][k] for k in ks]) for j in canlog.JOINTS}
    rows = [[log.position[j][k] for j in canlog.JOINTS] +
            [log.velocity[j][k] for j in canlog.JOINTS] for k in ks]
    twists = hand_twists(ctx, bench.exoskeleton_of(spec, ctx), rows)
    linear = [math.sqrt(sum(x * x for x in v)) for v, _ in twists]
    angular = [math.sqrt(sum(x * x for x in w)) for _, w in twists]
    t0 = ks[0]
    return {"first_sync": run.first_sync, "last_sync": run.last_sync, "joints": joints,
            "linear": max(linear), "angular": max(angular),
            "curve": [[(k - t0) * ctx.period_s, *v, *w] for k, (v, w) in zip(ks, twists)],
            "dropped_frames": log.dropped}


def table(results):
    """{method: {"joints": {joint: max}, "linear": max, "angular": max}} over both motions."""
    out = {}
    for m in METHODS:
        runs = [r for r in results if r["method"] == m]
        if runs:
            out[m] = {"joints": {j: max(r["joints"][j] for r in runs) for j in canlog.JOINTS},
                      "linear": max(r["linear"] for r in runs),
                      "angular": max(r["angular"] for r in runs),
                      "by_motion": {r["motion"]: {"linear": r["linear"], "angular": r["angular"]}
                                    for r in runs}}
    return out


def check(results):
    bad = []
    for r in results:
        if not bench.finite_within(list(r["joints"].values()), MAX_JOINT_SPEED):
            bad.append(f"{r['name']}: a joint speed not finite or beyond {MAX_JOINT_SPEED} rad/s")
        if not bench.finite_within([r["linear"]], MAX_LINEAR_SPEED):
            bad.append(f"{r['name']}: linear speed {r['linear']} not finite or beyond "
                       f"{MAX_LINEAR_SPEED} m/s")
        if not bench.finite_within([r["angular"]], MAX_JOINT_SPEED * 3):
            bad.append(f"{r['name']}: angular speed {r['angular']} not finite or out of range")
    return bad


def summary(t):
    return [f"{m}: joints max {max(v['joints'].values()):.2f} rad/s, hand {v['linear']:.2f} m/s, "
            f"{v['angular']:.2f} rad/s" for m, v in t.items()]


def report(results, out_dir, quick, failures):
    out_dir = Path(out_dir)
    t = table(results)
    (out_dir / "table.json").write_text(json.dumps(t, indent=1))
    lines = ["# Speed (fast punch and fast circle in the air)", "",
             f"{len(results)} runs; subjects {sorted({r['subject'] for r in results})}"
             f"{' (--quick: the first seconds)' if quick else ''}. From the bus alone: joint "
             "speeds from the drives' TPDO2 (0x606C at the joint), the end effector's (hand "
             "cuff) linear and angular speed through the model's forward kinematics "
             "(exo-kinematics) of TPDO1/TPDO2; maxima over both motions.", "",
             "| | " + " | ".join(f"$\\dot\\theta_{i + 1}$ {j}" for i, j in
                                  enumerate(canlog.JOINTS)) + " | linear [m/s] | angular [rad/s] |",
             "|---|" + "---|" * (len(canlog.JOINTS) + 2)]
    for m, v in t.items():
        lines.append(f"| {m} (bench) | " + " | ".join(f"{v['joints'][j]:.3f}"
                                                      for j in canlog.JOINTS) +
                     f" | {v['linear']:.3f} | {v['angular']:.3f} |")
    lines.append("| bas+fcm (paper) | | " + " | ".join(f"{PAPER_JOINTS[j]:g}"
                                                      for j in canlog.JOINTS[1:]) +
                 f" | {PAPER_LINEAR:g} | {PAPER_ANGULAR:g} |")
    lines.append("")
    for m, v in t.items():
        lines.append(f"{m}: " + "; ".join(f"{mo}: {x['linear']:.3f} m/s, {x['angular']:.3f} rad/s"
                                          for mo, x in v["by_motion"].items()))
    lines.append("")
    lines += bench.failed_runs(failures)
    if _plot(results, out_dir / "hand_speed.png"):
        lines += bench.figure("end-effector speed", "hand_speed.png",
                              "The end effector's linear velocity (x, y, z and its norm, base "
                              "axes) over the task, per motion and method.")
    (out_dir / "report.md").write_text("\n".join(lines))
    return t


def _plot(results, path):
    plt = bench.matplotlib_pyplot()
    if plt is None or not results:
        return False
    fig, axes = plt.subplots(len(results), 1, figsize=(9, 2.6 * len(results)), squeeze=False)
    for ax, r in zip(axes[:, 0], results):
        c = r["curve"]
        t = [x[0] for x in c]
        for i, a in enumerate("xyz"):
            ax.plot(t, [x[1 + i] for x in c], lw=0.8, label=f"$v_{a}$")
        ax.plot(t, [math.sqrt(sum(v * v for v in x[1:4])) for x in c], "k", lw=1.2,
                label="|v|")
        ax.set_title(f"{r['motion']}, {r['method']}", fontsize=9)
        ax.set_ylabel("[m/s]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("task time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return True
