"""Measure the hand three-point template of every grasp type in simulation.

    .venv/bin/python -m stages.hand.measure_templates

For each grasp type the free hand (base fixed, no object) is driven to the library's coarse
targets J for 1.5 s; the functional-finger pad, little-finger pad and palm-heel sites then give
p1, p2, p3 in the hand base frame (stages/hand/templates.py). Writes
data/grasps/templates.yaml; placement offsets measured on objects are kept from the existing
file (they come from stages/hand/calibrate.py).
"""
from __future__ import annotations

import mujoco
import numpy as np
import yaml

from stages.hand.library import FINGERS, GRASP_TYPES, f2f
from stages.hand.model import hand_model
from stages.hand.templates import (PAD_OF_FINGER, TEMPLATES_YAML, frame_from_points,
                                   template_from_points)

SETTLE_S = 1.5
# Keys of a template that come from stages/hand/calibrate.py (placements measured on objects),
# not from this measurement: carried over from the existing file.
CALIBRATION_KEYS = ("placement_offset", "calibrated", "calibrated_parts")


def posture_points(model: mujoco.MjModel, targets: np.ndarray) -> dict[str, np.ndarray]:
    """Site positions [3] (m, hand base frame) after settling at the actuator targets [6]."""
    data = mujoco.MjData(model)
    data.ctrl[:] = targets
    for _ in range(int(SETTLE_S / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return {model.site(s).name: data.site_xpos[s].copy() for s in range(model.nsite)}


def measure(grasp_type: str, model: mujoco.MjModel | None = None) -> dict:
    """{functional_finger: template} of one grasp type."""
    model = model or hand_model()
    targets, _, plan = f2f(grasp_type, "strong")
    sites = posture_points(model, targets)
    out = {}
    for finger in FINGERS:
        p1, p2, p3 = sites[PAD_OF_FINGER[finger]], sites["little_pad"], sites["palm_heel"]
        hand_from_wrist = frame_from_points(p1, p2, p3)
        t = template_from_points(p1, p2, p3)
        out[finger] = {
            **{k: round(v, 5) for k, v in t.items()},
            "posture": [round(float(v), 4) for v in targets],
            "thumb_yaw": round(float(targets[0]), 4),
            "points_hand": {k: [round(float(c), 5) for c in v]
                            for k, v in (("p1", p1), ("p2", p2), ("p3", p3))},
            "wrist_from_hand_base": np.round(np.linalg.inv(hand_from_wrist), 6).tolist(),
        }
    return out


def keep_calibrations(measured: dict, old: dict) -> dict:
    """measured {finger: template} of one grasp type with the CALIBRATION_KEYS of the old
    {finger: template} carried over (a re-measurement must not drop placements)."""
    for finger, t in measured.items():
        for key in CALIBRATION_KEYS:
            kept = old.get(finger, {}).get(key)
            if kept is not None:
                t[key] = kept
    return measured


def main() -> None:
    old = yaml.safe_load(TEMPLATES_YAML.read_text())["templates"] if TEMPLATES_YAML.exists() else {}
    model = hand_model()
    templates = {}
    for g in GRASP_TYPES:
        templates[g] = keep_calibrations(measure(g, model), old.get(g, {}))
        t = templates[g]["index_finger"]
        print(f"{g}: L12 {t['L12'] * 1000:.1f} L13 {t['L13'] * 1000:.1f} "
              f"L23 {t['L23'] * 1000:.1f} mm, A1 {np.degrees(t['A1']):.1f} deg (index)")
    header = ("# Hand three-point templates per grasp type and functional finger (g_r), measured\n"
              "# by stages/hand/measure_templates.py on data/hand/inspire_right.xml; lengths m,\n"
              "# angles rad, points in the hand base frame. placement_offset (m, wrist frame)\n"
              "# comes from stages/hand/calibrate.py. Do not edit by hand.\n")
    TEMPLATES_YAML.write_text(header + yaml.safe_dump({"templates": templates}, sort_keys=False))
    print(f"wrote {TEMPLATES_YAML}")


if __name__ == "__main__":
    main()
