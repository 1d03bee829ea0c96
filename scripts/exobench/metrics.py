"""The paper's measures, computed from the decoded bus log (canlog.BusLog).

Tare, as exo-controller tares (docs/safety.md 2.1): the bias of each sensor is the mean of its
first `tare_samples` readings from the controller's first run cycle on (config/controller.yaml
signals.tare_samples); every later reading minus it. (A tare the controller refused and
restarted, which it logs, is not reproduced: the bench takes the first window.)

Components (the seed paper's classification, controller/include/exo/controller/law/
force_classifier.hpp): major = UA Fy Fz, FA Fy Fz, HA Fy Fz Tx; the paper's flexibility table
names them F^s_y, F^s_z, F^e_y, F^e_z, F^w_y, F^w_z, T^w_x. Assistant = Ty Tz of every cuff.

MAV / MAD (the paper's table "Average absolute values (MAV) and absolute value standard
deviations (MAD)"): over the samples x_i of the task window, MAV = mean |x_i| and MAD = the
standard deviation of |x_i| (population, 1/n): the paper's words read literally ("absolute value
standard deviation"), not the mean absolute deviation the acronym suggests elsewhere; written
down in docs/experiments.md."""

import math

from . import canlog

# (column name in the paper's table, sensor, axis index into [fx fy fz tx ty tz])
MAJOR = (("F^s_y", "UA", 1), ("F^s_z", "UA", 2), ("F^e_y", "FA", 1), ("F^e_z", "FA", 2),
         ("F^w_y", "HA", 1), ("F^w_z", "HA", 2), ("T^w_x", "HA", 3))


def tared(log, tare_samples, start_sync):
    """Per sensor: SYNC k -> tared reading, for k >= the end of the tare window, and the bias.
    The window is the sensor's first `tare_samples` readings at SYNCs >= start_sync."""
    out, bias = {}, {}
    for s in canlog.SENSORS:
        ks = sorted(k for k in log.readings[s] if k >= start_sync)
        if len(ks) < tare_samples:
            raise ValueError(f"sensor {s}: {len(ks)} readings from SYNC {start_sync} on, fewer "
                             f"than the tare's {tare_samples}")
        window = ks[:tare_samples]
        b = [sum(log.readings[s][k][a] for k in window) / tare_samples for a in range(6)]
        bias[s] = b
        out[s] = {k: [log.readings[s][k][a] - b[a] for a in range(6)] for k in ks[tare_samples:]}
    return out, bias


def mav_mad(values):
    """(MAV, MAD) of a sequence: mean of |x| and the population standard deviation of |x|."""
    a = [abs(v) for v in values]
    if not a:
        raise ValueError("no samples")
    mean = sum(a) / len(a)
    return mean, math.sqrt(sum((x - mean) ** 2 for x in a) / len(a))


def major_series(tared_readings, first_sync, last_sync):
    """{column: [(sync, value)]} of the major components over SYNCs [first, last] (inclusive),
    where the sensor has a reading."""
    out = {}
    for name, s, axis in MAJOR:
        r = tared_readings[s]
        out[name] = [(k, r[k][axis]) for k in sorted(r) if first_sync <= k <= last_sync]
    return out


def flexibility_table(series):
    """{column: (MAV, MAD)} of major_series()."""
    return {name: mav_mad([v for _, v in pts]) for name, pts in series.items()}


# Accuracy (the seed paper, "Accuracy"): radial lines from the reference's centre; on each, the
# distance between its crossing with the drawn trace and its crossing with the reference.

def ray_crossings(centre, angle, polyline):
    """Distances r > 0 from `centre` along the ray at `angle` [rad] (plane coordinates u, v)
    where the polyline [(u, v), ...] crosses it, in the polyline's order."""
    cu, cv = centre
    du, dv = math.cos(angle), math.sin(angle)
    out = []
    for (u0, v0), (u1, v1) in zip(polyline, polyline[1:]):
        # centre + r d = p0 + s (p1 - p0), 0 <= s <= 1, r > 0
        eu, ev = u1 - u0, v1 - v0
        det = du * (-ev) - dv * (-eu)
        if abs(det) < 1e-15:
            continue
        wu, wv = u0 - cu, v0 - cv
        r = (wu * (-ev) - wv * (-eu)) / det
        s = (du * wv - dv * wu) / det
        if r > 0 and -1e-12 <= s <= 1.0 + 1e-12:  # a vertex on the ray: both segments
            out.append(r)
    return out


def radial_errors(reference, drawn, centre, lines=360):
    """[(position, error)] over `lines` radial lines from `centre`, counter-clockwise from the
    reference's start: position in [0, 1) is the line's angle from the start over 2 pi (the
    paper's "position", counter-clockwise from the starting point), error [same unit as the
    coordinates] the distance between the drawn trace's crossing nearest the reference's and the
    reference's (the reference crossing nearest the centre where it has several). Lines that one
    of the traces does not cross (a partial trace) are left out."""
    a0 = math.atan2(reference[0][1] - centre[1], reference[0][0] - centre[0])
    out = []
    for i in range(lines):
        a = a0 + 2 * math.pi * i / lines
        ref = ray_crossings(centre, a, reference)
        got = ray_crossings(centre, a, drawn)
        if not ref or not got:
            continue
        r_ref = min(ref)
        r = min(got, key=lambda x: abs(x - r_ref))
        out.append((i / lines, abs(r - r_ref)))
    return out


def mean_std(values):
    """(mean, population standard deviation)."""
    if not values:
        raise ValueError("no samples")
    m = sum(values) / len(values)
    return m, math.sqrt(sum((x - m) ** 2 for x in values) / len(values))


def max_abs(values):
    if not values:
        raise ValueError("no samples")
    return max(abs(v) for v in values)
