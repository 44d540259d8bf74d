"""The grasp library: F2F(g_t, g_f) -> (J, F, plan) for the simulated Inspire-like hand.

Postures and force profiles live in data/grasps/library.yaml (see its header for the
conventions); this module validates and serves them.

    J, F, plan = f2f("grasptype_1", "strong")
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import yaml

from stages.hand.model import ACTUATOR_NAMES

LIBRARY_YAML = Path(__file__).resolve().parents[2] / "data" / "grasps" / "library.yaml"
GRASP_TYPES = tuple(f"grasptype_{k}" for k in range(1, 15))
FORCES = ("strong", "medium", "weak", "none")
WRIST_MOUNTS = ("rigid", "impedance")
FINGERS = ("thumb", "index_finger", "middle_finger", "none")
# Actuator limits (rad), the order of ACTUATOR_NAMES.
CTRL_LOW = np.zeros(6)
CTRL_HIGH = np.array([1.30, 0.52, 1.34, 1.34, 1.34, 1.34])
# Which actuators move each finger of g_r.
FINGER_ACTUATORS = {"thumb": ("thumb_yaw", "thumb_pitch"), "index_finger": ("index",),
                    "middle_finger": ("middle",), "none": ()}


@functools.lru_cache(maxsize=1)
def load_grasp_library() -> dict:
    """The validated library: {"force_profiles", "tighten_delta_rad", "grasp_types": {...}}."""
    lib = yaml.safe_load(LIBRARY_YAML.read_text())
    types = lib["grasp_types"]
    missing = [g for g in GRASP_TYPES if g not in types]
    if missing:
        raise ValueError(f"{LIBRARY_YAML}: grasp types {missing} are missing")
    for name, entry in types.items():
        vectors = [(k, entry[k]) for k in ("preshape", "targets")]
        vectors += [(f"part_targets.{p}", v) for p, v in (entry.get("part_targets") or {}).items()]
        for key, value in vectors:
            vec = np.asarray(value, float)
            if vec.shape != (6,) or np.any(vec < CTRL_LOW) or np.any(vec > CTRL_HIGH + 1e-9):
                raise ValueError(f"{LIBRARY_YAML}: {name}.{key} must be 6 angles within "
                                 f"{CTRL_LOW.tolist()}..{CTRL_HIGH.tolist()} rad, got {value}")
        for act in entry["tighten"]:
            if act not in ACTUATOR_NAMES:
                raise ValueError(f"{LIBRARY_YAML}: {name}.tighten names unknown actuator {act!r}")
        mounts = [(f"{name}.wrist", entry.get("wrist", "rigid"))]
        mounts += [(f"{name}.part_wrist.{p}", m) for p, m in (entry.get("part_wrist") or {}).items()]
        for key, mount in mounts:
            if mount not in WRIST_MOUNTS:
                raise ValueError(f"{LIBRARY_YAML}: {key} must be one of {WRIST_MOUNTS}, "
                                 f"got {mount!r}")
        if entry["functional_finger"] not in FINGERS:
            raise ValueError(f"{LIBRARY_YAML}: {name}.functional_finger {entry['functional_finger']!r}"
                             f" not in {FINGERS}")
    if lib["lying_scoop"].get("wrist", "rigid") not in WRIST_MOUNTS:
        raise ValueError(f"{LIBRARY_YAML}: lying_scoop.wrist must be one of {WRIST_MOUNTS}")
    for force in FORCES:
        if force not in lib["force_profiles"]:
            raise ValueError(f"{LIBRARY_YAML}: force profile {force!r} is missing")
    return lib


def force_limits(functional_finger: str, force: str) -> np.ndarray:
    """Per-actuator fingertip force limits F [6] (N) for g_r and g_f."""
    lib = load_grasp_library()
    if force not in lib["force_profiles"]:
        raise ValueError(f"unknown force {force!r}; expected one of {FORCES}")
    profile = lib["force_profiles"][force]
    limits = np.full(6, float(profile["other"]))
    for act in FINGER_ACTUATORS.get(functional_finger, ()):
        limits[ACTUATOR_NAMES.index(act)] = float(profile["functional"])
    return limits


def calibrated_wrist(grasp_type: str, part: str | None = None, scoop: bool = False) -> str:
    """The hand base's mount ("rigid" or "impedance") the library's placement for g_t (and
    the functional part g_a, where it has its own) works with; a table scoop's is the
    lying_scoop entry's."""
    lib = load_grasp_library()
    if scoop:
        return lib["lying_scoop"].get("wrist", "rigid")
    entry = lib["grasp_types"][grasp_type]
    return (entry.get("part_wrist") or {}).get(part, entry.get("wrist", "rigid"))


def f2f(grasp_type: str, force: str, functional_finger: str | None = None,
        part: str | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """F2F(g_t, g_f): coarse-grasp joint targets J [6] (rad), force limits F [6] (N) and the plan.

    functional_finger: g_r; defaults to the grasp type's own functional finger.
    part: g_a; a part with its own calibrated J (``part_targets``) gets that J.
    plan: {"preshape" [6], "targets" [6], "tighten_delta" [6] rad, "press_targets" [6] rad
    (NaN where an actuator does not take part in the functional action), "twist_rad" (wrist
    twist of an open action, 0 otherwise), "tool_use", "functional_finger", "description"}.
    """
    lib = load_grasp_library()
    if grasp_type not in lib["grasp_types"]:
        raise ValueError(f"unknown grasp type {grasp_type!r}; expected one of {GRASP_TYPES}")
    entry = lib["grasp_types"][grasp_type]
    finger = functional_finger if functional_finger not in (None, "none") else entry["functional_finger"]
    targets = np.asarray((entry.get("part_targets") or {}).get(part, entry["targets"]), float)
    tighten = np.zeros(6)
    for act in entry["tighten"]:
        tighten[ACTUATOR_NAMES.index(act)] = lib["tighten_delta_rad"]
    tighten = np.minimum(targets + tighten, CTRL_HIGH) - targets
    press = np.full(6, np.nan)
    twist = 0.0
    if entry["press"] is not None:
        act = entry["press"]["actuator"]
        if act == "wrist_twist":
            twist = float(entry["press"]["target_rad"])
        else:
            press[ACTUATOR_NAMES.index(act)] = float(entry["press"]["target_rad"])
    plan = {"preshape": np.asarray(entry["preshape"], float), "targets": targets,
            "tighten_delta": tighten, "press_targets": press, "twist_rad": twist,
            "tool_use": bool(entry["tool_use"]), "functional_finger": finger,
            "description": entry["description"]}
    return targets.copy(), force_limits(finger, force), plan
