"""Puts the controller's signal log on the ground truth's clock.

The signal log counts cycles from the controller's activation (cycle 1 = the first cycle after
the bring-up, docs/controller.md), the ground truth counts SYNCs from the first one of the
bring-up. On SYNC k every drive samples its joint and sends it (truth row `sync` = k), and the
controller's cycle reads it, so signal cycle c saw truth row k = c + d for one offset d >= 0.
d is found from the data: the offset that makes the controller's joint positions `q_J` (encoder
counts, exactly the drives' quantised truth) closest to the truth's `exo_q_J`, in RMS over every
joint and every overlapping row. The residual is reported (a wrong match would be degrees off;
the right one is within an encoder count plus the physics between sample and read: nothing).
"""

import numpy as np

from run_table import RunFileError


MATCH_ROWS = 400        # signal rows compared per candidate offset (the first ones)
MAX_OFFSET = 20000      # SYNCs of the bring-up searched (80 Hz: 250 s; a bring-up takes ~1 s)


def align_signals(truth, signals, joints):
    """Returns (offset d, RMS residual [rad], truth row index per signal row or -1)."""
    sync = truth.column("sync").astype(np.int64)
    closed = truth.column("cycles_since_sync") == 0
    last_sync = int(sync[closed].max()) if closed.any() else 0
    row_of_sync = np.full(last_sync + 2, -1, dtype=np.int64)
    row_of_sync[sync[closed]] = np.nonzero(closed)[0]
    truth_q = np.stack([truth.column(f"exo_q_{j}") for j in joints], axis=1)
    ctl_q = np.stack([signals.column(f"q_{j}") for j in joints], axis=1)
    cycles = signals.column("cycle").astype(np.int64)
    head = cycles[:MATCH_ROWS]
    best = None
    for d in range(0, min(last_sync, MAX_OFFSET)):
        k = head + d
        k = k[k <= last_sync]
        if len(k) < min(10, len(head)):
            break
        rows = row_of_sync[k]
        ok = rows >= 0
        err = ctl_q[:len(k)][ok] - truth_q[rows[ok]]
        rms = float(np.sqrt(np.nanmean(err * err)))
        if best is None or rms < best[1]:
            best = (d, rms)
    if best is None:
        raise RunFileError(f"{signals.path}: no overlap with {truth.path}: the signal log's cycles "
                           "match no SYNC of the ground truth (not the same run?)")
    d, rms = best
    k = cycles + d
    rows = np.where(k <= last_sync, row_of_sync[np.minimum(k, last_sync + 1)], -1)
    return d, rms, rows
