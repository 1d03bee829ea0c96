"""One tuning procedure for every method's force-feedback gains (issue 17 item 1;
scripts/tune-gains, config/tuning.yaml, docs/control-law.md "Tuning: one procedure for every
method").

For a method and a joint group (config/tuning.yaml `groups:`: shoulder, elbow, wrist), one
scalar k multiplies the method's reference gain vectors (`methods:`) on the group's joints into
its keys of config/controller_law.yaml, the other groups' gains at 0. Each trial gain runs the
real exo-sim and exo-controller in lock-step (scripts/exobench/runs.py: the 10 Hz filter, the
one-cycle delay, the strapped person with the trial's donning) on every task; the run is
unstable when the supervisor trips or a strap force oscillates (`oscillation`). k is doubled
from `start` until a run is unstable, then bisected to `resolution`; the group's critical gain
k_c is the middle of the last bracket and its tuned gain k_c / margin, the same margin for every
group of every method. Below those bounds the performance term chooses one fraction f of
`candidates` for all the method's groups at once (`fraction_of`): the smallest whose strap load
(`load_cost`: the true strap force RMS over the tasks, against the run without feedback) is
within `selection_tolerance` of the lowest (`select`); that candidate has run stable on every
task with the groups together.
"""

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from . import bench

JOINTS = ("SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3")
CUFFS = ("UA", "FA", "HA")  # exo-sim's strap names (truth columns strap_<S>_*)


class TuningError(ValueError):
    """A tuning file or law file that cannot be used; the message names the file and key."""


@dataclass
class Task:
    scenario: str
    subject: int
    trial: int
    seconds: float
    # The wearer's co-contraction: exo-sim's human.joint_impedance_scale (1 = the defaults; a
    # stiff wearer above 1, docs/control-law.md "Tuning").
    joint_impedance_scale: float = 1.0

    @property
    def name(self):
        stiff = (f"_stiff{self.joint_impedance_scale:g}" if self.joint_impedance_scale != 1.0
                 else "")
        return f"{self.scenario.replace('@', '_at_')}_s{self.subject}_t{self.trial}{stiff}"

    @property
    def seed(self):
        return 1000 * self.subject + self.trial  # exo-bench's trial seed (docs/experiments.md)


@dataclass
class Settings:
    source: Path
    margin: float
    resolution: float
    start: float
    max_k: float
    check_band: float
    candidates: list   # fractions of k_c / margin tried by the performance term, ascending [-]
    selection_tolerance: float  # a smaller f within this fraction of the lowest load wins [-]
    smoothing_s: float
    oscillation_ratio: float
    oscillation_floor_n: float
    tasks: list
    groups: dict   # group -> [joint indices]
    methods: dict  # method -> {law key: [9 reference values]}


def _need(d, key, where, kind=float, lo=None, hi=None):
    if not isinstance(d, dict) or key not in d:
        raise TuningError(f"{where}: {key}: missing")
    v = d[key]
    try:
        v = kind(v)
    except (TypeError, ValueError):
        raise TuningError(f"{where}: {key}: expected a {kind.__name__}, got {v!r}") from None
    if isinstance(v, float) and not math.isfinite(v):
        raise TuningError(f"{where}: {key}: expected a finite number, got {v}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise TuningError(f"{where}: {key}: expected a value in [{lo}, {hi}], got {v}")
    return v


def load_settings(path):
    """config/tuning.yaml; raises TuningError naming the file and the key."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise TuningError(f"{path}: {e}") from None
    if not isinstance(doc, dict):
        raise TuningError(f"{path}: expected a mapping")
    known = {"margin", "resolution", "start", "max_k", "check_band", "candidates",
             "selection_tolerance", "instability", "tasks", "groups", "methods"}
    for k in doc:
        if k not in known:
            raise TuningError(f"{path}: {k}: unknown key (expected {', '.join(sorted(known))})")
    w = str(path)
    inst = doc.get("instability")
    s = Settings(source=path,
                 margin=_need(doc, "margin", w, lo=1.0, hi=10.0),
                 resolution=_need(doc, "resolution", w, lo=0.001, hi=0.5),
                 start=_need(doc, "start", w, lo=1e-3, hi=10.0),
                 max_k=_need(doc, "max_k", w, lo=1e-3, hi=100.0),
                 check_band=_need(doc, "check_band", w, lo=0.0, hi=0.9),
                 candidates=[],
                 selection_tolerance=_need(doc, "selection_tolerance", w, lo=0.0, hi=0.5),
                 smoothing_s=_need(inst, "smoothing_s", w + ": instability", lo=0.05, hi=2.0),
                 oscillation_ratio=_need(inst, "oscillation_ratio", w + ": instability", lo=1.0,
                                         hi=100.0),
                 oscillation_floor_n=_need(inst, "oscillation_floor_n", w + ": instability",
                                           lo=0.0, hi=100.0),
                 tasks=[], groups={}, methods={})
    if s.max_k < s.start:
        raise TuningError(f"{w}: max_k: expected >= start ({s.start}), got {s.max_k}")
    cands = doc.get("candidates")
    if (not isinstance(cands, list) or not cands or
            not all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x <= 1
                    for x in cands) or
            any(b <= a for a, b in zip(cands, cands[1:]))):
        raise TuningError(f"{w}: candidates: expected ascending fractions in (0, 1] of the "
                          f"stability bound, got {cands!r}")
    s.candidates = [float(x) for x in cands]
    tasks = doc.get("tasks")
    if not isinstance(tasks, list) or not tasks:
        raise TuningError(f"{w}: tasks: expected a list of {{scenario, subject, trial, seconds}}")
    for i, t in enumerate(tasks):
        where = f"{w}: tasks[{i}]"
        if not isinstance(t, dict) or not isinstance(t.get("scenario"), str):
            raise TuningError(f"{where}: scenario: expected a scenario name")
        unknown = set(t) - {"scenario", "subject", "trial", "seconds", "joint_impedance_scale"}
        if unknown:
            raise TuningError(f"{where}: {sorted(unknown)[0]}: unknown key (expected scenario, "
                              "subject, trial, seconds, joint_impedance_scale)")
        scale = (_need(t, "joint_impedance_scale", where, float, 0.2, 5.0)
                 if "joint_impedance_scale" in t else 1.0)
        s.tasks.append(Task(t["scenario"], _need(t, "subject", where, int, 1, 1000000),
                            _need(t, "trial", where, int, 1, 999),
                            _need(t, "seconds", where, float, 0.5, 600.0), scale))
    groups = doc.get("groups")
    if not isinstance(groups, dict) or not groups:
        raise TuningError(f"{w}: groups: expected a mapping group -> [joint names]")
    seen = []
    for g, joints in groups.items():
        if (not isinstance(joints, list) or not joints or
                not all(j in JOINTS for j in joints)):
            raise TuningError(f"{w}: groups.{g}: expected a list of joints of {', '.join(JOINTS)}")
        s.groups[str(g)] = [JOINTS.index(j) for j in joints]
        seen += joints
    if sorted(seen) != sorted(JOINTS):
        raise TuningError(f"{w}: groups: expected every joint in exactly one group, got "
                          f"{', '.join(seen)}")
    methods = doc.get("methods")
    if not isinstance(methods, dict) or not methods:
        raise TuningError(f"{w}: methods: expected a mapping method -> {{law key: 9 numbers}}")
    for m, keys in methods.items():
        if m not in ("ff", "vmc", "bas", "fcm", "bas+fcm"):
            raise TuningError(f"{w}: methods.{m}: unknown method (expected ff, vmc, bas, fcm, "
                              "bas+fcm)")
        if not isinstance(keys, dict) or not keys:
            raise TuningError(f"{w}: methods.{m}: expected a mapping law key -> 9 numbers")
        for key, ref in keys.items():
            if (not isinstance(ref, list) or len(ref) != 9 or
                    not all(isinstance(x, (int, float)) and math.isfinite(x) and x >= 0
                            for x in ref)):
                raise TuningError(f"{w}: methods.{m}.{key}: expected 9 numbers >= 0")
        s.methods[m] = {k: [float(x) for x in v] for k, v in keys.items()}
    return s


def with_joint_impedance(sim_text, scale, source):
    """The exo-sim configuration text `sim_text` with human.joint_impedance_scale set to
    `scale` (the key replaced where it is, else added at the top of the human: section);
    raises TuningError naming `source` when the file has no human: section."""
    lines = sim_text.splitlines()
    value = f"  joint_impedance_scale: {scale:g}"
    try:
        start = lines.index("human:")
    except ValueError:
        raise TuningError(f"{source}: human: expected a section to set "
                          "joint_impedance_scale in") from None
    end = start + 1
    while end < len(lines) and (lines[end].startswith(" ") or not lines[end].strip()):
        end += 1
    for i in range(start + 1, end):
        if re.match(r"^  joint_impedance_scale:", lines[i]):
            lines[i] = value
            return "\n".join(lines) + "\n"
    lines.insert(start + 1, value)
    return "\n".join(lines) + "\n"


# --- the law file, edited as text (its comments and layout stay) -----------------------------

_LIST = re.compile(r"^(?P<head>  (?P<name>[a-z_]+): \[)(?P<values>[^\]]*)(?P<tail>\].*)$")


def _key_line(lines, key, source):
    """Index of the line of `section.name: [...]` in the law file's lines."""
    section, _, name = key.partition(".")
    if not name or "." in name:
        raise TuningError(f"{source}: {key}: expected a key section.name")
    inside = False
    for i, line in enumerate(lines):
        if re.match(r"^[a-z_]+:", line):
            inside = line.split(":")[0] == section
            continue
        m = _LIST.match(line)
        if inside and m and m.group("name") == name:
            return i
    raise TuningError(f"{source}: {key}: no such list in the file")


def read_law_list(text, key, source):
    """The 9 numbers of `key` (section.name) in the law file's text."""
    lines = text.splitlines()
    m = _LIST.match(lines[_key_line(lines, key, source)])
    try:
        return [float(x) for x in m.group("values").split(",")]
    except ValueError:
        raise TuningError(f"{source}: {key}: expected numbers") from None


def set_law_lists(text, values, source):
    """The law file's text with every key of `values` ({section.name: [9 numbers]}) replaced;
    the rest of each line (its comment) stays, aligned."""
    lines = text.splitlines()
    for key, vals in values.items():
        i = _key_line(lines, key, source)
        m = _LIST.match(lines[i])
        old_len = len(m.group("values"))
        new = ", ".join(format_gain(v) for v in vals)
        tail = m.group("tail")
        # Keep the comment's column where the new list is not longer than the old one.
        if len(new) < old_len and "#" in tail:
            bracket, comment = tail.split("#", 1)
            tail = bracket.rstrip() + " " * (old_len - len(new) + len(bracket) -
                                             len(bracket.rstrip())) + "#" + comment
        lines[i] = m.group("head") + new + tail
    return "\n".join(lines) + ("\n" if text.endswith("\n") else "")


def format_gain(v):
    """A gain as written to the law file: 3 significant digits (the bisection's resolution is
    5 %, so more would claim a precision the procedure does not have)."""
    return f"{v:.3g}"


def per_joint(settings, ks):
    """The 9 per-joint factors of {group: k} (a group not named: 0, its feedback off)."""
    out = [0.0] * len(JOINTS)
    for g, k in ks.items():
        for j in settings.groups[g]:
            out[j] = k
    return out


def law_values(settings, method, ks):
    """{law key: per-joint k x reference} of `method` for {group: k}."""
    f = per_joint(settings, ks)
    return {key: [fj * r for fj, r in zip(f, ref)]
            for key, ref in settings.methods[method].items()}


def committed_k(settings, method, law_text, source):
    """{group: k} the committed law file holds for `method`: every listed value of the group's
    joints / its reference, which must be one and the same k in each group (to the file's 3
    digits)."""
    out = {}
    for g, joints in settings.groups.items():
        ks = []
        for key, ref in settings.methods[method].items():
            vals = read_law_list(law_text, key, source)
            for j in joints:
                if ref[j] > 0:
                    ks.append(vals[j] / ref[j])
                elif vals[j] != 0:
                    raise TuningError(f"{source}: {key}[{j}]: non-zero where the reference is 0")
        if not ks:
            raise TuningError(f"{source}: {method}: no gain of group {g} with a non-zero "
                              "reference")
        k = sum(ks) / len(ks)
        if max(ks) - min(ks) > 0.005 * max(abs(k), 1e-9) + 1e-9:
            raise TuningError(f"{source}: {method}: its {g} gains are not one k times the "
                              f"reference of {settings.source} ({min(ks):.4g} .. {max(ks):.4g})")
        out[g] = k
    return out


def rounded(k):
    """k as the law file will hold it (format_gain of k x a reference of 1)."""
    return float(format_gain(k))


# --- one run's verdict -----------------------------------------------------------------------

def oscillation(truth_path, seconds, period_s, smoothing_s):
    """{cuff: RMS [N]} of the strap force norm's part above the person's motion: |F| minus its
    centred moving average over `smoothing_s`, over the task's first `seconds` (exo-sim's
    strap_<S>_fx..fz, the force the person feels; the moving average's window of 0.2 s passes
    little below 2.5 Hz, where the tasks and the motor noise are). Also 'max_n': the largest
    |F| of any cuff, and 'load_<S>': the RMS of |F| itself [N], the load the cuff carries
    (the performance term's measure, `load_cost`)."""
    cols = [f"strap_{c}_{a}" for c in CUFFS for a in ("fx", "fy", "fz")]
    t = bench.read_truth(truth_path, ["task_t_s", *cols])
    rows = [i for i, tt in enumerate(t["task_t_s"])
            if math.isfinite(tt) and -1e-9 <= tt <= seconds + 1e-9]
    if len(rows) < 10:
        raise ValueError(f"{truth_path}: {len(rows)} rows of task time in [0, {seconds}] s")
    half = max(1, int(round(smoothing_s / period_s / 2)))
    out, fmax = {}, 0.0
    for c in CUFFS:
        norm = [math.sqrt(sum(t[f"strap_{c}_{a}"][i] ** 2 for a in ("fx", "fy", "fz")))
                for i in rows]
        if not all(math.isfinite(x) for x in norm):
            out[c] = out[f"load_{c}"] = math.inf
            continue
        fmax = max(fmax, max(norm))
        out[f"load_{c}"] = math.sqrt(sum(x * x for x in norm) / len(norm))
        res = []
        for j in range(half, len(norm) - half):
            window = norm[j - half:j + half + 1]
            res.append(norm[j] - sum(window) / len(window))
        out[c] = math.sqrt(sum(r * r for r in res) / len(res)) if res else 0.0
    out["max_n"] = fmax
    return out


@dataclass
class Verdict:
    stable: bool
    why: str


def judge(settings, ok, why, osc, baseline):
    """A run's verdict: `ok` False is a run that could not be made (no verdict: raises); `why`
    non-empty is the supervisor's trip (the loop left the bench's safe envelope: unstable);
    else unstable when a cuff's strap force oscillates above max(oscillation_ratio x the
    same task's run without feedback, oscillation_floor_n)."""
    if not ok:
        raise RuntimeError(why)
    if why:
        return Verdict(False, why)
    for c in CUFFS:
        bound = max(settings.oscillation_ratio * baseline[c], settings.oscillation_floor_n)
        if not osc[c] <= bound:
            return Verdict(False, f"{c} strap force oscillates: {osc[c]:.2f} N RMS above the "
                                  f"motion (bound {bound:.2f} N)")
    return Verdict(True, "")


def bisect(settings, stable_at):
    """The search over k: doubling from `start`, then bisection. `stable_at(k)` -> bool runs
    every task at k. Returns (largest stable k, smallest unstable k or None, [k tried])."""
    tried = []
    lo, hi, k = 0.0, None, settings.start
    while k <= settings.max_k * (1 + 1e-9):
        tried.append(k)
        if stable_at(k):
            lo = k
            k *= 2.0
        else:
            hi = k
            break
    if hi is None:
        return lo, None, tried
    while hi - lo > settings.resolution * hi:
        k = 0.5 * (lo + hi)
        tried.append(k)
        if stable_at(k):
            lo = k
        else:
            hi = k
    return lo, hi, tried


def critical(lo, hi):
    """The critical gain: the middle of the last bracket."""
    return 0.5 * (lo + hi)


# --- the performance term --------------------------------------------------------------------

def load_cost(per_task, baselines):
    """The strap load of one trial gain [-]: over the tasks, the mean of (the three cuffs' true
    strap force RMS, summed) / (the same of the task's run without feedback). Each task weighs
    alike whatever its forces' size; 1 is no better than no feedback. `per_task` and
    `baselines` are lists of `oscillation` results in the same task order."""
    if len(per_task) != len(baselines) or not per_task:
        raise ValueError("load_cost: one result per task expected")
    total = 0.0
    for osc, base in zip(per_task, baselines):
        ref = sum(base[f"load_{c}"] for c in CUFFS)
        if not ref > 0:
            raise ValueError("load_cost: a run without feedback carries no strap load")
        total += sum(osc[f"load_{c}"] for c in CUFFS) / ref
    return total / len(per_task)


def fraction_of(bound, f):
    """{group: k}: the fraction f of each group's bound {group: k_c / margin}, as the law file
    holds it (3 digits)."""
    return {g: rounded(f * k) for g, k in bound.items()}


def select(settings, costs):
    """The performance term's choice from {f: cost} (math.inf for an unstable candidate): the
    smallest f whose cost is within `selection_tolerance` of the lowest. Smaller wins ties: on a
    flat stretch the lower gain keeps more margin and the choice does not flip between two gains
    on a difference of a few per cent. None when every candidate was unstable."""
    finite = [c for c in costs.values() if math.isfinite(c)]
    if not finite:
        return None
    best = min(finite)
    return min(f for f, c in costs.items() if c <= best * (1 + settings.selection_tolerance))


def recorded(settings, methods, path, law_text=None, law_source=None):
    """{method: row} of a recorded run (config/tuned_gains.json, or an earlier OUT/table.json),
    checked before any run: every group with its critical gain (each row's groups get their
    bound `k_max` = critical / margin); with `law_text`, also that the law file holds the
    record's choice for each group, to the file's 3 digits. Raises TuningError naming the file."""
    try:
        rows = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise TuningError(f"{path}: {e} (written by scripts/tune-gains --write)") from None
    if not isinstance(rows, list):
        raise TuningError(f"{path}: expected a list of rows, one per method")
    by_method = {r.get("method"): r for r in rows if isinstance(r, dict)}
    out = {}
    for m in methods:
        r = by_method.get(m)
        if r is None:
            raise TuningError(f"{path}: {m}: no row (run scripts/tune-gains --write)")
        for g in settings.groups:
            x = r.get("groups", {}).get(g)
            if not isinstance(x, dict) or not isinstance(x.get("critical_k"), (int, float)):
                raise TuningError(f"{path}: {m}.groups.{g}.critical_k: expected a number")
            x["k_max"] = rounded(x["critical_k"] / settings.margin)
        if law_text is not None:
            cands = r.get("candidates")
            if (not isinstance(r.get("tuned_k"), dict) or
                    not isinstance(r.get("fraction"), (int, float)) or
                    not isinstance(cands, dict) or not cands or
                    f"{r['fraction']:g}" not in cands):
                raise TuningError(f"{path}: {m}: expected the candidates, the chosen fraction "
                                  "among them and its gains")
            try:
                [float(f) for f in cands]
            except ValueError:
                raise TuningError(f"{path}: {m}.candidates: expected fractions as keys") from None
            for g, k in committed_k(settings, m, law_text, law_source).items():
                want = r["tuned_k"].get(g)
                if not isinstance(want, (int, float)) or abs(want - k) > 0.005 * want:
                    raise TuningError(
                        f"{law_source}: {m}: its {g} gains are {k:.4g} x the reference, but "
                        f"{path} chose {want} (scripts/tune-gains --write writes both)")
        out[m] = r
    return out
