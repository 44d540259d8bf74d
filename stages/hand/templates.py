"""Hand three-point templates and the wrist frame (KGT3D+, issue 8).

Template points of a grasp posture, in the hand base frame (stages/hand/model.py):
  p1 = pad of the functional finger (g_r: thumb, index_finger, middle_finger; none -> index),
  p2 = pad of the little finger, p3 = palm heel.
Edge lengths L12, L13, L23 (m) and the angle A1 (rad) at p1 between p1->p3 and p1->p2 let the
frame stage place p2 = p1 + R [0, -L12 sin A1, -L12 cos A1] and p3 = p1 + R [0, 0, -L13].

Wrist frame (what the grasp stage's R, T mean): origin T = p3 (palm heel); z = (p1 - p3)/|.|
(palm heel -> functional fingertip, the approach direction); y = ((p2 - p3) x z)/|.| (normal
of the template triangle, pointing out of the back of the hand for a right hand);
x = y x z (from the little finger toward the functional finger). The same construction on the
hand's own points gives hand_base_from_wrist, so world_from_hand_base = world_from_wrist @
wrist_from_hand_base places the hand's three points on p1, p2, p3. The triangle does not see
the object's thickness, so where a grasp type has been calibrated in simulation
(stages/hand/calibrate.py: a hand placement that works, expressed in the wrist frame of the
ideal keypoints of that object) the calibrated ``wrist_from_hand_base`` is used instead;
otherwise ``placement_offset`` (m, wrist frame, default 0) is added. The hand approaches along
the wrist z, or along a calibration's own ``approach_wrist``.

Templates are measured by ``python -m stages.hand.measure_templates`` into
data/grasps/templates.yaml.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import yaml

TEMPLATES_YAML = Path(__file__).resolve().parents[2] / "data" / "grasps" / "templates.yaml"
PAD_OF_FINGER = {"thumb": "thumb_pad", "index_finger": "index_pad",
                 "middle_finger": "middle_pad", "none": "index_pad"}


def frame_from_points(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray) -> np.ndarray:
    """KGT3D+ frame [4, 4] of three points [3]: columns x, y, z, origin p3 (see module doc)."""
    z = p1 - p3
    z = z / np.linalg.norm(z)
    y = np.cross(p2 - p3, z)
    n = np.linalg.norm(y)
    if n < 1e-9:
        raise ValueError("template points are collinear; no wrist frame")
    y = y / n
    x = np.cross(y, z)
    out = np.eye(4)
    out[:3, :3] = np.column_stack([x, y, z])
    out[:3, 3] = p3
    return out


def template_from_points(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray) -> dict:
    """Edge lengths (m) and angle A1 (rad) of a triangle p1, p2, p3 [3]."""
    l12, l13, l23 = (float(np.linalg.norm(a - b)) for a, b in ((p1, p2), (p1, p3), (p2, p3)))
    u, v = (p3 - p1) / l13, (p2 - p1) / l12
    a1 = float(np.arccos(np.clip(u @ v, -1.0, 1.0)))
    return {"L12": l12, "L13": l13, "L23": l23, "A1": a1}


def place_p2_p3(p1: np.ndarray, local_from_frame: np.ndarray, template: dict
                ) -> tuple[np.ndarray, np.ndarray]:
    """The frame stage's rule: p2, p3 [3] from p1 [3], a local frame R [3, 3] and a template."""
    R = np.asarray(local_from_frame, float)
    l12, l13, a1 = template["L12"], template["L13"], template["A1"]
    p2 = p1 + R @ np.array([0.0, -l12 * np.sin(a1), -l12 * np.cos(a1)])
    p3 = p1 + R @ np.array([0.0, 0.0, -l13])
    return p2, p3


@functools.lru_cache(maxsize=1)
def load_templates() -> dict:
    """data/grasps/templates.yaml: {grasp_type: {functional_finger: template dict}}."""
    if not TEMPLATES_YAML.exists():
        raise FileNotFoundError(f"{TEMPLATES_YAML} is missing; run "
                                "python -m stages.hand.measure_templates")
    return yaml.safe_load(TEMPLATES_YAML.read_text())["templates"]


def hand_template(grasp_type: str, functional_finger: str) -> dict:
    """Template of a grasp type for g_r: {L12, L13, L23 (m), A1 (rad), posture [6] rad,
    thumb_yaw rad, points_hand {p1, p2, p3} (m, hand base frame), wrist_from_hand_base [4, 4],
    placement_offset [3] m (wrist frame)}."""
    templates = load_templates()
    if grasp_type not in templates:
        raise ValueError(f"no template for {grasp_type!r}; known: {sorted(templates)}")
    by_finger = templates[grasp_type]
    finger = functional_finger if functional_finger in by_finger else "none"
    if finger not in by_finger:
        finger = next(iter(by_finger))
    out = dict(by_finger[finger])
    out["wrist_from_hand_base"] = np.asarray(out["wrist_from_hand_base"], float)
    out["placement_offset"] = np.asarray(out.get("placement_offset", [0, 0, 0]), float)
    out["functional_finger"] = finger
    # The grasp stage's R, T are this wrist (template) frame itself: no further offset there.
    out["template_from_wrist"] = np.eye(4)
    return out


def _calibration(t: dict, part: str | None) -> dict | None:
    """The calibration entry a template uses for g_a = part: the part's own
    (``calibrated_parts``) over the type's general one; None when uncalibrated."""
    by_part = t.get("calibrated_parts") or {}
    return by_part[part] if part in by_part else t.get("calibrated")


def wrist_from_hand_base(grasp_type: str, functional_finger: str, part: str | None = None
                         ) -> np.ndarray:
    """4x4: pose of the hand base in the wrist frame of this grasp type and g_r, including the
    measured placement offset.

    part: g_a; where the type was calibrated on that functional part itself
    (``calibrated_parts``, e.g. the spray bottle's trigger under a narrow neck) that placement
    wins over the type's general calibration.
    """
    t = hand_template(grasp_type, functional_finger)
    calibration = _calibration(t, part)
    if calibration is not None:
        return np.asarray(calibration["wrist_from_hand_base"], float)
    out = t["wrist_from_hand_base"].copy()
    out[:3, 3] += t["placement_offset"]
    return out


def approach_in_wrist(grasp_type: str, functional_finger: str, part: str | None = None
                      ) -> np.ndarray:
    """Unit [3]: the direction the hand moves in during the approach, in the wrist frame. The
    wrist z (palm heel -> functional fingertip) unless the calibration was found approaching
    along another (``approach_wrist``: a placement re-expressed on a corrected local frame keeps
    the approach it was searched with)."""
    calibration = _calibration(hand_template(grasp_type, functional_finger), part) or {}
    approach = np.asarray(calibration.get("approach_wrist", (0.0, 0.0, 1.0)), float)
    return approach / np.linalg.norm(approach)
