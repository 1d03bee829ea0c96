"""scripts/soak_analyse.py, the soak's judge (docs/soak.md), on hand-made run folders: a clean run
passes; each failure the soak must catch fails it and is named in summary.txt's `reasons`: VmRSS
growth beyond the bound after the warm-up (and not within it), fd growth, a missed frame, an
incomplete cycle, a supervisor fault or warning, an exo-sim master loss, a process that died or
exited non-zero, a run short of its cycles, too few samples.

Usage: soak_analyse_test.py   (no arguments; /usr/bin/python3 with matplotlib)
"""

import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ANALYSE = ROOT / "scripts/soak_analyse.py"
SIM_TIME = 600.0
CYCLES = 48000

CTL_OUT = """exo-controller: method bas+fcm, cycle 12500 us (80.0 Hz, lock-step), 1 bus(es), 9 drive(s), 3 sensor(s); bus map config/can/bus_map.yaml
exo-controller: all 9 drives in Operation enabled, 3 sensors streaming; running bas+fcm
exo-controller: run over (duration reached): bringing every drive to a safe state (target torque 0, quick stop 0x0002, then disable voltage 0x0000)
exo-controller: every drive disabled (statusword confirmed, 3 shutdown cycles), sensors stopped (0x0C), nodes pre-operational
exo-controller: summary: method bas+fcm, {cycles} cycles ({sim:.3f} s at 80.0 Hz, lock-step), run time 36.10 s
exo-controller: summary: missed frames: TPDO1 {tpdo1}, TPDO2 0, sensor readings 0; incomplete cycles {incomplete}; real-time overruns 0
exo-controller: summary: tare done at cycle 16 (0 restart(s))
exo-controller: summary: supervisor faults {faults}, warnings {warnings}, final state {state} (cause {cause}), first trip at cycle {trip}
"""
SIM_STOP = ("exo-sim: stopped by signal 2; cycles {cycles}, simulated {sim:.3f} s, frames rx 1, "
            "tx failed 0, SYNCs held at the barrier 0; faults begun 0, frames muted 0, "
            "over-current trips 0; master losses {losses}, cycles without SYNC 0, SYNCs dropped 0, "
            "RPDOs dropped 0, drive reboots 0\n")


def write_run(d, n=60, sim_rss=lambda t: 15148, ctl_rss=lambda t: 5956, sim_fds=lambda t: 7,
              ctl_fds=lambda t: 7, cycles=CYCLES, tpdo1=0, incomplete=0, faults=0, warnings=0,
              ctl_err="", losses=0, sim_extra=""):
    """A run folder: n samples evenly over the simulated time; rss/fds as functions of it."""
    with open(d / "samples.raw", "w") as fh:
        for i in range(n):
            t = SIM_TIME * i / (n - 1)
            fh.write(f"{1000.0 + i:.6f} {t:.3f} {sim_rss(t)} {sim_rss(t)} 8208 {sim_fds(t)} "
                     f"{ctl_rss(t)} {ctl_rss(t)} 744 {ctl_fds(t)}\n")
    tripped = faults > 0
    (d / "controller.out").write_text(CTL_OUT.format(
        cycles=cycles, sim=cycles / 80.0, tpdo1=tpdo1, incomplete=incomplete, faults=faults,
        warnings=warnings, state="quick_stop" if tripped else "running",
        cause="drive timeout" if tripped else "none", trip=1234 if tripped else 0))
    (d / "controller.err").write_text(ctl_err)
    (d / "sim.err").write_text(
        "exo-sim: scenario soak@1.5, subject 1, seed 3\n"
        "exo-sim: [    1.0 s] cycles 80 (80.0/s), simulated 1.000 s, real-time factor 1.00\n"
        + sim_extra + SIM_STOP.format(cycles=cycles + 8, sim=(cycles + 8) / 80.0, losses=losses))


def analyse(d, ctl_rc=0, sim_rc=0, sim_alive=1):
    r = subprocess.run(
        ["/usr/bin/python3", str(ANALYSE), str(d), "--ctl-rc", str(ctl_rc), "--sim-rc",
         str(sim_rc), "--sim-alive", str(sim_alive), "--t-start", "998", "--t-ctl", "999",
         "--t-ctl-end", "1060", "--t-end", "1061", "--sim-time", str(SIM_TIME), "--rate", "80",
         "--cycles", str(CYCLES), "--method", "bas+fcm", "--scenario", "soak@1.5",
         "--rss-bound-mib", "1", "--sample-period", "1"], capture_output=True, text=True)
    summary = {}
    for line in (d / "summary.txt").read_text().splitlines():
        k, _, v = line.partition("=")
        summary[k] = v
    return r.returncode, summary, r.stdout + r.stderr


class SoakAnalyseTest(unittest.TestCase):
    def run_case(self, expect_rc, expect_reason=None, analyse_kw=None, **kw):
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            write_run(d, **kw)
            rc, s, out = analyse(d, **(analyse_kw or {}))
            self.assertEqual(rc, expect_rc, out)
            self.assertEqual(s["verdict"], "pass" if expect_rc == 0 else "fail", out)
            if expect_reason is not None:
                self.assertIn(expect_reason, s["reasons"], out)
            for f in ("samples.csv", "events.csv", "summary.txt", "soak.png"):
                self.assertTrue((d / f).is_file(), f)
            return s

    def test_a_clean_run_passes(self):
        s = self.run_case(0)
        self.assertEqual(s["reasons"], "none")
        self.assertEqual(s["cycles"], str(CYCLES))
        self.assertEqual(s["ctl_rss_growth_kib"], "0")
        self.assertEqual(s["sim_fds_growth"], "0")
        self.assertEqual(s["events"], "0")

    def test_growth_within_the_warm_up_is_not_counted(self):
        # 4 MiB during the first 10 % (bring-up, first touches), flat afterwards.
        s = self.run_case(0, ctl_rss=lambda t: 5956 + (4096 if t >= 50 else 0))
        self.assertEqual(s["ctl_rss_growth_kib"], "0")

    def test_growth_up_to_the_bound_passes(self):
        s = self.run_case(0, sim_rss=lambda t: 15148 + int(1024 * t / SIM_TIME))
        self.assertLessEqual(int(s["sim_rss_growth_kib"]), 1024)

    def test_a_leak_fails(self):
        # 2 MiB over the run (about 40 bytes a cycle): 1.8 MiB after the warm-up.
        s = self.run_case(1, "exo-controller: VmRSS grew by",
                          ctl_rss=lambda t: 5956 + int(2048 * t / SIM_TIME))
        self.assertGreater(int(s["ctl_rss_growth_kib"]), 1024)
        self.assertGreater(float(s["ctl_rss_slope_kib_per_h"]), 10000)

    def test_fd_growth_fails(self):
        self.run_case(1, "exo-sim: open file descriptors grew from 7 to 8",
                      sim_fds=lambda t: 8 if t > 400 else 7)

    def test_a_missed_frame_fails(self):
        self.run_case(1, "missed frames TPDO1 1", tpdo1=1)

    def test_an_incomplete_cycle_fails(self):
        self.run_case(1, "incomplete cycles 2", incomplete=2)

    def test_a_supervisor_fault_fails_and_is_an_event_at_its_cycle(self):
        err = ("exo-controller: [cycle 20000] supervisor: drive timeout (drive 5, axis 0, "
               "value 3) -> quick_stop\n")
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            write_run(d, faults=1, ctl_err=err)
            rc, s, out = analyse(d, ctl_rc=3)
            self.assertEqual(rc, 1, out)
            self.assertIn("supervisor faults 1", s["reasons"])
            self.assertIn("exo-controller exited 3", s["reasons"])
            self.assertEqual(s["events"], "1")
            ev = (d / "events.csv").read_text().splitlines()
            # cycle 20000 at 80 Hz, after exo-sim's 5 bring-up cycles (8 - 3 shutdown cycles)
            self.assertTrue(ev[1].startswith("250.0625,exo-controller,1,"), ev)

    def test_a_supervisor_warning_fails(self):
        self.run_case(1, "warnings 1", warnings=1,
                      ctl_err="exo-controller: [cycle 9] supervisor: missed frame (drive 2, "
                              "axis 0, value 1) -> running\n")

    def test_a_master_loss_fails(self):
        self.run_case(1, "master losses 1", losses=1,
                      sim_extra="exo-sim: no SYNC for 400 cycle periods after SYNC 100: the "
                                "physics runs on exo-sim's own clock (real time) from simulated "
                                "1.2500 s; no TPDOs without SYNC\n")

    def test_a_run_short_of_its_cycles_fails(self):
        self.run_case(1, f"47000 of {CYCLES} cycles", cycles=47000)

    def test_a_dead_simulator_fails(self):
        self.run_case(1, "exo-sim died", analyse_kw={"sim_alive": 0})

    def test_too_few_samples_fail(self):
        self.run_case(1, "only 2 samples", n=3)

    def test_the_scenario_complete_note_is_not_an_event(self):
        s = self.run_case(0, sim_extra="exo-sim: scenario soak@1.5 complete at simulated "
                                       "590.000 s; the arm holds its last reference\n")
        self.assertEqual(s["events"], "0")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
