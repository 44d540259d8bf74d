"""FSR of the ground-truth-keypoint grasps on the simulated objects (an upper bound: the
pipeline's own grasps come from `blada eval fsr`).

    .venv/bin/python -m stages.hand.fsr_cases [--trials 20] [--json]

Cases: the box drill of tests/hand/primitive_drill.py (press; the YCB drill's proportions with
a real trigger pocket), and the library drill and spray bottle (press and hold). Keypoints are
the ideal ones: p1 = the functional part's anchor, local frame from the object annotations
(Press x handle: z = forward axis, y = handle axis), p2, p3 and the wrist from the template.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from stages.hand.calibrate import CALIBRATIONS, wrist_from_points
from stages.hand.execute import SimExecParams, evaluate_fsr
from stages.hand.templates import hand_template


def grasp_from_keypoint(p1, local_frame, part: str, kappa: str, grasp_type="grasptype_1",
                        finger="index_finger", force="strong") -> dict:
    """The grasp dict the pipeline would produce from p1 [3] and a local frame [3, 3]."""
    wrist = wrist_from_points(np.asarray(p1, float), np.asarray(local_frame, float),
                              hand_template(grasp_type, finger))
    return {"R": wrist[:3, :3].tolist(), "T": wrist[:3, 3].tolist(), "grasp_type": grasp_type,
            "force": force, "functional_finger": finger, "kappa": kappa, "part": part}


def library_case(name: str, part: str, kappa: str) -> tuple[list[dict], dict]:
    """Scene and ground-truth grasp for a library object standing upright at the origin."""
    from stages.scene.objects import get_object

    obj = get_object(name)
    rot = obj.rest_poses["upright"]
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, [0.0, 0.0, obj.resting_height(rot)]
    z = rot @ obj.frames["forward_axis"]
    y = rot @ obj.frames["handle_axis"]
    y = (y - (y @ z) * z) / np.linalg.norm(y - (y @ z) * z)
    p1 = rot @ obj.functional[part].anchor + pose[:3, 3]
    frame = np.column_stack([np.cross(y, z), y, z])
    return [{"name": name, "world_from_object": pose}], grasp_from_keypoint(p1, frame, part, kappa)


def valve_case() -> tuple[list[dict], dict]:
    """The library valve bolted upright at the origin (as in configs/scenes/valve.yaml), opened
    with grasptype_12 (KB: middle finger)."""
    from stages.scene.objects import get_object

    obj = get_object("valve")
    rot = obj.rest_poses["upright"]
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, [0.0, 0.0, obj.resting_height(rot)]
    p1, frame = ideal_keypoint("open", "valve", "knob", "valve_head", pose)  # from above
    return [{"name": "valve", "world_from_object": pose, "fixed": True}], grasp_from_keypoint(
        p1, frame, "valve_head", "open", grasp_type="grasptype_12", finger="middle_finger",
        force="strong")


# ------------------------------------------------------------------ the 14 benchmark combinations

COMBINATIONS = (("hold", "knife"), ("hold", "spray_bottle"), ("hold", "drill"),
                ("hold", "umbrella"), ("hold", "hammer"), ("hold", "pliers"), ("hold", "bottle"),
                ("hold", "flashlight"), ("press", "drill"), ("press", "spray_bottle"),
                ("open", "valve"), ("open", "bottle"), ("click", "flashlight"),
                ("click", "mouse"))
"""The benchmark's task-tool combinations (kappa, tool)."""

# Resting pose of each tool in its case: a power grasp with the index on a trigger needs the
# tool standing; bottles stand; the rest lie as they do in the scenes.
CASE_POSE = {"drill": "upright", "spray_bottle": "upright", "bottle": "upright",
             "valve": "upright", "mouse": "flat", "knife": "lying", "umbrella": "lying",
             "hammer": "lying", "pliers": "lying", "flashlight": "lying"}
# The valve is bolted to its pipe. (A bottle whose cap is opened is held by the execution
# itself, stages.hand.execute.SimExecParams.open_support: the simulation has one hand.)
FIXED_FOR = {("open", "valve")}
STANDING_COS = 0.7071  # an axis within 45 deg of vertical counts as standing


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, float) / np.linalg.norm(v)


def _ortho(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """y with its z component removed, unit."""
    return _unit(y - (y @ z) * z)


def ideal_keypoint(kappa: str, tool: str, tau: str, part: str, world_from_object: np.ndarray,
                   fit=None) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth p1 [3] and local frame [3, 3] (columns x, y, z; world) of a task, from the
    object annotations by the rules of stages/geometry/local_frame.py (docs/LSR.md):

    press x handle: p1 = trigger anchor, z = tool forward, y = handle axis (up the grip).
    open x knob: p1 = on the rotation axis at the turning part's outer face, z = -rotation axis
    (into the tool), y = any tangent. click: p1 = button anchor, z = its press direction, y =
    the tool's long axis (handle_axis) toward the tool's centre. hold: p1 on the part's
    surface where the functional fingertip lands; a lying part is taken from above (z = down,
    y = its axis), a standing one from behind (z = the tool's forward axis, or the object's x,
    made orthogonal to its axis; y = the axis, up).

    fit: the frame stage's FrameFitParams whose rules the ground truth follows (where a lying
    part is held); None: its defaults.
    """
    from stages.scene.objects import get_object

    obj = get_object(tool)
    R, t = world_from_object[:3, :3], world_from_object[:3, 3]
    frames = {k: (R @ v + t if k.endswith("_point") else R @ v) for k, v in obj.frames.items()}
    up = np.array([0.0, 0.0, 1.0])
    if kappa == "press":
        z = _unit(frames["forward_axis"])
        y = _ortho(frames["handle_axis"], z)
        p1 = R @ obj.functional[part].anchor + t
    elif kappa == "open":
        from stages.geometry.local_frame import table_tangent

        z = -_unit(frames["rotation_axis"])
        y = table_tangent(z)                    # the frame stage's tangent of a round knob
        # on the axis at the turning part's outer face, as the frame stage takes it
        # (FrameFitParams.open_at_centre): the hand placement is calibrated relative to it
        axis_point = frames["rotation_axis_point"]
        outer = float(((obj.part_mesh(part).vertices @ R.T + t - axis_point) @ -z).max())
        p1 = axis_point - outer * z
    elif kappa == "click":
        z = _unit(R @ obj.functional[part].axis)
        p1 = R @ obj.functional[part].anchor + t
        y = _ortho(frames["handle_axis"], z)
        centre = R @ obj.collision_vertices().mean(0) + t
        if y @ (centre - p1) < 0:
            y = -y
    else:  # hold
        pts = obj.part_mesh(part).vertices @ R.T + t
        centre = pts.mean(0)
        axis = _unit(frames["handle_axis"])
        if abs(axis @ up) >= STANDING_COS:
            # standing: from the side, palm behind the tool (toward its forward axis; the
            # object's own x for a bottle: the bleach-type bottle's broad section, the side
            # its hold was calibrated on)
            z = _ortho(frames.get("forward_axis", R @ np.array([1.0, 0.0, 0.0])), axis)
            y = axis if axis @ up > 0 else -axis
            rel = pts - centre
            depth = rel @ z
            near = np.linalg.norm(rel - np.outer(depth, z), axis=1) < 0.01
            p1 = centre + z * (depth[near] if near.any() else depth).min()
        else:  # lying: from above, p1 on the part's top, along it as the frame stage takes it
            z = -up
            y = _ortho(axis, z)
            centre = _lying_hold_place(obj, part, R, t, axis, centre, fit)
            near = pts[np.linalg.norm((pts - centre)[:, :2], axis=1) < 0.01]
            p1 = np.array([centre[0], centre[1], (near if len(near) else pts)[:, 2].max()])
    return p1, np.column_stack([np.cross(y, z), y, z])


def _lying_hold_place(obj, part: str, R: np.ndarray, t: np.ndarray, axis: np.ndarray,
                      centre: np.ndarray, fit=None) -> np.ndarray:
    """``centre`` [3] moved along ``axis`` to where the frame stage, with settings ``fit``
    (FrameFitParams; None: the defaults), holds a lying part (local_frame.lying_hold_point);
    surface samples of the part and of the whole tool stand in for the Gaussians, which lie
    on the surface."""
    import trimesh

    from stages.geometry.local_frame import FrameFitParams, lying_hold_point

    def samples(mesh) -> np.ndarray:
        return trimesh.sample.sample_surface(mesh, 20000, seed=0)[0] @ R.T + t

    whole = trimesh.util.concatenate([obj.part_mesh(p) for p in obj.parts])
    return lying_hold_point(samples(obj.part_mesh(part)), samples(whole), centre, axis,
                            FrameFitParams() if fit is None else fit)


def combination_case(kappa: str, tool: str) -> tuple[list[dict], str, dict, None]:
    """Scene objects, target, ideal-keypoint grasp dict (the grasp stage's record keys) of one
    (kappa, tool) combination: the tool alone at the origin in CASE_POSE, the KB's sextuple."""
    from stages.language import load_kb
    from stages.scene.objects import get_object

    entry = load_kb().entries[f"{kappa}_{tool}"]
    obj = get_object(tool)
    rot = obj.rest_poses[CASE_POSE[tool]]
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, [0.0, 0.0, obj.resting_height(rot)]
    p1, frame = ideal_keypoint(kappa, tool, entry.tau, entry.g_a, pose)
    grasp = grasp_from_keypoint(p1, frame, entry.g_a, kappa, grasp_type=entry.g_t,
                                finger=entry.g_r, force=entry.g_f)
    grasp.update(g_t=entry.g_t, g_f=entry.g_f, g_r=entry.g_r, g_a=entry.g_a, tau=entry.tau)
    scene = [{"name": tool, "world_from_object": pose, "fixed": (kappa, tool) in FIXED_FOR}]
    return scene, tool, grasp, None


def scene_ideal_grasp(objects: list[dict], tool: str, sextuple: dict, fit=None) -> dict:
    """The ground-truth-keypoint grasp (ideal_keypoint, the grasp type's template) of a task
    in a scene: objects as in the capture record, sextuple with g_a, g_t, g_f, g_r, tau and
    kappa (the klp record's keys), fit the run's FrameFitParams (None: the defaults). Same
    record keys as the grasp stage's."""
    obj = next(o for o in objects if o["name"] == tool)
    p1, frame = ideal_keypoint(sextuple["kappa"], tool, sextuple["tau"], sextuple["g_a"],
                               np.asarray(obj["world_from_object"], dtype=np.float64), fit)
    grasp = grasp_from_keypoint(p1, frame, sextuple["g_a"], sextuple["kappa"],
                                grasp_type=sextuple["g_t"], finger=sextuple["g_r"],
                                force=sextuple["g_f"])
    grasp.update({k: sextuple[k] for k in ("g_t", "g_f", "g_r", "g_a", "tau")})
    return grasp


def evaluate_fsr_cases(combinations=COMBINATIONS, *, trials: int = 20, seed: int = 0,
                       params: SimExecParams = SimExecParams(render=False)) -> dict:
    """FSR upper bound (ground-truth keypoints) of each (kappa, tool) combination over
    ``trials`` randomised trials (stages.hand.execute.evaluate_fsr: pose jitter +-5 mm /
    +-5 deg, friction U(0.5, 1.0)). Returns {"<kappa>_<tool>": summary dict}."""
    out = {}
    for kappa, tool in combinations:
        objects, target, grasp, add = combination_case(kappa, tool)
        res = evaluate_fsr(objects, target, grasp, trials=trials, seed=seed, params=params,
                           add_object=add)
        out[f"{kappa}_{tool}"] = summarise(res, grasp)
    return out


def summarise(res: dict, grasp: dict) -> dict:
    """The reported numbers of one evaluate_fsr result."""
    per = res["per_trial"]
    return {"kappa": grasp["kappa"], "grasp_type": grasp["grasp_type"],
            "functional_finger": grasp["functional_finger"], "fsr": res["fsr"],
            "hold_rate": res["hold_rate"], "trials": res["trials"],
            "functional_rate": float(np.mean([bool(v["checks"].get("pressed")
                                                   or v["checks"].get("opened")) for v in per])),
            "penetration_m_median": float(np.median([v["penetration_m"] for v in per])),
            "slip_m_median": float(np.median([v["slip_m"] for v in per])),
            "hold_tilt_deg_median": res.get("hold_tilt_deg_median"),
            "sim_seconds_median": float(np.median([v["sim_seconds"] for v in per]))}


def box_drill_case() -> tuple[list[dict], str, dict, object]:
    """The box drill of tests/hand/primitive_drill.py upright at the origin (press)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "hand"))
    from primitive_drill import add_object as add_box_drill, upright_pose

    cal = CALIBRATIONS[("grasptype_1", "index_finger")]
    return ([{"name": "drill", "world_from_object": upright_pose()}], "drill",
            grasp_from_keypoint(cal["p1"], cal["local_frame"], "drill_button", "press"),
            add_box_drill)


def _library(name: str, part: str, kappa: str):
    objects, grasp = library_case(name, part, kappa)
    return objects, name, grasp, None


CASE_BUILDERS = {
    "box_drill": box_drill_case,
    "drill": lambda: _library("drill", "drill_button", "press"),
    "spray_bottle": lambda: _library("spray_bottle", "spray_bottle_button", "press"),
    "spray_bottle_hold": lambda: _library("spray_bottle", "spray_bottle_button", "hold"),
    "valve": lambda: (*valve_case()[:1], "valve", valve_case()[1], None),
    **{f"{k}_{t}": (lambda k=k, t=t: combination_case(k, t)) for k, t in COMBINATIONS},
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--cases", default=",".join(f"{k}_{t}" for k, t in COMBINATIONS),
                    help=f"comma-separated, of {sorted(CASE_BUILDERS)}")
    ap.add_argument("--wrist", choices=["library", "rigid", "impedance"], default="library",
                    help="the hand base's mount (sim.wrist)")
    ap.add_argument("--seed", type=int, default=0, help="trial seed")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    params = SimExecParams(render=False, wrist=args.wrist)
    out = {}
    for name in args.cases.split(","):
        objects, target, grasp, add = CASE_BUILDERS[name]()
        res = evaluate_fsr(objects, target, grasp, trials=args.trials, seed=args.seed,
                           params=params, add_object=add)
        out[name] = summarise(res, grasp)
        print(f"{name}: {out[name]}", file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
