#!/usr/bin/python3
"""exo-view-export on bad input: exit 2 and one line naming the file, the line (and character
column) and what was expected; on the fixture: exit 0 and a manifest whose columns, events and
binary sizes agree. Each bad file is the recorded fixture with one fault put in.

    export_errors_test.py FIXTURE_RUN_DIR WORK_DIR
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent.parent
EXPORT = REPO / "viewer" / "export" / "exo_view_export.py"
failures = []
passed = 0


def check(ok, what):
    global passed
    if ok:
        passed += 1
    else:
        failures.append(what)
        print(f"FAIL: {what}")


def run(run_dir, out):
    p = subprocess.run(["/usr/bin/python3", str(EXPORT), str(run_dir), str(out)],
                       capture_output=True, text=True, check=False)
    return p.returncode, p.stderr.strip()


def corrupt(name, edit, fixture, work):
    d = work / name
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(fixture, d, ignore=shutil.ignore_patterns("exo-view"))
    edit(d)
    return d


def main():
    fixture, work = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    work.mkdir(parents=True, exist_ok=True)
    lines = (fixture / "truth.csv").read_text().splitlines()
    header_at = next(i for i, l in enumerate(lines) if not l.startswith("#"))
    width = len(lines[header_at].split(","))

    def short_last_line(d):
        t = list(lines)
        t[-1] = ",".join(t[-1].split(",")[:7])
        (d / "truth.csv").write_text("\n".join(t) + "\n")
    code, err = run(corrupt("short", short_last_line, fixture, work), work / "short.out")
    check(code == 2 and f"truth.csv:{len(lines)}: expected {width} comma-separated values" in err
          and "got 7" in err, f"short last line: {code} {err}")

    def bad_number(d):
        t = list(lines)
        cells = t[header_at + 3].split(",")
        cells[5] = "1.2.3"
        t[header_at + 3] = ",".join(cells)
        (d / "truth.csv").write_text("\n".join(t) + "\n")
    code, err = run(corrupt("number", bad_number, fixture, work), work / "number.out")
    cells = lines[header_at + 3].split(",")
    col = sum(len(c) + 1 for c in cells[:5]) + 1
    name = lines[header_at].split(",")[5]
    check(code == 2 and f"truth.csv:{header_at + 4}:{col}: column '{name}': expected a number, "
          "got '1.2.3'" in err, f"bad number: {code} {err}")

    def no_config(d):
        t = [l for l in lines if not l.startswith("# config ")]
        (d / "truth.csv").write_text("\n".join(t) + "\n")
    code, err = run(corrupt("config", no_config, fixture, work), work / "config.out")
    check(code == 2 and "truth.csv:1: expected a '# config FILE' header line" in err,
          f"no config line: {code} {err}")

    def comments_only(d):
        (d / "signals.csv").write_text("# exo-controller signal log, format 1\n")
    code, err = run(corrupt("empty", comments_only, fixture, work), work / "empty.out")
    check(code == 2 and "signals.csv:2: expected a header line of column names" in err,
          f"signal log without header: {code} {err}")

    def other_run(d):
        s = (d / "signals.csv").read_text().splitlines()
        hdr = next(i for i, l in enumerate(s) if not l.startswith("#"))
        cols = s[hdr].split(",")
        q = cols.index("q_EL2")
        for i in range(hdr + 1, len(s)):
            c = s[i].split(",")
            c[q] = str(float(c[q]) + 1.0)  # a different run: the elbow 57 deg off
            s[i] = ",".join(c)
        (d / "signals.csv").write_text("\n".join(s) + "\n")
    code, err = run(corrupt("other", other_run, fixture, work), work / "other.out")
    out = work / "other.out" / "manifest.json"
    rms = json.loads(out.read_text())["alignment"]["q_rms_rad"] if code == 0 else None
    check(code == 0 and rms is not None and rms > 0.1,
          f"a mismatched signal log shows in the alignment residual: {code} {err} rms {rms}")

    # A fault schedule line as exo-sim prints it (sim/tools/exo_sim.cpp) becomes a timeline
    # event at the truth rows of its SYNCs (the fixture has none: closed-loop injects no fault).
    def with_fault(d):
        with open(d / "sim.err", "a") as fh:
            fh.write("exo-sim: fault emcy=0x2310:EL2@2.5+0.5: SYNC 201 of vcan0 until SYNC 241\n")
    code, err = run(corrupt("fault", with_fault, fixture, work), work / "fault.out")
    manifest = work / "fault.out" / "manifest.json"
    events = json.loads(manifest.read_text())["events"] if code == 0 else []
    faults = [e for e in events if e["kind"] == "fault"]
    sync_t = {int(l.split(",")[0]): float(l.split(",")[2]) for l in lines[header_at + 1:]
              if l.split(",")[1] == "0"}
    check(len(faults) == 1 and faults[0]["t_s"] == sync_t[201] and faults[0]["end_s"] == sync_t[241]
          and "emcy=0x2310:EL2@2.5+0.5" in faults[0]["text"],
          f"a fault line gives one event at SYNC 201's time {sync_t.get(201)}: {faults}")
    check(any(e["kind"] == "master" for e in events), "the master's loss is an event")

    code, err = run(fixture, work / "good")
    check(code == 0, f"the fixture exports: {code} {err}")
    if code == 0:
        m = json.loads((work / "good" / "manifest.json").read_text())
        rows = len(lines) - header_at - 1
        check(m["rows"] == rows, f"manifest rows {m['rows']} = {rows}")
        blocks = m["series"]["blocks"]
        listed = sorted(n for b in blocks for n in b["columns"])
        check(listed == sorted(m["series"]["columns"]), f"every column in one block ({len(listed)})")
        files = sorted(str(p.relative_to(work / "good")) for p in (work / "good").glob("columns/*"))
        check(files == sorted(b["file"] for b in blocks), f"one file per block: {files}")
        for b in blocks:
            size = os.path.getsize(work / "good" / b["file"])
            check(size == rows * 4 * len(b["columns"]), f"{b['file']}: {size} bytes")
        exo_q = next(b for b in blocks if b["file"] == "columns/exo_q.f32")
        check(exo_q["columns"] == [f"exo_q_{j}" for j in m["joints"]["exoskeleton"]],
              f"the exo_q block: {exo_q['columns']}")
        check(os.path.getsize(work / "good" / "time.f64") == rows * 8, "time.f64 size")
        rms = m["alignment"]["q_rms_rad"]
        check(rms < 1e-4, f"alignment residual {rms}")
        check(m["alignment"]["signal_rows_placed"] == m["alignment"]["signal_rows"],
              "every signal row on a truth row")
        check(m["joints"]["exoskeleton"] == ["SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1",
                                             "WR2", "WR3"], "exoskeleton joints")
    print(f"viewer export: {passed} passed, {len(failures)} failed")
    return 0 if not failures and passed else 1


if __name__ == "__main__":
    sys.exit(main())
