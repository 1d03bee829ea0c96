"""The two URDFs a run was simulated with, as exo-view draws them.

The ground truth's header names exo-sim's configuration (`# config FILE`) and the subject
(`# subject N`). The exoskeleton is the configuration's `paths.exoskeleton` file: its `urdf` with
the adjustable segments set to `segment_lengths` (the length of the named joint's origin
translation, direction kept), as exo-sim and exo-controller build it (docs/models.md). The arm is
the subject's generated URDF: `exo-make-arm --subject N --subjects FILE` (env EXO_MAKE_ARM, or
BUILD/model/exo-make-arm with BUILD = env EXO_BUILD_DIR, default build/), or the committed
urdf/human_arm_subject<N>.urdf when that tool is not built.
"""

import math
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import yaml

from run_table import RunFileError


def header_value(table, key):
    """The rest of the first `# KEY ...` comment line, or None."""
    for c in table.comments:
        if c == key or c.startswith(key + " "):
            return c[len(key):].strip()
    return None


def sim_config_path(truth, repo):
    value = header_value(truth, "config")
    if value is None:
        raise RunFileError(f"{truth.path}:1: expected a '# config FILE' header line (exo-sim's "
                           "configuration), found none")
    path = pathlib.Path(value)
    return path if path.is_absolute() else repo / path


def subject_id(truth):
    value = header_value(truth, "subject")
    if value is None or not value.isdigit():
        raise RunFileError(f"{truth.path}:1: expected a '# subject N' header line, got "
                           f"{value!r}")
    return int(value)


def _load_yaml(path):
    try:
        return yaml.safe_load(path.read_text()) or {}
    except OSError as e:
        raise RunFileError(f"{path}: cannot read: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise RunFileError(f"{path}: not YAML: {e}") from None


def exoskeleton_urdf(sim_config):
    """The configured exoskeleton URDF text (segment lengths applied)."""
    config = _load_yaml(sim_config)
    exo_yaml = sim_config.parent / (config.get("paths", {}) or {}).get("exoskeleton",
                                                                        "exoskeleton.yaml")
    exo = _load_yaml(exo_yaml)
    if "urdf" not in exo:
        raise RunFileError(f"{exo_yaml}: expected a key 'urdf' (the exoskeleton URDF)")
    urdf_path = exo_yaml.parent / exo["urdf"]
    try:
        tree = ET.parse(urdf_path)
    except (OSError, ET.ParseError) as e:
        raise RunFileError(f"{urdf_path}: cannot read the URDF: {e}") from None
    joints = {j.get("name"): j for j in tree.getroot().findall("joint")}
    for key, seg in (exo.get("segment_lengths") or {}).items():
        joint = joints.get(seg.get("joint"))
        if joint is None:
            raise RunFileError(f"{exo_yaml}: segment_lengths.{key}.joint: expected a joint of "
                               f"{urdf_path}, got {seg.get('joint')!r}")
        origin = joint.find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        norm = math.sqrt(sum(v * v for v in xyz))
        length = float(seg["length"])  # [m]
        origin.set("xyz", " ".join(repr(v * length / norm) for v in xyz))
    return ET.tostring(tree.getroot(), encoding="unicode")


def arm_urdf(sim_config, subject, repo):
    """The subject's generated arm URDF text."""
    config = _load_yaml(sim_config)
    subjects = sim_config.parent / (config.get("paths", {}) or {}).get("subjects", "subjects.yaml")
    tool = os.environ.get("EXO_MAKE_ARM") or str(
        repo / os.environ.get("EXO_BUILD_DIR", "build") / "model" / "exo-make-arm")
    if os.access(tool, os.X_OK):
        run = subprocess.run([tool, "--subject", str(subject), "--subjects", str(subjects)],
                             capture_output=True, text=True, check=False)
        if run.returncode != 0:
            raise RunFileError(f"{tool} --subject {subject}: exit {run.returncode}: "
                               f"{run.stderr.strip()}")
        return run.stdout
    committed = repo / "urdf" / f"human_arm_subject{subject}.urdf"
    if committed.exists():
        return committed.read_text()
    raise RunFileError(f"subject {subject}: no exo-make-arm at {tool} (build it: cmake --build "
                       f"build --target exo-make-arm) and no {committed}")


def joint_names(urdf_text):
    """Movable joints in file order (the ground truth's column order)."""
    root = ET.fromstring(urdf_text)
    return [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]
