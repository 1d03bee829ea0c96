"""What the bench's scripts (exo-bench, tune-gains) share around their runs: building the
binaries, the checks before the first run, and their re-start inside scripts/vcan-run."""

import os
import subprocess
import sys
from pathlib import Path


def build(root, build_dir, targets=("exo_sim_bin", "exo_controller_bin", "exo-kinematics")):
    """scripts/setup, then the regular build's configure and the `targets` (ccache if present)."""
    root = Path(root)
    subprocess.run([str(root / "scripts/setup")], check=True, stdout=subprocess.DEVNULL)
    launcher = ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"] if subprocess.run(
        ["sh", "-c", "command -v ccache"], capture_output=True).returncode == 0 else []
    subprocess.run(["cmake", "-S", str(root), "-B", str(build_dir), "-G", "Ninja",
                    "-DCMAKE_BUILD_TYPE=RelWithDebInfo", *launcher], check=True,
                   stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", str(build_dir), f"-j{os.cpu_count()}", "--target",
                    *targets], check=True)


def inside_vcan(root, script, argv, jobs):
    """Runs `script argv --inside` inside scripts/vcan-run with an interface per job (User-Mode
    Linux where the kernel has no vcan); its exit status."""
    cmd = [str(Path(root) / "scripts/vcan-run"), "--count", str(jobs), "--timeout", "36000",
           "--", sys.executable, str(Path(script).resolve()), *argv, "--inside"]
    return subprocess.run(cmd, check=False).returncode


def preflight(prog, commands):
    """Runs each command (a binary's --check) before the first run (docs/architecture.md "Bad
    input"); None when all pass, else the one line that says what is wrong."""
    for cmd in commands:
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        except OSError as e:
            return f"{prog}: {cmd[0]}: cannot be run ({e})"
        if r.returncode != 0:
            why = (r.stderr or r.stdout).strip().splitlines()
            return f"{prog}: {' '.join(cmd)}: {why[-1] if why else r.returncode}"
    return None
