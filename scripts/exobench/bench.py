"""What every experiment of exo-bench shares: the bench's context (the DBC, the bus map's encoder
scales, the controller's tare and cycle, the person's timeline), the run plan entry, the task
window, the ground-truth reader and the measured (decoded, tared) bus log of a run.

An experiment module (flexibility, adaptability, accuracy, speed, fatigue) provides:
  NAME, METHODS (what --methods may name), DEFAULT_METHODS, QUICK_METHODS, DEFAULT_TRIALS,
  plan(ctx, methods, subjects, trials, quick) -> [RunSpec]   (in the sweep's order)
  analyse(spec, ctx) -> dict          the run's measures (JSON), from its bus log (and, for what
                                      the paper measured outside the bus, its ground truth)
  report(results, out_dir, quick, failures) -> table (JSON), writing report.md, table.json, PNGs
  check(results) -> [problem]         every measure finite and within its physical range
  summary(table) -> [line]            one line per method for the console
"""

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import canlog, metrics


@dataclass
class Context:
    """The bench's fixed inputs (read once from the repository's configuration)."""
    root: Path
    dbc: Path
    counts_per_rad: dict   # joint -> encoder counts per rad at the joint
    tare_samples: int      # config/controller.yaml signals.tare_samples
    period_s: float        # the controller's cycle period [s]
    task_start_s: float    # the person's hold + lead-in before the task (config/sim.yaml human)
    scenarios: dict        # scenario file name (without .yaml) -> its YAML mapping
    kinematics: Path = None  # the exo-kinematics binary (speed experiment)

    @staticmethod
    def load(root, kinematics=None):
        root = Path(root)
        ctl = yaml.safe_load((root / "config/controller.yaml").read_text())
        sim = yaml.safe_load((root / "config/sim.yaml").read_text())
        bus_map = yaml.safe_load((root / "config/can/bus_map.yaml").read_text())
        human = sim.get("human", {})
        scenarios = {p.stem: yaml.safe_load(p.read_text())
                     for p in sorted((root / "config/scenarios").glob("*.yaml"))}
        return Context(root=root, dbc=root / "config/can/exohil.dbc",
                       counts_per_rad=canlog.counts_per_rad_from_bus_map(bus_map),
                       tare_samples=int(ctl.get("signals", {}).get("tare_samples", 40)),
                       period_s=int(ctl.get("cycle", {}).get("period_us", 12500)) * 1e-6,
                       task_start_s=float(human.get("hold_s", 0.5)) +
                       float(human.get("lead_in_s", 1.0)),
                       scenarios=scenarios, kinematics=kinematics)

    def cycles_for(self, task_s):
        """Controller run cycles that cover the person's hold, lead-in and `task_s` seconds of
        the task (the bring-up's SYNCs come before the run cycles, so this is a margin)."""
        return int(math.ceil((self.task_start_s + task_s) / self.period_s)) + 8


@dataclass
class RunSpec:
    """One run of a sweep: the experiment's cell and how to run it."""
    experiment: str
    name: str        # unique in the experiment; the run's folder name
    index: int       # position in the sweep's plan (merge sorts by it)
    method: str      # the controller's --method (or the fatigue condition)
    subject: int
    trial: int
    scenario: str    # exo-sim --scenario
    window_s: float  # task seconds measured (the task's duration, or less with --quick)
    seed: int        # exo-sim --seed (sensor noise) and --trial-seed (donning, motor noise)
    cycles: int = 0  # exo-controller --cycles (set by exo-bench: Context.cycles_for(window_s))
    folder: Path = None
    extra_sim: list = field(default_factory=list)
    extra_ctl: list = field(default_factory=list)
    label: dict = field(default_factory=dict)  # experiment-specific cell (motion, speed, ...)
    # The subject's fitted configurations (fit.py; None: the repository's config/sim.yaml and
    # config/controller.yaml, the exoskeleton fitted to subject 1, as exo-bench --no-fit runs).
    sim_config: Path = None
    ctl_config: Path = None
    exoskeleton: Path = None

    def identity(self):
        return {"name": self.name, "index": self.index, "method": self.method,
                "subject": self.subject, "trial": self.trial, "scenario": self.scenario,
                "seed": self.seed, "window_s": self.window_s, **self.label}


def read_truth(path, columns):
    """exo-sim's ground truth (docs/simulator.md): {column: [values]} of the named columns, one
    value per row, plus 'sync' (int). Raises ValueError naming the file for a missing column."""
    with open(path) as f:
        rows = (line for line in f if not line.startswith("#"))
        reader = csv.reader(rows)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: no header row")
        missing = [c for c in ["sync", *columns] if c not in header]
        if missing:
            raise ValueError(f"{path}: no column {', '.join(missing)}")
        idx = {c: header.index(c) for c in ["sync", *columns]}
        out = {c: [] for c in idx}
        for row in reader:
            if len(row) != len(header):
                continue  # a row cut by a stop mid-write
            out["sync"].append(int(row[idx["sync"]]))
            for c in columns:
                out[c].append(float(row[idx[c]]))
    return out


def task_window(truth_path, window_s):
    """(first SYNC, last SYNC) of the task's first `window_s` seconds: the rows of the ground
    truth whose task time is in [0, window_s] (the experiment's clock: when the person started,
    as the paper's experimenters knew it; no measure comes from it)."""
    t = read_truth(truth_path, ["task_t_s"])
    ks = [k for k, tt in zip(t["sync"], t["task_t_s"])
          if math.isfinite(tt) and -1e-9 <= tt <= window_s + 1e-9]
    if not ks:
        raise ValueError(f"{truth_path}: no row with task time in [0, {window_s}] s")
    return min(ks), max(ks)


@dataclass
class MeasuredRun:
    """A run's bus log, decoded and tared as exo-controller tares (metrics.tared)."""
    log: object      # canlog.BusLog
    tared: dict      # sensor -> {SYNC: [fx fy fz tx ty tz]} after the tare
    bias: dict       # sensor -> the tare's bias
    start_sync: int  # the controller's first run cycle
    first_sync: int  # the task window measured: [first_sync, last_sync]
    last_sync: int


def measure(spec, ctx, window_s=None):
    """The decoded and tared bus log of `spec`'s run and its task window. Raises ValueError when
    the run cannot be measured (drives never enabled, the log ends before the window does)."""
    d = Path(spec.folder)
    log = canlog.read(d / "bus.log", ctx.dbc, ctx.counts_per_rad)
    start = canlog.first_run_sync(log)
    if start is None:
        raise ValueError(f"{d}: the drives never were all in Operation enabled")
    tared, bias = metrics.tared(log, ctx.tare_samples, start)
    first, last = task_window(d / "truth.csv", spec.window_s if window_s is None else window_s)
    tare_end = min(min(r) for r in tared.values())
    if first < tare_end:
        raise ValueError(f"{d}: the task starts at SYNC {first}, before the tare ends at SYNC "
                         f"{tare_end}")
    if log.syncs < last:
        raise ValueError(f"{d}: {log.syncs} SYNCs in the log, the task window ends at {last}")
    return MeasuredRun(log=log, tared=tared, bias=bias, start_sync=start, first_sync=first,
                       last_sync=last)


def component(run, sensor, axis):
    """[(SYNC, value)] of one tared axis of one sensor over the run's task window."""
    r = run.tared[sensor]
    return [(k, r[k][axis]) for k in sorted(r) if run.first_sync <= k <= run.last_sync]


def finite_within(values, bound):
    return all(math.isfinite(v) and abs(v) <= bound for v in values)


def matplotlib_pyplot():
    """matplotlib's pyplot on the Agg backend, or None when matplotlib is missing."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def exoskeleton_of(spec, ctx):
    """The exoskeleton configuration `spec` ran with: its fit, the copy of it in the run's folder
    (runs.run keeps one, for a run analysed again), or the repository's."""
    if spec.exoskeleton is not None:
        return Path(spec.exoskeleton)
    if spec.folder is not None and (Path(spec.folder) / "exoskeleton.yaml").exists():
        return Path(spec.folder) / "exoskeleton.yaml"
    return ctx.root / "config/exoskeleton.yaml"


def spec_of(result, folder):
    """The RunSpec a result.json was measured from (to analyse its logs again)."""
    label = {k: v for k, v in result.items()
             if k in ("motion", "speed", "shape", "controller_method")}
    return RunSpec("", result["name"], result["index"], result["method"], result["subject"],
                   result["trial"], result["scenario"], result["window_s"], seed=result["seed"],
                   folder=Path(folder), label=label)


def failed_runs(failures):
    """A report's lines listing the runs that failed (none: no lines)."""
    if not failures:
        return []
    return ["Runs that failed (not in the table):", ""] + [f"- {f}" for f in failures] + [""]


def figure(alt, file, caption):
    """A report's lines showing the figure `file` (next to report.md) with its caption."""
    return [f"![{alt}]({file})", "", caption, ""]
