#!/usr/bin/python3
"""exo-view-export: turns a closed-loop run dir into what the exo-view page loads.

    exo-view-export RUN_DIR OUT_DIR [--repo DIR]

RUN_DIR holds truth.csv (exo-sim --log-truth), signals.csv (exo-controller --log), and
optionally sim.err (exo-sim's stderr: the fault schedule) and result.txt (closed-loop's figures:
the method). OUT_DIR gets (docs/viewer.md "Data path"):

- manifest.json: the run (method, scenario, subject, cycle period, rows, times), the joints, the
  columns and where they are, the supervisor's state names, the timeline's events, the URDFs;
- time.f64: the ground truth's t_s [s], little-endian float64, one per truth row;
- columns/BLOCK.f32: the exported columns over the truth rows, little-endian float32, one file
  per quantity (block_of: exo_q, arm_q, strap, ctl_w, magnitudes, ...), column after column
  (column i of a block at byte i * rows * 4), so that the page fetches the blocks it shows in a
  few requests: the truth's columns under their own names (SI units as docs/simulator.md), the
  signal log's under `ctl_` + name, placed on the truth row the controller's cycle read (NaN
  where it has none), magnitudes `*_f` / `*_t` [N, N m];
- exoskeleton.urdf, arm.urdf: the run's two bodies (run_models.py).

Exit 0 on success, 2 with FILE:LINE: what was expected on bad input.
"""

import argparse
import json
import pathlib
import re
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from run_events import fault_events, supervisor_events  # noqa: E402
from run_models import (arm_urdf, exoskeleton_urdf, header_value, joint_names,  # noqa: E402
                        sim_config_path, subject_id)
from run_table import RunFileError, read_run_table  # noqa: E402
from signal_alignment import align_signals  # noqa: E402

CUFFS = ("UA", "FA", "HA")
AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
FORMAT = "exo-view run 3"


BLOCK_RULES = (  # (pattern, block): the first match names a column's file
    (r"^(strap|ft|ctl_w)_[A-Z]{2}_[ft]$", "magnitudes"),
    (r"^ctl_(q|w|tau_cmd|tau_out)_", r"ctl_\1"),
    (r"^ctl_", "ctl_status"),
    (r"^(exo_q|exo_tau|arm_q|ref_q)_", r"\1"),
    (r"^(ref_p|hand_p)_", "hand"),
    (r"^(strap|ft)_", r"\1"),
    (r"^act_", "activation"),
)


def block_of(name):
    """The file (block) a column is written to: one per quantity."""
    for pattern, block in BLOCK_RULES:
        m = re.match(pattern, name)
        if m:
            return m.expand(block)
    return "task"


def truth_columns(truth, exo_joints, arm_joints):
    names = ["task_t_s"]
    names += [f"exo_q_{j}" for j in exo_joints] + [f"exo_tau_{j}" for j in exo_joints]
    names += [f"arm_q_{j}" for j in arm_joints] + [f"ref_q_{j}" for j in arm_joints]
    names += [f"ref_p_{a}" for a in "xyz"] + [f"hand_p_{a}" for a in "xyz"]
    for c in CUFFS:
        names += [f"strap_{c}_{a}" for a in AXES] + [f"ft_{c}_{a}" for a in AXES]
    names += ["act_bb", "act_ad"]
    return [n for n in names if truth.has(n)]


def signal_columns(signals, exo_joints):
    names = [f"q_{j}" for j in exo_joints]
    for c in CUFFS:
        names += [f"w_{c}_{a}" for a in AXES]
    names += [f"tau_cmd_{j}" for j in exo_joints] + [f"tau_out_{j}" for j in exo_joints]
    names += ["signals"]
    return [n for n in names if signals.has(n)]


def magnitude(columns, prefix, axes):
    keys = [f"{prefix}_{a}" for a in axes]
    if not all(k in columns for k in keys):
        return None
    return np.sqrt(sum(columns[k] ** 2 for k in keys))


def read_method(run_dir):
    result = run_dir / "result.txt"
    if result.exists():
        for line in result.read_text().splitlines():
            if line.startswith("method="):
                return line.split("=", 1)[1]
    return run_dir.name


def export(run_dir, out_dir, repo):
    truth = read_run_table(run_dir / "truth.csv")
    signals = read_run_table(run_dir / "signals.csv", text_columns=("state", "cause"))
    config = sim_config_path(truth, repo)
    exo_text = exoskeleton_urdf(config)
    arm_text = arm_urdf(config, subject_id(truth), repo)
    exo_joints, arm_joints = joint_names(exo_text), joint_names(arm_text)

    rows = truth.rows
    if rows == 0:
        raise RunFileError(f"{truth.path}: no rows after the header")
    offset, residual, truth_row = align_signals(truth, signals, exo_joints)
    placed = truth_row >= 0

    columns = {n: truth.column(n) for n in truth_columns(truth, exo_joints, arm_joints)}
    for name in signal_columns(signals, exo_joints):
        values = np.full(rows, np.nan)
        values[truth_row[placed]] = signals.column(name)[placed]
        columns["ctl_" + name] = values
    state_names = []
    state_code = np.full(rows, np.nan)
    for i in np.nonzero(placed)[0]:
        s = signals.text["state"][i]
        if s not in state_names:
            state_names.append(s)
        state_code[truth_row[i]] = state_names.index(s)
    columns["ctl_state"] = state_code
    for c in CUFFS:
        for prefix in (f"strap_{c}", f"ft_{c}", f"ctl_w_{c}"):
            f = magnitude(columns, prefix, ("fx", "fy", "fz"))
            t = magnitude(columns, prefix, ("tx", "ty", "tz"))
            if f is not None:
                columns[prefix + "_f"], columns[prefix + "_t"] = f, t

    t_s = truth.column("t_s")
    signal_t = np.full(signals.rows, np.nan)
    signal_t[placed] = t_s[truth_row[placed]]
    events = fault_events(run_dir / "sim.err", truth.column("sync"), t_s)
    events += supervisor_events(signals.text["state"], signals.text.get("cause"),
                                signals.column("signals") if signals.has("signals")
                                else np.full(signals.rows, np.nan), signal_t)
    events.sort(key=lambda e: e["t_s"])

    out_dir.mkdir(parents=True, exist_ok=True)
    t_s.astype("<f8").tofile(out_dir / "time.f64")
    names = list(columns)
    blocks = {}
    for n in names:
        blocks.setdefault(block_of(n), []).append(n)
    column_dir = out_dir / "columns"
    column_dir.mkdir(exist_ok=True)
    for old in column_dir.glob("*.f32"):
        if old.stem not in blocks:
            old.unlink()  # a file of an earlier export that this run does not have
    for block, members in blocks.items():
        with open(column_dir / f"{block}.f32", "wb") as fh:
            for n in members:
                fh.write(columns[n].astype("<f4").tobytes())
    (out_dir / "exoskeleton.urdf").write_text(exo_text)
    (out_dir / "arm.urdf").write_text(arm_text)
    scenario = (header_value(truth, "scenario") or "").split(" (")[0]
    period = header_value(truth, "cycle_period_s")
    manifest = {
        "format": FORMAT,
        "name": run_dir.name,
        "method": read_method(run_dir),
        "scenario": scenario,
        "subject": subject_id(truth),
        "cycle_period_s": float(period) if period else float(np.median(np.diff(t_s))),
        "rows": int(rows),
        "t_first_s": float(t_s[0]),
        "t_last_s": float(t_s[-1]),
        "alignment": {"signal_rows": int(signals.rows), "signal_rows_placed": int(placed.sum()),
                      "offset_syncs": int(offset), "q_rms_rad": residual},
        "urdf": {"exoskeleton": "exoskeleton.urdf", "arm": "arm.urdf"},
        "joints": {"exoskeleton": exo_joints, "arm": arm_joints},
        "cuffs": {c: {"link": f"cuff_{c.lower()}"} for c in CUFFS},
        "time": {"file": "time.f64", "dtype": "float64"},
        "series": {"dtype": "float32", "columns": names,
                   "blocks": [{"file": f"columns/{b}.f32", "columns": m} for b, m in blocks.items()]},
        "states": state_names,
        "events": events,
        "has_hand_reference": bool(np.isfinite(columns.get("ref_p_x", np.array([np.nan]))).any()),
    }
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def main(argv):
    parser = argparse.ArgumentParser(prog="exo-view-export", description=__doc__.split("\n")[0])
    parser.add_argument("run_dir", type=pathlib.Path)
    parser.add_argument("out_dir", type=pathlib.Path)
    parser.add_argument("--repo", type=pathlib.Path,
                        default=pathlib.Path(__file__).resolve().parent.parent.parent,
                        help="the exohil checkout the run's relative paths are in")
    args = parser.parse_args(argv)
    try:
        m = export(args.run_dir, args.out_dir, args.repo.resolve())
    except RunFileError as e:
        print(f"exo-view-export: {e}", file=sys.stderr)
        return 2
    print(f"exo-view-export: {args.run_dir} -> {args.out_dir}: {m['rows']} rows, "
          f"{len(m['series']['columns'])} columns, {len(m['events'])} events, signal log "
          f"offset {m['alignment']['offset_syncs']} SYNCs (q RMS "
          f"{m['alignment']['q_rms_rad']:.2e} rad)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
