"""exo-bench's measures on a hand-made bus log with known sensor signals, against values worked
out by hand: the DBC decoding (canmatrix), the tare, the major components, MAV / MAD.

The log: SYNC 1..40, every drive's TPDO1 in Operation enabled (0x0637) from SYNC 1, so the
controller's first run cycle is SYNC 2. Each sensor answers every SYNC. UA's Fy reads 2.00 N at
SYNC 1..17 (the tare: the 16 readings of SYNC 2..17, bias 2.00 N), then 2 + [1, -3, 2, -2]
repeated; HA's Tx reads 0.25 N m during the tare, then 0.25 + [-0.35, 0.10] repeated (Tx is
split over the two frames: the encoding checks Tx_hi + Tx_lo). Everything else reads 0."""

import math
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from exobench import canlog, flexibility, metrics  # noqa: E402

DBC = ROOT / "config/can/exohil.dbc"
IDS = {"UA": (0xF1, 0xF2), "FA": (0xE7, 0xE8), "HA": (0xED, 0xEE)}
COUNTS = {j: 16384 * 100 / (2 * math.pi) for j in canlog.JOINTS}
TARE = 16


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
        for n in range(1, 10):
            lines.append(t + f"{0x180 + n:03X}#" + "3706" + "00000000" + "0000")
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


class BenchMetricsTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.log = Path(self.dir.name) / "bus.log"
        make_log(self.log)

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

    def test_analyse_takes_the_window_after_the_tare_to_the_last_run_cycle(self):
        r = flexibility.analyse(self.dir.name, DBC, COUNTS, TARE, run_cycles=39)
        self.assertEqual(r["start_sync"], 2)
        self.assertEqual(r["first_sync"], 18)
        self.assertEqual(r["last_sync"], 40)
        self.assertEqual(len(r["series"]["F^s_y"]), 23)
        self.assertEqual(flexibility.check([dict(r, name="x")]), [])
        with self.assertRaises(ValueError):  # the log ends before the run's last cycle
            flexibility.analyse(self.dir.name, DBC, COUNTS, TARE, run_cycles=40)

    def test_too_few_readings_for_the_tare_is_an_error(self):
        log = canlog.read(self.log, DBC, COUNTS)
        with self.assertRaisesRegex(ValueError, "fewer than the tare's 50"):
            metrics.tared(log, 50, 2)


if __name__ == "__main__":
    unittest.main()
