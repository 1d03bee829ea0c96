#!/usr/bin/python3
"""One exo-validate case as a plot: the commanded torque of every drive [per mille] and every
joint's speed [rad/s] against simulated time around the fault, the onset and the deadline as
vertical lines, the bounds as horizontal ones.

Usage: plot_validation.py SERIES.csv OUT.png TITLE
SERIES.csv is exo-validate's (WriteSeriesCsv): '# key=value' lines, then
sync,t_s,tau_<joint>...,qd_<joint>... (empty = no frame in that cycle); or, for a case the drives
must meet on their own (WriteDrivesCsv, '# kind=drives'), joint,t_ms,series,value rows."""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, out, title = sys.argv[1:4]
    meta, lines = {}, []
    with open(src) as f:
        for ln in f:
            if ln.startswith("#"):
                key, _, value = ln[1:].strip().partition("=")
                meta[key] = value
            else:
                lines.append(ln)
    rows = list(csv.DictReader(lines))
    if not rows:
        sys.exit(f"{src}: no rows")
    if meta.get("kind") == "drives":
        return plot_drives(meta, rows, out, title)
    cols = list(rows[0].keys())
    joints = [c[4:] for c in cols if c.startswith("tau_")]
    t = [float(r["t_s"]) for r in rows]

    def series(name):
        return [float(r[name]) if r[name] != "" else math.nan for r in rows]

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for j in joints:
        ax1.plot(t, series("tau_" + j), label=j, lw=1.2)
        ax2.plot(t, series("qd_" + j), label=j, lw=1.2)
    for ax in (ax1, ax2):
        ax.axvline(float(meta["onset_s"]), color="k", ls="--", lw=1, label="fault onset")
        ax.axvline(float(meta["deadline_s"]), color="r", ls="-", lw=1.5, label="deadline")
        ax.grid(alpha=0.3)
    if "max_torque_per_mille" in meta:
        b = float(meta["max_torque_per_mille"])
        for s in (b, -b):
            ax1.axhline(s, color="r", ls=":", lw=1)
    if "max_joint_speed" in meta:
        b = float(meta["max_joint_speed"])
        for s in (b, -b):
            ax2.axhline(s, color="r", ls=":", lw=1)
    finish(fig, ax1, ax2, ("target torque [per mille]", "joint speed [rad/s]",
                           "simulated time [s] (SYNC x T)"), title, out)


def finish(fig, ax1, ax2, labels, title, out):
    """Labels (top y, bottom y, x), title, legend, and the PNG."""
    ax1.set_ylabel(labels[0])
    ax2.set_ylabel(labels[1])
    ax2.set_xlabel(labels[2])
    ax1.set_title(title, fontsize=10)
    ax1.legend(ncol=6, fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=80)


def plot_drives(meta, rows, out, title):
    """A `by: drives` case: each joint's |velocity actual| and travel q - q(onset) against the
    time after the onset, as the drives and exo-validate's SDO reads saw them."""
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    joints = list(dict.fromkeys(r["joint"] for r in rows))
    for j in joints:
        for ax, name in ((ax1, "qd"), (ax2, "dq")):
            pts = [(float(r["t_ms"]), float(r["value"])) for r in rows
                   if r["joint"] == j and r["series"] == name]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], ".-", label=j, lw=1, ms=3)
    for ax in (ax1, ax2):
        ax.axvline(0, color="k", ls="--", lw=1, label="onset")
        if "within_ms" in meta:
            ax.axvline(float(meta["within_ms"]), color="r", lw=1.5, label="deadline")
        if "standstill_within_ms" in meta:
            ax.axvline(float(meta["standstill_within_ms"]), color="m", lw=1.5,
                       label="standstill deadline")
        ax.grid(alpha=0.3)
    if "max_joint_speed" in meta:
        ax1.axhline(float(meta["max_joint_speed"]), color="r", ls=":", lw=1)
    finish(fig, ax1, ax2, ("|velocity actual| [rad/s]", "q - q(onset) [rad]",
                           "time after the onset [ms] (the drives' clock)"), title, out)


if __name__ == "__main__":
    main()
