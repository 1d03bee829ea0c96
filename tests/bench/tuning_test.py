"""scripts/tune-gains' procedure (scripts/exobench/tuning.py) on inputs whose answers are known:
the law file edited as text (only the tuned lines change, comments stay), the committed k read
back, the search's bracket around a known boundary, the oscillation measure against the
analytic response of a centred moving average, the verdicts, and the performance term's cost
and choice."""

import math
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from exobench import tuning  # noqa: E402

LAW = ROOT / "config/controller_law.yaml"
SETTINGS = ROOT / "config/tuning.yaml"
PERIOD = 0.0125


def write_truth(path, strap):
    """A ground truth with task time 0, T, 2T, ... and strap forces strap(cuff, i) on fx."""
    cols = [f"strap_{c}_{a}" for c in tuning.CUFFS for a in ("fx", "fy", "fz")]
    lines = ["# exo-sim ground truth (test)", ",".join(["sync", "task_t_s", *cols])]
    for i in range(400):
        vals = []
        for c in tuning.CUFFS:
            vals += [strap(c, i), 0.0, 0.0]
        lines.append(",".join([str(i + 1), repr(i * PERIOD), *map(repr, vals)]))
    Path(path).write_text("\n".join(lines) + "\n")


class TuningLawFileTest(unittest.TestCase):
    def test_only_the_tuned_lines_change_and_read_back(self):
        text = LAW.read_text()
        new = tuning.set_law_lists(text, {"ff.gain": [0.45] * 9,
                                          "bas_fcm.fcm_gain": [0.125] * 9}, str(LAW))
        old_lines, new_lines = text.splitlines(), new.splitlines()
        self.assertEqual(len(old_lines), len(new_lines))
        changed = [i for i, (a, b) in enumerate(zip(old_lines, new_lines)) if a != b]
        self.assertEqual(len(changed), 2)
        for i in changed:  # the comment stays on the line
            self.assertEqual(old_lines[i].split("#", 1)[1], new_lines[i].split("#", 1)[1])
        self.assertEqual(tuning.read_law_list(new, "ff.gain", "x"), [0.45] * 9)
        self.assertEqual(tuning.read_law_list(new, "bas_fcm.fcm_gain", "x"), [0.125] * 9)
        # fcm.gain (another section's key of the same name) is untouched
        self.assertEqual(tuning.read_law_list(new, "fcm.gain", "x"),
                         tuning.read_law_list(text, "fcm.gain", "x"))

    def test_unknown_key_names_the_file_and_key(self):
        with self.assertRaisesRegex(tuning.TuningError, r"law\.yaml: ff\.gian: no such list"):
            tuning.set_law_lists(LAW.read_text(), {"ff.gian": [1] * 9}, "law.yaml")

    def test_committed_k_is_the_common_ratio_or_refused(self):
        s = tuning.load_settings(SETTINGS)
        ks = {"shoulder": 0.37, "elbow": 0.5, "wrist": 0.125}
        values = tuning.law_values(s, "bas+fcm", ks)
        self.assertEqual(values["bas_fcm.bas_gain"], [0.37] * 4 + [0.5] * 2 + [0.125] * 3)
        text = tuning.set_law_lists(LAW.read_text(), values, str(LAW))
        got = tuning.committed_k(s, "bas+fcm", text, "x")
        for g, k in ks.items():
            self.assertAlmostEqual(got[g], k, places=9)
        # one elbow joint off the group's k
        bad = tuning.set_law_lists(text, {"bas_fcm.fcm_gain": [0.37] * 4 + [0.5, 0.4] +
                                          [0.125] * 3}, str(LAW))
        with self.assertRaisesRegex(tuning.TuningError, "elbow gains are not one k"):
            tuning.committed_k(s, "bas+fcm", bad, "x")


class TuningSettingsTest(unittest.TestCase):
    def test_repository_file_loads(self):
        s = tuning.load_settings(SETTINGS)
        self.assertEqual(set(s.methods), {"ff", "vmc", "bas", "fcm", "bas+fcm"})
        self.assertGreaterEqual(s.margin, 1.0)
        # every key the procedure writes is a list of the repository's law file
        for m in s.methods:
            tuning.set_law_lists(LAW.read_text(),
                                 tuning.law_values(s, m, {g: 1.0 for g in s.groups}), str(LAW))

    def test_bad_values_name_the_key(self):
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "t.yaml"
            p.write_text(SETTINGS.read_text().replace("margin: 2.0", "margin: 0.5"))
            with self.assertRaisesRegex(tuning.TuningError, r"t\.yaml: margin: expected a value"):
                tuning.load_settings(p)
            p.write_text(SETTINGS.read_text().replace("resolution:", "resolutoin:"))
            with self.assertRaisesRegex(tuning.TuningError, "resolutoin: unknown key"):
                tuning.load_settings(p)
            p.write_text(SETTINGS.read_text().replace("wrist: [WR1, WR2, WR3]", "wrist: [WR1, WR2]"))
            with self.assertRaisesRegex(tuning.TuningError, "every joint in exactly one group"):
                tuning.load_settings(p)


class TuningStiffWearerTest(unittest.TestCase):
    def test_task_scale_parses_and_names_the_run(self):
        s = tuning.load_settings(SETTINGS)
        stiff = [t for t in s.tasks if t.joint_impedance_scale != 1.0]
        self.assertTrue(stiff, "config/tuning.yaml has a stiff wearer among its tasks")
        self.assertTrue(stiff[0].name.endswith(f"_stiff{stiff[0].joint_impedance_scale:g}"))
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "t.yaml"
            p.write_text(SETTINGS.read_text().replace("joint_impedance_scale: 5",
                                                      "joint_impedance_scale: 9"))
            with self.assertRaisesRegex(tuning.TuningError,
                                        r"tasks\[\d\]: joint_impedance_scale: expected a value"):
                tuning.load_settings(p)
            p.write_text(SETTINGS.read_text().replace("joint_impedance_scale: 5", "stiff: 5"))
            with self.assertRaisesRegex(tuning.TuningError, "stiff: unknown key"):
                tuning.load_settings(p)

    def test_sim_config_gets_the_scale_in_its_human_section(self):
        text = (ROOT / "config/sim.yaml").read_text()
        out = tuning.with_joint_impedance(text, 3.0, "sim.yaml")
        human = out.split("\nhuman:\n", 1)[1].split("\n\n", 1)[0]
        self.assertIn("  joint_impedance_scale: 3", human.splitlines())
        self.assertEqual(out.count("joint_impedance_scale: "), text.count("joint_impedance_scale: "))
        bare = "paths: {}\nhuman:\n  enabled: true\n\nstraps:\n  attach_s: 0.45\n"
        added = tuning.with_joint_impedance(bare, 2.5, "x.yaml")
        self.assertEqual(added, "paths: {}\nhuman:\n  joint_impedance_scale: 2.5\n  enabled: true\n"
                                "\nstraps:\n  attach_s: 0.45\n")
        with self.assertRaisesRegex(tuning.TuningError, "x.yaml: human: expected a section"):
            tuning.with_joint_impedance("paths: {}\n", 2.0, "x.yaml")


class TuningSearchTest(unittest.TestCase):
    def test_bracket_holds_the_boundary_within_the_resolution(self):
        s = tuning.load_settings(SETTINGS)
        for boundary in (0.07, 0.37, 1.37, 5.0):
            lo, hi, tried = tuning.bisect(s, lambda k, b=boundary: k < b)
            self.assertLess(lo, boundary)
            self.assertGreaterEqual(hi, boundary)
            self.assertLessEqual(hi - lo, s.resolution * hi + 1e-12)
            kc = tuning.critical(lo, hi)
            self.assertLess(abs(kc - boundary) / boundary, s.resolution)
            self.assertLess(len(tried), 20)

    def test_stable_everywhere_reports_no_boundary(self):
        s = tuning.load_settings(SETTINGS)
        lo, hi, _ = tuning.bisect(s, lambda k: True)
        self.assertIsNone(hi)
        self.assertLessEqual(lo, s.max_k)


class TuningOscillationTest(unittest.TestCase):
    def test_slow_motion_passes_and_an_oscillation_is_measured(self):
        # A 0.5 Hz, 10 N swing: the centred moving average of 17 samples (0.2125 s) has the gain
        # sin(pi f N T) / (N sin(pi f T)) = 0.9815 there, so the residual is 0.185 N in amplitude,
        # 0.130 N RMS. A 1 N, 10 Hz oscillation on top: the window holds 2.1 of its periods,
        # gain sin(pi 10 0.2125) / (17 sin(pi 10 0.0125)) = 0.0589: residual RMS
        # 0.941 / sqrt(2) = 0.665 N, with the slow part's 0.130 N in quadrature 0.678 N.
        # Tolerance 0.01 N: the 8 samples lost at each end of the 4.9 s window.
        s = tuning.load_settings(SETTINGS)
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "truth.csv"
            write_truth(p, lambda c, i: 20 + 10 * math.sin(2 * math.pi * 0.5 * i * PERIOD))
            slow = tuning.oscillation(p, 4.9, PERIOD, s.smoothing_s)
            write_truth(p, lambda c, i: 20 + 10 * math.sin(2 * math.pi * 0.5 * i * PERIOD) +
                        (math.sin(2 * math.pi * 10 * i * PERIOD) if c == "FA" else 0.0))
            fast = tuning.oscillation(p, 4.9, PERIOD, s.smoothing_s)
        for c in tuning.CUFFS:
            self.assertAlmostEqual(slow[c], 0.130, delta=0.01)
        self.assertAlmostEqual(fast["FA"], 0.678, delta=0.01)
        self.assertAlmostEqual(fast["UA"], slow["UA"], places=12)
        self.assertAlmostEqual(slow["max_n"], 30.0, delta=0.01)
        # The load: the RMS of 20 + 10 sin(w t), w = pi, over T = 4.9 s, as an integral:
        # 400 + 400 (1 - cos wT) / (wT) + 50 (1 - sin 2wT / (2wT)) = 501.65 N^2, 22.398 N.
        # Tolerance 0.05 N: the 393 samples against the integral (one end sample of up to
        # 30^2 N^2 in 393 moves the mean square by about 1 N^2, the RMS by 0.02 N).
        w, T = math.pi, 4.9
        mean_sq = (400 + 400 * (1 - math.cos(w * T)) / (w * T) +
                   50 * (1 - math.sin(2 * w * T) / (2 * w * T)))
        for c in tuning.CUFFS:
            self.assertAlmostEqual(slow[f"load_{c}"], math.sqrt(mean_sq), delta=0.05)

    def test_verdicts(self):
        s = tuning.load_settings(SETTINGS)
        base = {"UA": 0.2, "FA": 0.5, "HA": 0.1}
        calm = {"UA": 0.3, "FA": 1.4, "HA": 0.2, "max_n": 10}
        self.assertTrue(tuning.judge(s, True, "", calm, base).stable)
        shaky = dict(calm, FA=1.6)  # above 3 x 0.5 N
        v = tuning.judge(s, True, "", shaky, base)
        self.assertFalse(v.stable)
        self.assertIn("FA strap force oscillates", v.why)
        floor = dict(calm, HA=0.9)  # 9 x its baseline but under the 1 N floor
        self.assertTrue(tuning.judge(s, True, "", floor, base).stable)
        tripped = tuning.judge(s, True, "velocity limit (joint 6)", calm, base)
        self.assertFalse(tripped.stable)
        self.assertIn("velocity limit", tripped.why)
        with self.assertRaises(RuntimeError):  # a run that could not be made is no verdict
            tuning.judge(s, False, "exo-controller exited 4", {}, base)


class TuningPerformanceTest(unittest.TestCase):
    """The performance term: the strap load against the run without feedback, and the choice."""

    @staticmethod
    def result(ua, fa, ha):
        return {"load_UA": ua, "load_FA": fa, "load_HA": ha}

    def test_load_cost_weighs_each_task_alike(self):
        base = [self.result(10, 10, 5), self.result(2, 1, 1)]
        # task 1: 25 -> 12.5 (0.5); task 2: 4 -> 4 (1.0): mean 0.75, whatever the tasks' sizes
        got = tuning.load_cost([self.result(5, 5, 2.5), self.result(1, 2, 1)], base)
        self.assertAlmostEqual(got, 0.75, places=12)
        self.assertAlmostEqual(tuning.load_cost(base, base), 1.0, places=12)
        with self.assertRaises(ValueError):
            tuning.load_cost([self.result(1, 1, 1)], base)

    def test_a_candidate_is_one_fraction_of_every_groups_bound_as_written(self):
        bound = {"shoulder": 0.625, "elbow": 1.15, "wrist": 0.001}
        self.assertEqual(tuning.fraction_of(bound, 0.25),
                         {"shoulder": 0.156, "elbow": 0.287, "wrist": 0.00025})
        self.assertEqual(tuning.fraction_of(bound, 1.0), bound)

    def test_the_smallest_gain_within_the_tolerance_of_the_lowest_load_wins(self):
        s = tuning.load_settings(SETTINGS)
        s.selection_tolerance = 0.02
        self.assertEqual(tuning.select(s, {0.1: 0.80, 0.2: 0.60, 0.3: 0.55, 0.4: 0.70}), 0.3)
        # 0.2 is 1.8 % above the lowest: within 2 %, and the lower gain keeps more margin
        self.assertEqual(tuning.select(s, {0.1: 0.80, 0.2: 0.56, 0.3: 0.55, 0.4: 0.70}), 0.2)
        # an unstable candidate never wins, however low its (meaningless) cost would be
        self.assertEqual(tuning.select(s, {0.1: 0.80, 0.2: 0.70, 0.3: math.inf}), 0.2)
        self.assertIsNone(tuning.select(s, {0.1: math.inf, 0.2: math.inf}))

    def test_candidates_must_ascend_within_the_bound(self):
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "t.yaml"
            for bad in ("[0.5, 0.25]", "[0.5, 1.5]", "[]", "[0, 0.5]", "[true]"):
                p.write_text(SETTINGS.read_text().replace("candidates: [0.25, 0.5, 0.75, 1.0]",
                                                          f"candidates: {bad}"))
                with self.assertRaisesRegex(tuning.TuningError, r"t\.yaml: candidates: expected"):
                    tuning.load_settings(p)


class TuningRecordTest(unittest.TestCase):
    """config/tuned_gains.json, the run whose choices config/controller_law.yaml holds: the two
    agree (a gain edited by hand fails here, without a bench run), and a record that does not
    fit is refused naming the file."""
    RECORD = ROOT / "config/tuned_gains.json"

    def test_the_committed_gains_are_the_recorded_choice(self):
        s = tuning.load_settings(SETTINGS)
        rows = tuning.recorded(s, list(s.methods), self.RECORD, LAW.read_text(), str(LAW))
        self.assertEqual(set(rows), set(s.methods))
        for m, r in rows.items():
            self.assertIn(r["fraction"], s.candidates)
            for g, x in r["groups"].items():
                # the choice is the recorded fraction of the group's bound, below it
                self.assertEqual(r["tuned_k"][g], tuning.rounded(r["fraction"] * x["k_max"]))
                self.assertLessEqual(r["tuned_k"][g], x["k_max"])

    def test_a_gain_edited_by_hand_is_refused(self):
        s = tuning.load_settings(SETTINGS)
        law = LAW.read_text()
        edited = tuning.set_law_lists(law, tuning.law_values(
            s, "ff", {g: 0.3 for g in s.groups}), "law.yaml")
        with self.assertRaisesRegex(tuning.TuningError, r"law\.yaml: ff: its shoulder gains are "
                                    r"0\.3 x the reference, but .*tuned_gains\.json chose"):
            tuning.recorded(s, ["ff"], self.RECORD, edited, "law.yaml")
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "r.json"
            bad = self.RECORD.read_text().replace('"fraction": 0.25', '"fraction": 0.3')
            p.write_text(bad)
            with self.assertRaisesRegex(tuning.TuningError,
                                        r"r\.json: ff: expected the candidates, the chosen "
                                        r"fraction among them"):
                tuning.recorded(s, ["ff"], p, law, "law.yaml")
            p.write_text('[{"method": "ff", "groups": {}}]')
            with self.assertRaisesRegex(tuning.TuningError,
                                        r"r\.json: ff\.groups\.shoulder\.critical_k"):
                tuning.recorded(s, ["ff"], p)


if __name__ == "__main__":
    unittest.main(verbosity=2)
