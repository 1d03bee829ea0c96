"""One closed loop of exo-bench: the real exo-sim and exo-controller in lock-step on one vcan
interface, their files in the run's folder (bus.log: exo-sim's candump -l of the bus, truth.csv:
its ground truth, signals.csv: the controller's log, *.err / *.out)."""

import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Binaries:
    sim: Path
    controller: Path
    config: Path   # exo-controller's configuration
    sim_config: Path


def run(spec, binaries, iface, timeout_s=600):
    """Runs `spec` (bench.RunSpec) on `iface`; returns (ok, why). The folder gets the run's
    files. exo-sim gets the trial's seed twice: --seed (sensor noise) and --trial-seed (the
    trial's donning and the person's motor noise, docs/simulator.md). The spec's sim_config and
    ctl_config (the subject's fit, fit.py) replace the binaries' configurations when set."""
    d = spec.folder
    d.mkdir(parents=True, exist_ok=True)
    if spec.exoskeleton is not None:  # the run's record of the exoskeleton it ran with
        shutil.copyfile(spec.exoskeleton, d / "exoskeleton.yaml")
    sim_err = open(d / "sim.err", "w")
    sim = subprocess.Popen(
        [str(binaries.sim), "--config", str(spec.sim_config or binaries.sim_config),
         "--scenario", spec.scenario,
         "--subject", str(spec.subject), "--seed", str(spec.seed), "--trial-seed", str(spec.seed),
         "--can", iface,
         "--log-bus", str(d / "bus.log"), "--log-truth", str(d / "truth.csv"), *spec.extra_sim],
        stdout=subprocess.DEVNULL, stderr=sim_err)
    try:
        # exo-sim builds its scene first (seconds under User-Mode Linux): its scenario line says
        # the devices are on the bus.
        t0 = time.monotonic()
        while time.monotonic() - t0 < 120:
            if sim.poll() is not None:
                return False, f"exo-sim exited {sim.returncode} before it was ready ({d}/sim.err)"
            if "exo-sim: scenario" in (d / "sim.err").read_text(errors="replace"):
                break
            time.sleep(0.1)
        else:
            return False, "exo-sim not ready within 120 s"
        with open(d / "controller.out", "w") as out, open(d / "controller.err", "w") as err:
            ctl = subprocess.run(
                [str(binaries.controller), "--config", str(spec.ctl_config or binaries.config),
                 "--can", iface,
                 "--method", spec.label.get("controller_method", spec.method), "--lock-step",
                 "--cycles", str(spec.cycles), *spec.extra_ctl,
                 "--heartbeat-timeout-ms", "5000", "--frame-timeout-ms", "2000",
                 "--sdo-timeout-ms", "3000", "--log", str(d / "signals.csv")],
                stdout=out, stderr=err, timeout=timeout_s, check=False)
        # 0: a clean run; 3: the supervisor tripped (its log says why): both are data.
        if ctl.returncode not in (0, 3):
            return False, f"exo-controller exited {ctl.returncode} ({d}/controller.err)"
        return True, "" if ctl.returncode == 0 else "the supervisor tripped (controller.err)"
    except subprocess.TimeoutExpired:
        return False, f"exo-controller did not finish within {timeout_s} s"
    finally:
        if sim.poll() is None:
            sim.send_signal(signal.SIGINT)
            try:
                sim.wait(30)
            except subprocess.TimeoutExpired:
                sim.kill()
                sim.wait()
        sim_err.close()


def interfaces(count):
    """vcan0 .. vcan{count-1}, as scripts/vcan-run --count makes them."""
    return [f"vcan{i}" for i in range(count)]


def have_interface(name):
    return os.path.exists(f"/sys/class/net/{name}")
