"""The exoskeleton fitted to each subject (docs/models.md "Per-subject fit"): the experimenter
adjusts the exoskeleton's telescopic segments to each volunteer before donning, and the bench
configures both exo-sim (the simulated exoskeleton) and exo-controller (its model, as a real
bench would after measuring the set lengths) with that fit.

For subject N, OUT/fit/subjectN/ gets exoskeleton.yaml (written by exo-fit-exoskeleton from
config/exoskeleton.yaml and config/subjects.yaml) and copies of config/sim.yaml and
config/controller.yaml whose path keys name absolute paths, the exoskeleton key the fit; every
other line is the original's."""

import re
import subprocess
from pathlib import Path

# The path keys of each file (relative to the file's folder): exo-sim's under `paths:`,
# exo-controller's at the top level (docs/simulator.md, docs/controller.md).
SIM_PATHS = ("bus_map", "exoskeleton", "subjects", "scenarios")
CTL_PATHS = ("bus_map", "exoskeleton", "law_config")
DEFAULTS = {"bus_map": "can/bus_map.yaml", "exoskeleton": "exoskeleton.yaml",
            "subjects": "subjects.yaml", "scenarios": "scenarios",
            "law_config": "controller_law.yaml"}


def rewrite(text, src_dir, keys, indent, fit_path, section=None):
    """`text` with each `keys` line's value made absolute (against src_dir) and the exoskeleton
    key set to fit_path; keys the file leaves out are added with their defaults' absolute paths.
    Only the lines of those keys change (comments after a value are kept)."""
    lines = text.splitlines(keepends=True)
    seen = set()
    in_section = section is None
    pattern = re.compile(r"^(" + indent + r")(" + "|".join(keys) + r"):(\s*)([^#\s]+)(.*)$",
                         re.DOTALL)
    for i, line in enumerate(lines):
        if section is not None:
            if re.match(r"^\S", line) and not line.startswith("#"):
                in_section = line.startswith(section + ":")
            if not in_section:
                continue
        m = pattern.match(line)
        if not m:
            continue
        key = m.group(2)
        value = fit_path if key == "exoskeleton" else (src_dir / m.group(4)).resolve()
        lines[i] = f"{m.group(1)}{key}:{m.group(3)}{value}{m.group(5)}"
        seen.add(key)
    missing = [k for k in keys if k not in seen]
    if missing:
        add = "".join(f"{indent}{k}: {fit_path if k == 'exoskeleton' else (src_dir / DEFAULTS[k]).resolve()}\n"
                      for k in missing)
        if section is None:
            lines.append("\n" + add)
        elif any(line.startswith(section + ":") for line in lines):
            at = next(i for i, line in enumerate(lines) if line.startswith(section + ":")) + 1
            lines.insert(at, add)
        else:
            lines.append(f"\n{section}:\n{add}")
    return "".join(lines)


def prepare(root, out_root, subject, fit_tool, sim_config, ctl_config):
    """Writes OUT/fit/subjectN/{exoskeleton,sim,controller}.yaml; returns (sim, controller)
    configuration paths. Raises ValueError with the tool's message when the fit fails."""
    d = (Path(out_root) / "fit" / f"subject{subject}").resolve()
    d.mkdir(parents=True, exist_ok=True)
    exo = d / "exoskeleton.yaml"
    p = subprocess.run([str(fit_tool), "--subject", str(subject),
                        "--subjects", str(root / "config/subjects.yaml"),
                        "--exoskeleton", str(root / "config/exoskeleton.yaml"),
                        "--output", str(exo)], capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise ValueError(f"exo-fit-exoskeleton --subject {subject}: {p.stderr.strip()}")
    sim = d / "sim.yaml"
    sim.write_text(rewrite(Path(sim_config).read_text(), Path(sim_config).parent, SIM_PATHS,
                           "  ", exo, section="paths"))
    ctl = d / "controller.yaml"
    ctl.write_text(rewrite(Path(ctl_config).read_text(), Path(ctl_config).parent, CTL_PATHS, "",
                           exo))
    return sim, ctl
