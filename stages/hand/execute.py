"""Execute one functional grasp in MuJoCo and judge it; FSR over randomised trials.

    result = execute_grasp(scene_objects, "drill", grasp, SimExecParams())
    result.verdict   # {"success": bool, "checks": {...}, "penetration_m", "slip_m", ...}
    result.channels  # list[pipeline.api.McapChannel]
    result.strip_png # PNG bytes of six phases, or None

``grasp`` holds the grasp stage's wrist pose R [3, 3], T [3] (metres, table frame; the wrist
frame of stages/hand/templates.py), grasp_type (g_t), force (g_f), functional_finger (g_r),
kappa, part (g_a), tau (the part's topology: a click on a "surface" tool is made in place)
and optionally J [6] / F [6] from the library; the grasp stage's record
itself (keys g_t, g_f, g_r, g_a) is accepted as is.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Literal

import mujoco
import numpy as np

from stages.hand.library import calibrated_wrist, f2f
from stages.hand.model import AddObject, WristImpedance, build_scene
from stages.hand.phases import GraspPlan, PhaseTiming, Rollout, run_phases
from stages.hand.scoop import (ScoopPosture, is_lying_hold, scoop_hand_pose, scoop_posture,
                               scoop_tighten_delta)
from stages.hand.templates import approach_in_wrist, hand_template, wrist_from_hand_base
from stages.hand.verdicts import VerdictParams, gravity_test, judge

STRIP_PHASES = ("pre-grasp", "approach", "coarse grasp", "functional", "lift", "hold")


@dataclass(frozen=True)
class SimExecParams:
    """How one execution is simulated."""

    mount: Literal["floating", "franka"] = "floating"
    """floating: the hand base is a mocap body; franka: the same Cartesian path, and a Panda
    (Pinocchio IK, example-robot-data URDF) must reach its 9 waypoints (10 with a scoop's
    sweep; arm links are not simulated; reachability is a check of the verdict)."""
    friction: float = 0.75
    """Sliding friction of hand, table and objects: the middle of the FSR trials'
    U(0.5, 1.0). At 0.85 and above the upright drill, held at the nominal pose with the
    ideal press grasp, slides out of the hand in the lift (docs/results/sim.md)."""
    timing: PhaseTiming = field(default_factory=PhaseTiming)
    """Phase durations and distances."""
    verdict: VerdictParams = field(default_factory=VerdictParams)
    """Verdict thresholds."""
    render: bool = True
    """Render the six-phase strip (offscreen MuJoCo)."""
    render_size: tuple[int, int] = (320, 240)
    """Width, height (pixels) of each strip frame."""
    strip_view: tuple[float, float, float] | None = None
    """None: the strip's camera looks from beside the hand. (azimuth, elevation, fovy) deg: a
    near-orthographic camera at that azimuth and elevation about the target, 28 cm of the
    scene high, up to the lift (end-on views of a lying part: azimuth along its axis)."""
    gravity_test: bool = True
    """Run the six-direction gravity test after the hold."""
    timestep: float = 0.002
    """MuJoCo timestep (s); the contact tuning of REFERENCE.md is for 2 ms."""
    franka_base_xyz_m: tuple[float, float, float] = (-0.55, 0.0, 0.0)
    """mount=franka: position of the Panda's base in the table frame (m)."""
    franka_base_yaw_rad: float = 0.0
    """mount=franka: yaw of the Panda's base about the table's z (rad)."""
    wrist: Literal["library", "rigid", "impedance"] = "library"
    """rigid: the hand base follows its path exactly (a mocap body). impedance: it is pulled
    along the path by a Cartesian spring-damper (``impedance``; stages.hand.model.build_scene),
    as an arm under Cartesian impedance control yields to the contacts of the closing fingers.
    library: the mount the grasp library's placement for this grasp works with
    (stages.hand.library.calibrated_wrist)."""
    impedance: WristImpedance = WristImpedance()
    """The spring-damper of the impedance mount."""
    open_support: bool = True
    """Open (kappa) of a free tool, a bottle: the tool is held in place while the hand turns
    its cap, as the other hand or a clamp holds a bottle (the grasp library's open placement
    was searched so). A standing bottle's friction on the
    table resists a few hundredths of a newton metre, and the hand's twist turned the whole
    bottle: 0 of 10 in every scene, with ground-truth keypoints too (docs/results/sim.md,
    session 32). False: the tool stands free. A valve is fixed by its scene either way."""


@dataclass
class ExecutionResult:
    """Outcome of execute_grasp."""

    verdict: dict
    rollout: Rollout
    channels: list
    strip_png: bytes | None
    seconds: float
    world_from_hand_base: np.ndarray


# The grasp stage's record spells the sextuple g_t, g_f, g_r, g_a (stages/grasp.py).
_RECORD_KEYS = {"g_t": "grasp_type", "g_f": "force", "g_r": "functional_finger", "g_a": "part"}


def normalise_grasp(grasp: dict) -> dict:
    """The grasp dict with the grasp stage's record keys (g_t, g_f, g_r, g_a) mapped to
    grasp_type, force, functional_finger, part (keys already present win)."""
    out = dict(grasp)
    for record_key, key in _RECORD_KEYS.items():
        if key not in out and record_key in out:
            out[key] = out[record_key]
    if "grasp_type" not in out:
        raise ValueError("sim: the grasp has no grasp_type / g_t; pass the grasp stage's record")
    return out


def lying_scoop(grasp: dict) -> ScoopPosture | None:
    """The scoop posture of a hold of a part lying on the table (stages/hand/scoop.py), None
    for every other grasp. A grasp's own ``scoop`` (a posture dict, a calibration probe's)
    replaces the library's; ``scoop: False`` turns it off."""
    grasp = normalise_grasp(grasp)
    if grasp.get("scoop") is False or not is_lying_hold(
            grasp.get("kappa", "hold"), grasp.get("tau"), np.asarray(grasp["R"], float)[:, 2]):
        return None
    if isinstance(grasp.get("scoop"), dict):
        return ScoopPosture.from_dict(grasp["scoop"])
    return scoop_posture(grasp.get("part"))


def grasp_p1(grasp: dict) -> np.ndarray:
    """The functional keypoint p1 [3] of a grasp dict: L13 along the wrist z from T (= p3)."""
    grasp = normalise_grasp(grasp)
    l13 = hand_template(grasp["grasp_type"], grasp.get("functional_finger", "none"))["L13"]
    return np.asarray(grasp["T"], float) + np.asarray(grasp["R"], float)[:, 2] * l13


_FROM_GRASP = object()
"""hand_base_pose's default posture: the grasp's own lying_scoop."""


def hand_base_pose(grasp: dict, posture: ScoopPosture | None | object = _FROM_GRASP
                   ) -> np.ndarray:
    """world_from_hand_base [4, 4] of a grasp dict (R, T, grasp_type or g_t, functional_finger
    or g_r, part or g_a; kappa and tau decide a lying part's scoop). posture: the grasp's
    lying_scoop when the caller has it already (None: no scoop)."""
    grasp = normalise_grasp(grasp)
    if posture is _FROM_GRASP:
        posture = lying_scoop(grasp)
    if posture is not None:  # the part's axis is the wrist x (the local frame's y)
        return scoop_hand_pose(grasp_p1(grasp), np.asarray(grasp["R"], float)[:, 0], posture)
    world_from_wrist = np.eye(4)
    world_from_wrist[:3, :3] = np.asarray(grasp["R"], float)
    world_from_wrist[:3, 3] = np.asarray(grasp["T"], float)
    return world_from_wrist @ wrist_from_hand_base(grasp["grasp_type"],
                                                   grasp.get("functional_finger", "none"),
                                                   grasp.get("part"))


def _franka_reachability(waypoints: list[np.ndarray], base_xyz: tuple, base_yaw: float) -> dict:
    """Pinocchio IK of the Panda (hand on its flange) at each hand-base waypoint [4, 4]."""
    from stages.grasping.reachability import IkParams, solve_ik

    mount = np.eye(4)
    mount[:3, :3] = np.diag([1.0, -1.0, -1.0])  # hand fingers (-z) along the flange's +z
    base = np.eye(4)
    c, s = np.cos(base_yaw), np.sin(base_yaw)
    base[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    base[:3, 3] = base_xyz
    params = replace(IkParams(), flange_from_wrist=tuple(map(tuple, mount)),
                     table_from_base=tuple(map(tuple, base)))
    sols = [solve_ik(w, params) for w in waypoints]
    return {"reachable": all(s.reachable for s in sols),
            "residual_m": max(float(s.residual_m) for s in sols),
            "residual_rad": max(float(s.residual_rad) for s in sols),
            "q": [s.q.tolist() for s in sols]}


def execute_grasp(scene_objects: list[dict], target: str, grasp: dict,
                  params: SimExecParams = SimExecParams(), *,
                  add_object: AddObject | None = None) -> ExecutionResult:
    """Simulate the grasp on ``target`` among ``scene_objects`` ({name, world_from_object}).

    grasp: the grasp stage's record (or the same keys spelt out); its optional J, F and
    preshape [6] (rad, N, rad) replace the grasp library's.
    add_object: the object builder (default stages.scene.objects.add_object).
    """
    start = time.perf_counter()
    grasp = normalise_grasp(grasp)
    names = [o["name"] for o in scene_objects]
    if target not in names:
        raise ValueError(f"sim: target {target!r} is not in the scene objects {names}")
    target_obj = scene_objects[names.index(target)]
    target = target_obj.get("prefix") or target
    g_t, g_r = grasp["grasp_type"], grasp.get("functional_finger", "none")
    kappa = grasp.get("kappa", "hold")
    supported = kappa == "open" and params.open_support and not target_obj.get("fixed", False)
    if supported:                      # held by a stand-in for the other hand
        scene_objects = [dict(o, fixed=True) if o is target_obj else o for o in scene_objects]
    J, F, plan = f2f(g_t, grasp.get("force", "strong"), g_r, grasp.get("part"))
    preshape, tighten_delta, sweep = plan["preshape"], plan["tighten_delta"], None
    posture = lying_scoop(grasp)
    if posture is not None:
        J, F, preshape = (np.asarray(v, float) for v in (posture.targets, posture.force_n,
                                                         posture.preshape))
        tighten_delta, sweep = scoop_tighten_delta(posture), np.asarray(posture.sweep_m, float)
    if grasp.get("J") is not None:
        J = np.asarray(grasp["J"], float)
    if grasp.get("F") is not None:
        F = np.asarray(grasp["F"], float)
    if grasp.get("preshape") is not None:  # a calibration probe's own pre-grasp posture
        preshape = np.asarray(grasp["preshape"], float)
    mount = params.wrist if params.wrist != "library" else calibrated_wrist(
        g_t, grasp.get("part"), scoop=posture is not None)
    scene = build_scene(scene_objects, friction=params.friction, add_object=add_object,
                        timestep=params.timestep,
                        wrist=params.impedance if mount == "impedance" else None)
    obj = scene.objects[target]
    part = grasp.get("part")
    functional_part = part if part in obj["joints"] else None
    if functional_part is None and kappa in ("press", "click", "open") and len(obj["joints"]) == 1:
        functional_part = next(iter(obj["joints"]))  # the tool's only moving part
    hand_pose = hand_base_pose(grasp, posture)
    approach = np.asarray(grasp["R"], float) @ approach_in_wrist(
        grasp["grasp_type"], grasp.get("functional_finger", "none"), grasp.get("part"))
    press = plan["press_targets"] if kappa in ("press", "click") else np.full(6, np.nan)
    twist = plan["twist_rad"] if kappa == "open" else 0.0
    exec_plan = GraspPlan(
        world_from_hand_base=hand_pose, approach_world=approach, preshape=preshape,
        targets=J, tighten_delta=tighten_delta, press_targets=press,
        force_limits_n=F, tighten=not plan["tool_use"], twist_rad=twist,
        twist_point=np.asarray(grasp["T"], float), sweep_hand_m=sweep)
    reach = None
    if params.mount == "franka":
        # The hand follows the same straight Cartesian path; the arm must reach every waypoint.
        waypoints = []
        for u in np.linspace(0.0, 1.0, 5):
            pose = hand_pose.copy()
            pose[:3, 3] -= approach * params.timing.pregrasp_offset_m * (1 - u)
            waypoints.append(pose)
        closed = hand_pose.copy()  # where the close ends: a scoop's sweep moves the hand
        if sweep is not None:
            closed[:3, 3] += hand_pose[:3, :3] @ sweep
            waypoints.append(closed.copy())
        for u in np.linspace(0.25, 1.0, 4):
            pose = closed.copy()
            pose[2, 3] += params.timing.lift_m * u
            waypoints.append(pose)
        reach = _franka_reachability(waypoints, params.franka_base_xyz_m,
                                     params.franka_base_yaw_rad)
    snap = None
    if params.render:
        from stages.hand.render import Snapshotter, look_at_camera

        if params.strip_view is not None:
            scene.model.vis.global_.fovy = params.strip_view[2]
        shooter = Snapshotter(scene.model, *params.render_size)
        centre = scene.data.xpos[obj["body"]].copy()
        side = hand_pose[:3, 3] - centre
        # From the side opposite the hand base, turned 40 deg: fingers and functional part.
        azimuth = float(np.degrees(np.arctan2(side[1], side[0]))) + 40.0
        lookat = 0.5 * (centre + hand_pose[:3, 3])
        lookat[2] = hand_pose[2, 3] + 0.5 * params.timing.lift_m - 0.04  # grasp height, mid-lift
        camera = look_at_camera(lookat, 0.6, azimuth, -18.0)
        if params.strip_view is not None:
            # a near-orthographic view: far away through a narrow field of view
            view_azimuth, view_elevation, view_fovy = params.strip_view
            camera = look_at_camera(centre + [0.0, 0.0, 0.11], 0.14 / np.tan(
                np.radians(view_fovy) / 2), view_azimuth, view_elevation)
        snap = lambda data: shooter.frame(data, camera)  # noqa: E731
    timing = params.timing
    # A cap or valve is turned in place, and a surface tool (mouse, switch) is clicked where it
    # lies: no lift, the hand keeps its grip (or its press) through lift and hold.
    in_place = kappa == "open" or (kappa == "click" and grasp.get("tau") == "surface")
    if in_place:
        timing = replace(timing, lift_m=0.0)
    rollout = run_phases(scene, exec_plan, target, timing, functional_part, snap)
    direction = None
    if kappa == "open" and functional_part is not None and twist:
        # the twist turns the hand about the approach axis: the joint follows with the sign
        # of its axis along the approach (the joint's world axis at the end of the rollout)
        joint_axis = scene.data.xaxis[obj["joints"][functional_part]]
        direction = float(np.sign(twist) * np.sign(joint_axis @ approach)) or None
    gravity = None
    if params.gravity_test and not in_place:  # nothing is lifted: no hand-object pair to turn
        gravity = gravity_test(scene, target, params.verdict)
    frange = None
    if functional_part is not None:
        frange = tuple(float(v) for v in scene.model.jnt_range[obj["joints"][functional_part]])
    verdict = judge(rollout, kappa, frange, gravity, params.verdict, open_direction=direction,
                    in_place=in_place and kappa != "open",
                    diverged=int(scene.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number))
    verdict["functional_part"] = functional_part
    if reach is not None:
        verdict["checks"]["reachable"] = reach["reachable"]
        verdict["ik_residual_m"] = round(reach["residual_m"], 5)
        verdict["success"] = bool(verdict["success"] and reach["reachable"])
    strip = None
    if params.render:
        from stages.hand.render import strip_png

        strip = strip_png([rollout.frames[p] for p in STRIP_PHASES], list(STRIP_PHASES))
        shooter.close()
    from stages.hand.mcap_log import rollout_channels

    channels = rollout_channels(rollout, target)
    seconds = time.perf_counter() - start
    verdict["sim_seconds"] = round(seconds, 3)
    verdict["wrist"] = mount
    verdict["supported"] = supported
    return ExecutionResult(verdict=verdict, rollout=rollout, channels=channels,
                           strip_png=strip, seconds=seconds, world_from_hand_base=hand_pose)


def jitter_pose(world_from_object: np.ndarray, rng: np.random.Generator, xy_m: float,
                yaw_deg: float) -> np.ndarray:
    """The object pose moved by U(-xy_m, xy_m) in x, y and turned by U(-yaw, yaw) about z."""
    a = np.radians(rng.uniform(-yaw_deg, yaw_deg))
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    out = np.asarray(world_from_object, float).copy()
    out[:3, :3] = rot @ out[:3, :3]
    out[:2, 3] += rng.uniform(-xy_m, xy_m, 2)
    return out


def evaluate_fsr(scene_objects: list[dict], target: str, grasp: dict, *, trials: int = 20,
                 seed: int = 0, xy_jitter_m: float = 0.005, yaw_jitter_deg: float = 5.0,
                 friction_range: tuple[float, float] = (0.5, 1.0),
                 params: SimExecParams = SimExecParams(render=False),
                 add_object: AddObject | None = None) -> dict:
    """Functional success rate of one grasp over randomised trials.

    Each trial jitters the target object's pose (x, y by U(+-xy_jitter_m), yaw by
    U(+-yaw_jitter_deg) about its own origin) while the grasp stays fixed, and draws the
    friction from U(friction_range). Returns {"fsr", "hold_rate", "trials", "successes",
    "hold_tilt_deg_median" (over the held trials; None when none held), "per_trial":
    [verdict...]}.
    """
    rng = np.random.default_rng(seed)
    verdicts = []
    for _ in range(trials):
        objs = [dict(o) for o in scene_objects]
        for o in objs:
            if o["name"] == target:
                o["world_from_object"] = jitter_pose(o["world_from_object"], rng, xy_jitter_m,
                                                     yaw_jitter_deg)
        trial_params = replace(params, friction=float(rng.uniform(*friction_range)),
                               render=False)
        verdicts.append(execute_grasp(objs, target, grasp, trial_params,
                                      add_object=add_object).verdict)
    successes = sum(v["success"] for v in verdicts)
    held = sum(v["checks"]["held_2s"] for v in verdicts)
    tilts = [v["hold_tilt_deg"] for v in verdicts if v["checks"]["held_2s"]]
    return {"fsr": successes / trials, "hold_rate": held / trials, "trials": trials,
            "successes": successes,
            "hold_tilt_deg_median": float(np.median(tilts)) if tilts else None,
            "per_trial": verdicts}
