"""exo-bench's measures on a hand-made bus log with known sensor signals, against values worked
out by hand: the DBC decoding (canmatrix), the tare, the major components, MAV / MAD, the task
window, the adaptability peak, the accuracy experiment's radial error and the speed experiment's
maxima (joint speeds from TPDO2, the hand's angular speed through exo-kinematics).

Usage: metrics_test.py [EXO_KINEMATICS]  (without it the speed test is skipped)

The log: SYNC 1..40, every drive's TPDO1 in Operation enabled (0x0637) from SYNC 1, so the
controller's first run cycle is SYNC 2. Each sensor answers every SYNC. UA's Fy reads 2.00 N at
SYNC 1..17 (the tare: the 16 readings of SYNC 2..17, bias 2.00 N), then 2 + [1, -3, 2, -2]
repeated; HA's Tx reads 0.25 N m during the tare, then 0.25 + [-0.35, 0.10] repeated (Tx is
split over the two frames: the encoding checks Tx_hi + Tx_lo). Everything else reads 0. EL2's
TPDO2 reads a velocity of 2 rad/s at SYNC 30, -1 rad/s elsewhere; the other joints' 0. The ground
truth's task time is 0 at SYNC 18 and grows by one cycle period per SYNC."""

import math
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from exobench import adaptability, bench, canlog, flexibility, metrics, speed  # noqa: E402

DBC = ROOT / "config/can/exohil.dbc"
IDS = {"UA": (0xF1, 0xF2), "FA": (0xE7, 0xE8), "HA": (0xED, 0xEE)}
COUNTS = {j: 16384 * 100 / (2 * math.pi) for j in canlog.JOINTS}
TARE = 16
PERIOD = 0.0125
KINEMATICS = None  # exo-kinematics, from the command line


def be16(v):
    return (int(round(v)) & 0xFFFF).to_bytes(2, "big")


def rft_frames(w):
    """The 16-byte RFT reading of wrench w = [fx fy fz tx ty tz] as (frame 1, frame 2) bytes."""
    b = bytes([0x0B]) + b"".join(be16(w[a] * 50) for a in range(3)) + \
        b"".join(be16(w[a] * 2000) for a in range(3, 6)) + bytes(3)
    return b[:8], b[8:]


def make_log(path, syncs=40):
    ua_fy = [1.0, -3.0, 2.0, -2.0]
    ha_tx = [-0.35, 0.10]
    lines = []
    for k in range(1, syncs + 1):
        t = f"({1000 + k * 0.0125:.6f}) vcan0 "
        lines.append(t + "080#")
        for n, j in enumerate(canlog.JOINTS, start=1):
            lines.append(t + f"{0x180 + n:03X}#" + "3706" + "00000000" + "0000")
            v = (2.0 if k == 30 else -1.0) if j == "EL2" else 0.0
            raw = int(round(v * COUNTS[j])).to_bytes(4, "little", signed=True)
            lines.append(t + f"{0x280 + n:03X}#" + raw.hex().upper())
        for s, (r1, r2) in IDS.items():
            w = [0.0] * 6
            if s == "UA":
                w[1] = 2.0 + (ua_fy[(k - 18) % 4] if k >= 18 else 0.0)
            if s == "HA":
                w[3] = 0.25 + (ha_tx[(k - 18) % 2] if k >= 18 else 0.0)
            f1, f2 = rft_frames(w)
            lines.append(t + f"{r1:03X}#" + f1.hex().upper())
            lines.append(t + f"{r2:03X}#" + f2.hex().upper())
    Path(path).write_text("\n".join(lines) + "\n")


def make_truth(path, syncs=40):
    rows = ["# exo-sim ground truth (hand-made)", "sync,cycles_since_sync,t_s,task_t_s"]
    rows += [f"{k},0,{k * PERIOD},{(k - 18) * PERIOD}" for k in range(1, syncs + 1)]
    Path(path).write_text("\n".join(rows) + "\n")


def context():
    return bench.Context(root=ROOT, dbc=DBC, counts_per_rad=COUNTS, tare_samples=TARE,
                         period_s=PERIOD, task_start_s=17 * PERIOD, scenarios={},
                         kinematics=KINEMATICS)


def spec(folder, window_s, **label):
    return bench.RunSpec("test", "x", 0, "ff", 1, 1, "elbow_flexion@1", window_s, seed=1,
                         folder=folder, label=label)


class BenchMetricsTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.log = Path(self.dir.name) / "bus.log"
        make_log(self.log)
        make_truth(Path(self.dir.name) / "truth.csv")

    def tearDown(self):
        self.dir.cleanup()

    def test_decodes_readings_through_the_dbc(self):
        log = canlog.read(self.log, DBC, COUNTS)
        self.assertEqual(log.syncs, 40)
        self.assertEqual(len(log.readings["UA"]), 40)
        self.assertAlmostEqual(log.readings["UA"][18][1], 3.0, places=9)  # 2 + 1
        self.assertAlmostEqual(log.readings["UA"][19][1], -1.0, places=9)  # 2 - 3
        # Tx across the frames: 0.25 - 0.35 = -0.10 N m (raw -200: Tx_hi -1, Tx_lo 56).
        self.assertAlmostEqual(log.readings["HA"][18][3], -0.10, places=9)
        self.assertEqual(canlog.first_run_sync(log), 2)
        self.assertEqual(log.dropped, 0)

    def test_tares_as_the_controller_and_computes_mav_mad_by_hand(self):
        log = canlog.read(self.log, DBC, COUNTS)
        readings, bias = metrics.tared(log, TARE, 2)
        self.assertAlmostEqual(bias["UA"][1], 2.0, places=9)
        self.assertAlmostEqual(bias["HA"][3], 0.25, places=9)
        series = metrics.major_series(readings, 18, 40)
        fy = [v for _, v in series["F^s_y"]]
        self.assertEqual(len(fy), 23)  # SYNC 18..40
        # |x| over SYNC 18..40: 1 3 2 2 repeated, 23 samples = 5 full periods + (1, 3, 2).
        a = [1, 3, 2, 2] * 5 + [1, 3, 2]
        mav = sum(a) / 23
        mad = math.sqrt(sum((x - mav) ** 2 for x in a) / 23)
        got = metrics.mav_mad(fy)
        self.assertAlmostEqual(got[0], mav, places=9)
        self.assertAlmostEqual(got[1], mad, places=9)
        # T^w_x: |-0.35|, |0.10| alternating, 12 and 11 of them.
        tx = metrics.mav_mad([v for _, v in series["T^w_x"]])
        mav_t = (12 * 0.35 + 11 * 0.10) / 23
        self.assertAlmostEqual(tx[0], mav_t, places=9)
        # The other components read zero.
        self.assertEqual(metrics.mav_mad([v for _, v in series["F^e_z"]]), (0.0, 0.0))

    def test_analyse_takes_the_task_window_of_the_ground_truth(self):
        # Task time 0 at SYNC 18; a 0.275 s window = 22 periods: SYNC 18..40.
        r = flexibility.analyse(spec(self.dir.name, 22 * PERIOD), context())
        self.assertEqual(r["start_sync"], 2)
        self.assertEqual(r["first_sync"], 18)
        self.assertEqual(r["last_sync"], 40)
        self.assertEqual(len(r["series"]["F^s_y"]), 23)
        self.assertEqual(flexibility.check([dict(r, name="x")]), [])
        with self.assertRaisesRegex(ValueError, "40 SYNCs in the log, the task window ends"):
            # the truth's rows go on past the log's end
            make_truth(Path(self.dir.name) / "truth.csv", syncs=45)
            flexibility.analyse(spec(self.dir.name, 25 * PERIOD), context())

    def test_adaptability_peak_is_the_largest_tared_magnitude(self):
        # elbow_flexion reads T^e_z (FA tz): zero here; a made-up motion reading HA Tx shows the
        # peak: |0.25 - 0.35 - 0.25| = 0.35 N m.
        adaptability.MOTIONS["test_motion"] = ([("T^w_x", "HA", 3)], "test")
        try:
            r = adaptability.analyse(spec(self.dir.name, 22 * PERIOD, motion="test_motion"),
                                     context())
        finally:
            del adaptability.MOTIONS["test_motion"]
        self.assertAlmostEqual(r["peak"]["T^w_x"], 0.35, places=9)
        self.assertEqual(r["samples"], 23)

    def test_radial_error_of_a_circle_against_a_larger_circle_is_the_radius_difference(self):
        c = (0.3, -0.15)
        ref = [(c[0] + 0.100 * math.cos(a), c[1] + 0.100 * math.sin(a))
               for a in (2 * math.pi * i / 2000 - math.pi / 2 for i in range(2001))]
        drawn = [(c[0] + 0.103 * math.cos(a), c[1] + 0.103 * math.sin(a))
                 for a in (2 * math.pi * i / 2000 - math.pi / 2 for i in range(2001))]
        errors = metrics.radial_errors(ref, drawn, c, lines=360)
        self.assertEqual(len(errors), 360)
        # Chords of 2000 segments lie within r (1 - cos(pi / 2000)) = 1.3e-7 m of the circle.
        for pos, e in errors:
            self.assertAlmostEqual(e, 0.003, delta=3e-7)
        self.assertAlmostEqual(errors[0][0], 0.0)
        self.assertAlmostEqual(errors[90][0], 0.25)

    def test_radial_error_of_a_square_against_a_larger_square_by_hand(self):
        # Reference: the square of side 0.2 m about c; drawn: side 0.21 m. On the line at angle
        # a from the start (the bottom-left corner, -135 deg), the crossings lie at h / cos(b),
        # b the angle to the nearest side's normal, h the half side: error 0.005 / cos(b).
        def square(h):
            pts = [(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)]
            return [(0.3 + u, -0.15 + v) for u, v in pts]
        errors = metrics.radial_errors(square(0.1), square(0.105), (0.3, -0.15), lines=360)
        self.assertEqual(len(errors), 360)
        by_hand = []
        for i in range(360):
            a = math.radians(-135 + i)
            b = (a + math.pi / 4) % (math.pi / 2) - math.pi / 4
            by_hand.append(0.005 / math.cos(b))
        for (_, e), h in zip(errors, by_hand):
            self.assertAlmostEqual(e, h, delta=1e-12)
        mean, std = metrics.mean_std([e for _, e in errors])
        self.assertAlmostEqual(mean, sum(by_hand) / 360, delta=1e-12)

    def test_radial_error_leaves_out_lines_a_partial_trace_does_not_cross(self):
        c = (0.0, 0.0)
        ref = [(0.1 * math.cos(a), 0.1 * math.sin(a))
               for a in (2 * math.pi * i / 360 for i in range(361))]
        half = [(0.11 * math.cos(a), 0.11 * math.sin(a))
                for a in (math.pi * i / 180 for i in range(181))]  # the upper half only
        errors = metrics.radial_errors(ref, half, c, lines=36)
        self.assertEqual(len(errors), 19)  # 0, 10, ..., 180 deg

    @unittest.skipIf(len(sys.argv) < 2, "needs exo-kinematics (argument 1)")
    def test_speed_maxima_from_the_drives_tpdos(self):
        r = speed.analyse(spec(self.dir.name, 22 * PERIOD), context())
        self.assertAlmostEqual(r["joints"]["EL2"], 2.0, places=6)  # |2| at SYNC 30 > |-1|
        self.assertEqual(r["joints"]["SC1"], 0.0)
        # One joint turning: the cuff's angular speed is that joint's, 2 rad/s at SYNC 30.
        self.assertAlmostEqual(r["angular"], 2.0, places=6)
        self.assertGreater(r["linear"], 0.0)
        self.assertEqual(speed.check([dict(r, name="x")]), [])

    def test_too_few_readings_for_the_tare_is_an_error(self):
        log = canlog.read(self.log, DBC, COUNTS)
        with self.assertRaisesRegex(ValueError, "fewer than the tare's 50"):
            metrics.tared(log, 50, 2)


if __name__ == "__main__":
    if len(sys.argv) > 1:
        KINEMATICS = Path(sys.argv[1])
    unittest.main(argv=sys.argv[:1])
