"""Calibrate a grasp type's wrist_from_hand_base from a hand placement that works in simulation.

    .venv/bin/python -m stages.hand.calibrate

The frame stage builds p2, p3 from p1 and the local frame with the measured template, and the
grasp stage turns them into the wrist frame (stages/hand/templates.py). For an object whose
ideal keypoints are known (p1 on the functional part, the local frame from its annotations),
a hand base pose found to work in simulation (the REFERENCE.md recipe, then a local search,
docs/results/sim.md) is expressed in that wrist frame and stored in data/grasps/templates.yaml
as ``calibrated``. Any object grasped with the same type and the same local-frame rule then
gets the same hand placement relative to p1 and its frame.
"""
from __future__ import annotations

import numpy as np
import yaml

from stages.hand.templates import (TEMPLATES_YAML, frame_from_points, load_templates,
                                   place_p2_p3)

# Each entry, keyed (g_t, g_r) or (g_t, g_r, g_a) for a placement used only on that functional
# part: the ideal keypoint p1 and local frame (columns x, y, z) of the object in its
# simulated pose, and the world_from_hand_base that worked there (all metres, table frame);
# optionally approach_world [3], the direction the hand approached in when it was found
# (default: the wrist z of that local frame).
CALIBRATIONS = {
    ("grasptype_1", "index_finger"): {
        "source": "library (YCB) drill standing upright at the origin, trigger anchor as p1 "
                  "(stages.hand.fsr_cases.combination_case('press', 'drill')); placement from "
                  "random then local searches around the box-drill posture (wrist-frame shifts, "
                  "turns about p1, J; 3 jittered trials each): 7/10 jittered trials held and "
                  "pulled the trigger; the grip's 17 deg rake needs the hand turned ~13 deg about "
                  "the palm normal and the palm 12 mm off the grip's side",
        "p1": [-0.046701, -0.023482, 0.113698],
        # Press x handle: z = tool forward (-x), y = handle axis made orthogonal to z.
        "local_frame": [[0.0, 0.0, -1.0], [-0.999457, 0.032965, 0.0], [0.032965, 0.999457, 0.0]],
        "world_from_hand_base": [[0.233644, 0.086283, 0.968486, 0.085237],
                                 [0.972256, -0.032343, -0.231672, -0.017012],
                                 [0.011334, 0.995746, -0.091446, 0.066861],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_1", "index_finger", "spray_bottle_button"): {
        "source": "library spray bottle (YCB 022_windex_bottle) upright at the origin, trigger "
                  "anchor as p1 (combination_case('press', 'spray_bottle')); session 30, with the "
                  "compliant wrist (library wrist impedance): python -m "
                  "stages.hand.placement_search --case press_spray_bottle --wrist impedance "
                  "--candidates 40 --local 30 --trials 8 from the session-28 rigid placement "
                  "(0/8 pulled with the compliant wrist): 20/20 jittered trials (seed 0) and "
                  "28/30 with erred keypoints (6 deg / 6 mm, seed 21) held it and pulled the "
                  "trigger",
        # The ideal keypoint and local frame are session 28's (the head's forward axis); the
        # hand's approach (along object +y) is kept.
        "p1": [0.028377, 0.046353, 0.229147],
        "local_frame": [[-0.95745, 0.000347, 0.288597], [0.288597, -0.000105, 0.957451],
                        [0.000362, 1.0, 0.0]],
        "approach_world": [0.0, 1.0, 0.0],
        "world_from_hand_base": [[0.987668, -0.154254, -0.026782, 0.060075],
                                 [-0.058149, -0.202604, -0.977533, -0.071757],
                                 [0.14536, 0.967036, -0.209074, 0.177068],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_12", "middle_finger"): {
        "source": "library valve (stages/scene/primitives.py) upright at the origin; "
                  "wheel hub as p1; bolted. The first placement (a random then a local "
                  "search, rigid: 7/8 jittered trials turned the wheel 55-73 deg with the "
                  "wrist's 60 deg) turns it in 19/20 ideal and 21/30 erred trials (6 deg "
                  "/ 6 mm) with the compliant wrist. Session 30, with it (library wrist "
                  "impedance): python -m stages.hand.placement_search --case open_valve "
                  "--wrist impedance --candidates 40 --local 30 --trials 8 "
                  "--frame-turn-deg 6 --frame-shift-m 0.006: on fresh trials 20/20 ideal "
                  "(seed 0) and 29/30 erred (seed 21). Session 33: the same hand pose, "
                  "expressed relative to p1 on the wheel's outer face (the open keypoint of "
                  "the frame stage and of fsr_cases.ideal_keypoint) instead of its hub",
        "p1": [0.0, 0.0, 0.158],
        # Open x knob: z = rotation axis pointing into the object (down), y tangential.
        "local_frame": [[0, 1, 0], [1, 0, 0], [0, 0, -1]],
        "world_from_hand_base": [[-0.037191, -0.998833, 0.030816, 0.028719],
                                 [0.992059, -0.040611, -0.11903, -0.014576],
                                 [0.120143, 0.026144, 0.992412, 0.268804],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_10", "index_finger", "mouse_button"): {
        "source": "library mouse lying flat at the origin, button anchor as p1 "
                  "(combination_case('click', 'mouse')). Session 5's placement clicked 20/20 "
                  "with the thumb 32 mm inside the table (a rigid hand base goes through it), "
                  "0/20 once the verdict fails that; session 29: stages.hand.placement_search "
                  "--start current --candidates 40 --local 40 --trials 8 --trial-seed 5 "
                  "--shift-m 0.015 --turn-deg 10 --joint-rad 0.3, then from its best "
                  "--candidates 0 --local 50 --trials 12 --trial-seed 7 --shift-m 0.008 "
                  "--turn-deg 6 --joint-rad 0.15: on fresh trials 13/20 (seed 0) and 15/30 "
                  "with keypoints erred by up to 4 deg / 4 mm (seed 21); the swung-open "
                  "thumb of grasptype_10's pre-shape still reached the table in the approach, "
                  "and with it tucked (data/grasps/library.yaml) 20/20 and 30/30, the hand "
                  "within 1 mm of the table",
        "p1": [0.03, 0.0, 0.03],
        # Click x surface: z = the button's press direction (down), y = the mouse's long axis
        # toward its centre.
        "local_frame": [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
        "world_from_hand_base": [[-0.104209, -0.142567, -0.984284, -0.114335],
                                 [0.265132, 0.949876, -0.165654, -0.066383],
                                 [0.958564, -0.278227, -0.061187, 0.063685],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_7", "none"): {
        "source": "library bottle upright at the origin, ideal hold keypoint (p1 on the "
                  "body's side facing the approach, combination_case('hold', 'bottle')). "
                  "Sessions 4-5's rigid placement (power seed, random then four local "
                  "rounds of stages.hand.placement_search; palm on the side, index-little "
                  "line along the bottle's axis, fingers wrapped around it) holds 13/20 "
                  "ideal and 22/30 erred by 6 deg / 6 mm with the compliant wrist. "
                  "Session 30, with it (library wrist impedance): python -m "
                  "stages.hand.placement_search --case hold_bottle --wrist impedance "
                  "--candidates 40 --local 30 --trials 8 --frame-turn-deg 6 "
                  "--frame-shift-m 0.006: on fresh trials 19/20 ideal (seed 0) and 29/30 "
                  "erred (seed 21)",
        "p1": [-0.064477, 0.009421, 0.100722],
        # Hold x standing body: z = world +x (toward the tool), y = the tool's axis (up).
        "local_frame": [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "world_from_hand_base": [[-0.996575, -0.063259, -0.053258, -0.07282],
                                 [-0.049694, -0.056642, 0.997157, 0.13731],
                                 [-0.066097, 0.996388, 0.053305, 0.080496],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_7", "none", "spray_bottle_body"): {
        "source": "library spray bottle upright at the origin, ideal hold keypoint on the body's "
                  "back (combination_case('hold', 'spray_bottle')). Session 28's placement "
                  "(13/20 ideal, 13/30 erred) put the little finger 25 mm into the table, which "
                  "a rigid hand base goes through. Session 29: stages.hand.placement_search "
                  "from it raised by 16 mm --candidates 30 --local 30 --trials 12 --seed 0 "
                  "--trial-seed 5 --shift-m 0.015 --turn-deg 12 --joint-rad 0.25 "
                  "--frame-turn-deg 6 --frame-shift-m 0.006: on fresh trials 13/20 ideal "
                  "(seed 0) and 18/30 with keypoints erred by up to 6 deg / 6 mm (seed 21), "
                  "the hand clear of the table",
        "p1": [-0.001552, -0.032401, 0.098805],
        # Hold x standing body: z = the head's forward axis made orthogonal to the body's
        # axis, y = the body's axis (up).
        "local_frame": [[-0.95745, -0.028655, 0.287171], [0.288597, -0.096316, 0.952594],
                        [0.000362, 0.994938, 0.100487]],
        "world_from_hand_base": [[-0.081593, -0.025648, -0.996336, -0.12152],
                                 [-0.975492, -0.20291, 0.085108, -0.03255],
                                 [-0.20435, 0.978861, -0.008463, 0.058485],
                                 [0, 0, 0, 1]],
    },
    ("grasptype_7", "none", "drill_handle"): {
        "source": "library drill upright at the origin, ideal hold keypoint on the grip's "
                  "back (combination_case('hold', 'drill')). Session 29's rigid placement "
                  "(13/20 ideal, 14/30 erred by 6 deg / 6 mm; clear of the table) holds "
                  "17/20 ideal and 21/30 erred with the compliant wrist. Session 30, with "
                  "it (library wrist impedance): python -m stages.hand.placement_search "
                  "--case hold_drill --wrist impedance --candidates 40 --local 30 "
                  "--trials 8 --frame-turn-deg 6 --frame-shift-m 0.006: on fresh trials "
                  "20/20 ideal (seed 0) and 26/30 erred by up to 6 deg / 6 mm (seed 21)",
        "p1": [0.019553, -0.023679, 0.064394],
        # Hold x standing handle (raked 17 deg): z = the drill's forward axis made orthogonal
        # to the handle axis, y = the handle axis (up).
        "local_frame": [[0.0, 0.289382, -0.957214], [-0.999457, 0.031555, 0.00954],
                        [0.032965, 0.956693, 0.289225]],
        "world_from_hand_base": [[0.99778, 0.061205, -0.026154, 0.01426],
                                 [-0.033993, 0.130757, -0.990832, -0.153369],
                                 [-0.057222, 0.989524, 0.132548, 0.105149],
                                 [0, 0, 0, 1]],
    },
}


def wrist_from_points(p1: np.ndarray, local_frame: np.ndarray, template: dict) -> np.ndarray:
    """world_from_wrist [4, 4] the pipeline would produce for p1 [3] and a local frame [3, 3]."""
    p2, p3 = place_p2_p3(p1, local_frame, template)
    return frame_from_points(p1, p2, p3)


def calibrate(grasp_type: str, finger: str, entry: dict) -> dict:
    template = load_templates()[grasp_type][finger]
    world_from_wrist = wrist_from_points(np.asarray(entry["p1"], float),
                                         np.asarray(entry["local_frame"], float), template)
    wrist_from_hand = np.linalg.inv(world_from_wrist) @ np.asarray(entry["world_from_hand_base"])
    out = {"wrist_from_hand_base": np.round(wrist_from_hand, 6).tolist()}
    if "approach_world" in entry:  # the placement was found approaching along another axis
        approach = world_from_wrist[:3, :3].T @ np.asarray(entry["approach_world"], float)
        out["approach_wrist"] = np.round(approach / np.linalg.norm(approach), 6).tolist()
    out["source"] = entry["source"]
    return out


def main() -> None:
    text = TEMPLATES_YAML.read_text()
    header = "".join(line + "\n" for line in text.splitlines() if line.startswith("#"))
    doc = yaml.safe_load(text)
    for key, entry in CALIBRATIONS.items():
        g, finger = key[:2]
        if len(key) == 3:  # (g_t, g_r, g_a): a placement for one functional part
            doc["templates"][g][finger].setdefault("calibrated_parts", {})[key[2]] = \
                calibrate(g, finger, entry)
        else:
            doc["templates"][g][finger]["calibrated"] = calibrate(g, finger, entry)
        print(f"{'/'.join(key)}: calibrated")
    TEMPLATES_YAML.write_text(header + yaml.safe_dump(doc, sort_keys=False))
    load_templates.cache_clear()


if __name__ == "__main__":
    main()
