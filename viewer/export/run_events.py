"""The marks on exo-view's timeline: exo-sim's faults and the supervisor's events.

- Faults: exo-sim writes one line per scheduled fault to its stderr at start (sim.err in a
  closed-loop run dir): `exo-sim: fault SPEC: SYNC K of BUS[ until SYNC E]`. SYNC K is the
  ground-truth row with `sync` = K (simulated time (K-1) T, docs/simulator.md "Fault injection").
  The master's loss (`exo-sim: no SYNC for N cycle periods after SYNC K`, at the end of every
  closed loop when exo-controller exits) is marked at the truth row of SYNC K.
- Supervisor: every change of the signal log's `state` column (with its latched `cause`) and
  every change of `signals` (0 taring, 1 ready, 2 tare refused), at the truth time of that row.
"""

import re

FAULT_LINE = re.compile(r"^exo-sim: fault (\S+): SYNC (\d+) of (\S+)(?: until SYNC (\d+))?$")
# exo-sim's master-loss notice (docs/simulator.md "Master loss"): no SYNC for N periods after K.
MASTER_LOSS_LINE = re.compile(r"^exo-sim: no SYNC for (\d+) cycle periods after SYNC (\d+)")
SIGNALS_NAMES = {0: "taring", 1: "signals ready", 2: "tare refused"}


def sync_time(truth_sync, truth_t, sync):
    """Simulated time [s] of the truth row closed by SYNC `sync`, or None outside the run."""
    for i, k in enumerate(truth_sync):
        if k == sync:
            return float(truth_t[i])
    return None


def fault_events(sim_err_path, truth_sync, truth_t):
    events = []
    try:
        lines = sim_err_path.read_text().splitlines()
    except OSError:
        return events  # a run dir without exo-sim's stderr: no fault marks
    for line in lines:
        loss = MASTER_LOSS_LINE.match(line.strip())
        if loss:
            t = sync_time(truth_sync, truth_t, int(loss.group(2)))
            if t is not None:
                events.append({"t_s": t, "kind": "master",
                               "text": f"no SYNC for {loss.group(1)} periods after SYNC "
                                       f"{loss.group(2)}: master lost, physics on exo-sim's clock"})
            continue
        m = FAULT_LINE.match(line.strip())
        if not m:
            continue
        spec, first, bus, end = m.group(1), int(m.group(2)), m.group(3), m.group(4)
        t = sync_time(truth_sync, truth_t, first)
        if t is None:
            continue
        event = {"t_s": t, "kind": "fault", "text": f"fault {spec} ({bus}, SYNC {first})"}
        if end is not None:
            t_end = sync_time(truth_sync, truth_t, int(end))
            if t_end is not None:
                event["end_s"] = t_end
        events.append(event)
    return events


def supervisor_events(states, causes, signals, times):
    """Changes of state / signals readiness along the signal log's rows at `times` [s]."""
    events, last_state, last_signals = [], None, None
    for i, t in enumerate(times):
        if t != t:  # NaN: a signal row outside the truth (not shown)
            continue
        state = states[i]
        if state != last_state:
            cause = causes[i] if causes is not None else ""
            text = f"supervisor {state}" + (f" ({cause})" if cause and cause != "none" else "")
            events.append({"t_s": float(t), "kind": "supervisor", "text": text})
            last_state = state
        s = signals[i]
        if s == s and s != last_signals:
            events.append({"t_s": float(t), "kind": "signals",
                           "text": SIGNALS_NAMES.get(int(s), f"signals {int(s)}")})
            last_signals = s
    return events
