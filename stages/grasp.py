"""The grasp stage (KGT3D+): wrist pose from p1, p2, p3, joint targets and forces from F2F,
and the Panda's reachability of the pre-grasp and grasp poses.

    z = (p1 - p3)/|p1 - p3|, y = ((p2 - p3) x z)/|...|, x = y x z; R = [x y z], T = p3
    world_from_wrist = world_from_template @ template_from_wrist(g_t)   (identity in stages.hand)
    world_from_hand_base = world_from_wrist @ wrist_from_hand_base(g_t, g_r, g_a)  (the arm's target)
    J, F, plan = stages.hand.f2f(g_t, g_f, g_r, g_a)
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pipeline.api import Artifact, Output, StageInputError, stage
from stages.grasping.kgt3d import template_from_hand_base, template_pose
from stages.grasping.reachability import IkParams, solve_ik


@dataclass(frozen=True)
class GraspParams:
    """Config section `grasp`."""

    pregrasp_offset_m: float = 0.10
    """Pre-grasp wrist pose: backed off along the approach axis (-z) by this much, metres."""
    check_reachability: bool = True
    """Solve the Panda's IK to the pre-grasp and grasp poses (False: floating hand only)."""
    base_xyz_m: tuple[float, float, float] = (-0.55, 0.0, 0.0)
    """Position of the Panda's base in the table frame, metres."""
    base_yaw_rad: float = 0.0
    """Yaw of the Panda's base about table z, radians."""
    mount_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Origin of the hand's base frame in the panda_hand flange frame, metres."""
    mount_rpy_rad: tuple[float, float, float] = (math.pi, 0.0, 0.0)
    """Orientation of the hand's base frame in the flange frame (roll, pitch, yaw), radians:
    the default turns the hand's fingers (its base -z) along the flange's +z."""
    ik_iterations: int = 200
    """Damped least-squares iterations per IK start."""
    ik_restarts: int = 4
    """Extra random IK starts (fixed seed) after the home posture."""
    position_tol_m: float = 0.002
    """IK position residual under which a pose counts as reachable, metres."""
    rotation_tol_rad: float = 0.02
    """IK rotation residual under which a pose counts as reachable, radians."""

    def ik(self) -> IkParams:
        return IkParams(table_from_base=_pose(self.base_xyz_m, (0.0, 0.0, self.base_yaw_rad)),
                        flange_from_wrist=_pose(self.mount_xyz_m, self.mount_rpy_rad),
                        iterations=self.ik_iterations, restarts=self.ik_restarts,
                        position_tol_m=self.position_tol_m, rotation_tol_rad=self.rotation_tol_rad)


def _pose(xyz, rpy) -> tuple:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rot = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                    [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                    [-sp, cp * sr, cp * cr]])
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, xyz
    return tuple(map(tuple, pose))


def template_from_wrist(raw_template: dict) -> tuple[np.ndarray, str]:
    """The hand-frame offset of a template dict from stages.hand, and where it came from.

    Accepted keys: ``template_from_wrist`` / ``template_from_hand_base`` (4x4), or
    ``points_hand_base`` ([3, 3]: p1, p2, p3 measured in the hand's base frame).
    """
    for key in ("template_from_wrist", "template_from_hand_base"):
        if key in raw_template:
            return np.asarray(raw_template[key], dtype=np.float64), key
    if "points_hand_base" in raw_template:
        pts = np.asarray(raw_template["points_hand_base"], dtype=np.float64)
        return template_from_hand_base(pts[0], pts[1], pts[2]), "points_hand_base"
    return np.eye(4), "identity"


def _jsonable(value):
    if dataclasses.is_dataclass(value):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None                                  # JSON has no NaN: "not commanded"
    return value


def _ik_record(result) -> dict:
    return {"reachable": result.reachable, "residual_m": result.residual_m,
            "residual_rad": result.residual_rad, "q": result.q.tolist()}


@stage(inputs=("frame", "klp"), params=GraspParams)
def grasp(frame: Artifact, klp: Artifact, params: GraspParams) -> Output:
    from stages.hand import f2f, hand_template, wrist_from_hand_base
    from stages.hand.execute import lying_scoop
    from stages.hand.scoop import scoop_hand_pose

    g_t, g_f, g_r = klp.record["g_t"], klp.record["g_f"], klp.record["g_r"]
    g_a = klp.record.get("g_a")
    p1, p2, p3 = (np.asarray(frame.arrays[k], dtype=np.float64) for k in ("p1", "p2", "p3"))
    try:
        world_from_template = template_pose(p1, p2, p3)
    except ValueError as exc:
        raise StageInputError(f"grasp: {exc}; check the frame stage's keypoints") from None
    try:
        template = dict(hand_template(g_t, g_r))
        # the functional part selects a part-specific calibration where one exists (spray trigger)
        joints, forces, plan = f2f(g_t, g_f, g_r, g_a)
        wrist_from_hand = np.asarray(wrist_from_hand_base(g_t, g_r, g_a), dtype=np.float64)
    except (KeyError, ValueError) as exc:
        raise StageInputError(f"grasp: no grasp-library entry for g_t={g_t!r}, g_r={g_r!r}, "
                              f"g_f={g_f!r} ({exc}); fix the sextuple or data/grasps") from None
    offset, offset_source = template_from_wrist(template)
    world_from_wrist = world_from_template @ offset
    # the arm carries the hand by its base: world_from_hand_base = wrist @ wrist_from_hand_base
    world_from_hand = world_from_wrist @ wrist_from_hand
    # a part lying on the table is scooped: its own hand pose and joint targets (scoop.py)
    scoop = lying_scoop({"R": world_from_wrist[:3, :3], "T": world_from_wrist[:3, 3],
                         "g_t": g_t, "g_r": g_r, "g_a": g_a, "kappa": klp.record["kappa"],
                         "tau": klp.record["tau"]})
    if scoop is not None:
        world_from_hand = scoop_hand_pose(p1, world_from_wrist[:3, 0], scoop)
        joints, forces = np.asarray(scoop.targets), np.asarray(scoop.force_n)
    approach = world_from_template[:3, 2]
    pregrasp_hand = world_from_hand.copy()
    pregrasp_hand[:3, 3] -= params.pregrasp_offset_m * approach
    pregrasp = world_from_wrist.copy()
    pregrasp[:3, 3] -= params.pregrasp_offset_m * approach
    ik: dict = {"checked": params.check_reachability}
    if params.check_reachability:
        grasp_ik = solve_ik(world_from_hand, params.ik())
        pre_ik = solve_ik(pregrasp_hand, params.ik())
        ik.update(reachable=bool(grasp_ik.reachable and pre_ik.reachable),
                  residual_m=max(grasp_ik.residual_m, pre_ik.residual_m),
                  q=grasp_ik.q.tolist(), grasp=_ik_record(grasp_ik), pregrasp=_ik_record(pre_ik))
    record = {
        "R": world_from_wrist[:3, :3].tolist(), "T": world_from_wrist[:3, 3].tolist(),
        "world_from_wrist": world_from_wrist.tolist(), "world_from_pregrasp": pregrasp.tolist(),
        "world_from_hand_base": world_from_hand.tolist(),
        "approach": approach.tolist(), "wrist_offset": offset_source,
        "g_t": g_t, "g_f": g_f, "g_r": g_r,
        "kappa": klp.record["kappa"], "tau": klp.record["tau"], "g_a": klp.record["g_a"],
        "J": np.asarray(joints, dtype=np.float64).tolist(),
        "F": np.asarray(forces, dtype=np.float64).tolist(),
        "plan": _jsonable(plan), "ik": ik,
        "scoop": None if scoop is None else scoop.as_dict(),
        "p1": p1.tolist(), "p2": p2.tolist(), "p3": p3.tolist(),
    }
    arrays = {"world_from_wrist": world_from_wrist, "world_from_pregrasp": pregrasp,
              "world_from_hand_base": world_from_hand}
    return Output(arrays=arrays, record=record)
