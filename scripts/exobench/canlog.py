"""A run's candump log, decoded as the paper's instruments saw it: the F/T sensors' readings
through config/can/exohil.dbc (python3-canmatrix, an independent DBC reader: no exohil code), the
drives' TPDOs likewise. Time is SYNC frames: SYNC k is the k-th 0x080 frame of the log.

Only what exo-bench needs: per SYNC, each sensor's reading (the RFT response pair answering it:
RFT_RESP1 with RFT_Answer 0x0B, then RFT_RESP2; docs/protocol.md section 9) and each drive's
statusword, position [rad at the joint] and velocity [rad/s]."""

import logging
import math
import re

# canmatrix logs a warning per optional format it lacks (ldf, xls, xlsx) when imported: noise.
logging.getLogger("canmatrix").setLevel(logging.ERROR)
import canmatrix.formats  # noqa: E402

SENSORS = ("UA", "FA", "HA")
JOINTS = ("SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3")
AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
_LINE = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)#([0-9A-Fa-f]*)\s*$")


class BusLog:
    """The decoded log. `readings[s]` maps SYNC k -> [fx, fy, fz, tx, ty, tz] (N, N m) of sensor
    s; `statusword[j]`, `position[j]` [rad], `velocity[j]` [rad/s] map SYNC k -> value of joint
    j's TPDO answering SYNC k; `syncs` is the number of SYNCs; `stamps[k]` SYNC k's time [s]."""

    def __init__(self):
        self.syncs = 0
        self.stamps = {}
        self.readings = {s: {} for s in SENSORS}
        self.statusword = {j: {} for j in JOINTS}
        self.position = {j: {} for j in JOINTS}
        self.velocity = {j: {} for j in JOINTS}
        self.dropped = 0  # sensor frames that did not pair (orphans, malformed)


def load_dbc(path):
    """The DBC's frames by CAN id."""
    db = canmatrix.formats.loadp_flat(str(path))
    return {f.arbitration_id.id: f for f in db.frames}


def _phys(frame, data):
    return {name: float(v.phys_value) for name, v in frame.decode(data).items()}


def read(log_path, dbc_path, counts_per_rad):
    """Decodes `log_path` (candump -l text). `counts_per_rad[j]` converts joint j's 0x6064 /
    0x606C counts to rad at the joint (the bus map's counts per revolution and gear ratio)."""
    frames = load_dbc(dbc_path)
    by_name = {f.name: (fid, f) for fid, f in frames.items()}
    resp1 = {by_name[f"RFT_RESP1_{s}"][0]: s for s in SENSORS}
    resp2 = {by_name[f"RFT_RESP2_{s}"][0]: s for s in SENSORS}
    tpdo1 = {by_name[f"TPDO1_{j}"][0]: j for j in JOINTS}
    tpdo2 = {by_name[f"TPDO2_{j}"][0]: j for j in JOINTS}
    out = BusLog()
    pending = {}
    with open(log_path) as f:
        for line in f:
            m = _LINE.match(line)
            if not m:
                continue
            cid = int(m.group(3), 16)
            data = bytes.fromhex(m.group(4))
            if cid == 0x080:
                out.syncs += 1
                out.stamps[out.syncs] = float(m.group(1))
                continue
            k = out.syncs
            if cid in resp1 and len(data) == 8:
                v = _phys(frames[cid], data)
                if int(v.get("RFT_Answer", -1)) != 0x0B:
                    continue  # an identity answer (0x02), not a reading
                if resp1[cid] in pending:
                    out.dropped += 1
                pending[resp1[cid]] = (k, v)
            elif cid in resp2 and len(data) == 8:
                s = resp2[cid]
                first = pending.pop(s, None)
                if first is None:
                    out.dropped += 1
                    continue
                a, b = first[1], _phys(frames[cid], data)
                out.readings[s][first[0]] = [a["Fx"], a["Fy"], a["Fz"], a["Tx_hi"] + b["Tx_lo"],
                                             b["Ty"], b["Tz"]]
            elif cid in tpdo1 and len(data) == frames[cid].size:
                j = tpdo1[cid]
                v = _phys(frames[cid], data)
                out.statusword[j][k] = int(v["Statusword"])
                out.position[j][k] = v["PositionActual"] / counts_per_rad[j]
            elif cid in tpdo2 and len(data) == frames[cid].size:
                j = tpdo2[cid]
                out.velocity[j][k] = _phys(frames[cid], data)["VelocityActual"] / counts_per_rad[j]
    return out


def first_run_sync(log):
    """The controller's first run cycle: the SYNC after the first one whose TPDO1 answers show
    every drive in Operation enabled (the bring-up's walk is over; docs/controller.md
    Activate()). None when the drives never all got there."""
    for k in range(1, log.syncs + 1):
        if all((log.statusword[j].get(k, 0) & 0x6F) == 0x27 for j in JOINTS):
            return k + 1
    return None


def counts_per_rad_from_bus_map(bus_map):
    """Joint name -> encoder counts per rad at the joint (counts_per_rev x gear / 2 pi)."""
    return {d["joint"]: d["counts_per_rev"] * d["gear_ratio"] / (2 * math.pi)
            for d in bus_map["drives"]}
