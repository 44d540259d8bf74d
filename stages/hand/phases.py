"""The execution phases of a functional grasp (paper Fig. 6) on a compiled SimScene.

pre-grasp (hand open, backed off along the approach axis) -> approach (slide along it) ->
coarse grasp (close to g_t's joint targets) -> tighten (non-functional fingers, skipped for
tool-use grasps) -> functional action (press / twist) -> lift -> hold (then gravity from six
directions, evaluated in stages.hand.verdicts).

``run_phases`` steps the simulation and records, per control step, what the verdicts and logs
need; it decides nothing about success itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from stages.hand.model import (SimScene, body_pose, fingertip_force_to_torque, set_hand_pose,
                               step_scene)

PHASES = ("pre-grasp", "approach", "coarse grasp", "tighten", "functional", "lift", "hold")


@dataclass(frozen=True)
class PhaseTiming:
    """Durations (s) of the phases and distances (m) of the motions."""

    settle_s: float = 0.3
    """Pre-grasp: time for the object to settle and the hand to pre-shape."""
    approach_s: float = 0.5
    """Approach: slide from the pre-grasp offset to the grasp pose."""
    pregrasp_offset_m: float = 0.10
    """Pre-grasp distance back along the approach axis."""
    close_s: float = 0.8
    """Coarse grasp: ramp and hold the joint targets."""
    tighten_s: float = 0.3
    """Tighten: extra flexion of the non-functional fingers."""
    functional_s: float = 0.6
    """Functional action: the functional finger's press motion."""
    lift_s: float = 0.8
    """Lift: raise the hand by lift_m."""
    lift_m: float = 0.15
    """Lift height of the hand (m)."""
    hold_s: float = 2.0
    """Hold: keep still (the 2 s hold check)."""
    record_every: int = 10
    """Record one sample every this many 2 ms steps."""


@dataclass
class Rollout:
    """What happened, sampled every ``record_every`` steps (S samples).

    time_s [S]; phase [S] index into PHASES; qpos_hand [S, 12] rad; ctrl [S, 6] rad;
    object_pose [S, 4, 4] (world_from_object); hand_pose [S, 4, 4] (world_from_hand_base);
    functional_q [S] (m or rad, NaN without a functional joint); contact_force [S, 6]
    (normal force N per hand part: thumb, index, middle, ring, little, palm, summed);
    penetration_m [S] (deepest hand-object penetration); table_penetration_m [S] (deepest
    hand-table penetration: centimetres when a rigid hand base is driven into the table);
    frames: phase -> rgb of its last step.
    """

    time_s: list = field(default_factory=list)
    phase: list = field(default_factory=list)
    qpos_hand: list = field(default_factory=list)
    ctrl: list = field(default_factory=list)
    object_pose: list = field(default_factory=list)
    hand_pose: list = field(default_factory=list)
    functional_q: list = field(default_factory=list)
    contact_force: list = field(default_factory=list)
    penetration_m: list = field(default_factory=list)
    table_penetration_m: list = field(default_factory=list)
    phase_end_index: dict = field(default_factory=dict)
    frames: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(getattr(self, k)) for k in (
            "time_s", "phase", "qpos_hand", "ctrl", "object_pose", "hand_pose", "functional_q",
            "contact_force", "penetration_m", "table_penetration_m")}


_PART_OF_BODY_PREFIX = (("r_thumb", 0), ("r_index", 1), ("r_middle", 2), ("r_ring", 3),
                        ("r_pinky", 4), ("r_palm", 5))


@dataclass(frozen=True)
class GraspPlan:
    """One grasp as the executor needs it.

    world_from_hand_base [4, 4]; approach_world [3] unit (direction the hand moves in);
    preshape [6], targets [6], tighten_delta [6], press_targets [6] rad (actuator order of
    stages.hand.model.ACTUATOR_NAMES); force_limits_n [6] fingertip N.
    """

    world_from_hand_base: np.ndarray
    approach_world: np.ndarray
    preshape: np.ndarray
    targets: np.ndarray
    tighten_delta: np.ndarray
    press_targets: np.ndarray
    force_limits_n: np.ndarray
    tighten: bool = True
    twist_rad: float = 0.0
    """Functional wrist twist (open): rotation of the hand about the approach axis through
    ``twist_point`` (world, m)."""
    twist_point: np.ndarray | None = None
    sweep_hand_m: np.ndarray | None = None
    """Sweep of the coarse grasp [3] (m, hand base frame): the hand moves by this while the
    fingers close, with the same ramp, and the later phases start where it ends (the table
    scoop of a lying part, stages/hand/scoop.py: the thumb runs along the table under it)."""


def _hand_part_table(scene: SimScene) -> np.ndarray:
    part = np.full(scene.model.ngeom, -1)
    for g in scene.hand_geom_ids:
        name = scene.model.body(scene.model.geom_bodyid[g]).name
        for prefix, k in _PART_OF_BODY_PREFIX:
            if name.startswith(prefix):
                part[g] = k
    return part


def run_phases(scene: SimScene, plan: GraspPlan, target: str, timing: PhaseTiming = PhaseTiming(),
               functional_part: str | None = None, snapshot=None) -> Rollout:
    """Step ``scene`` through all phases for the object ``target``.

    snapshot: optional callable(data) -> rgb, called at the end of each phase.
    """
    m, d = scene.model, scene.data
    obj = scene.objects[target]
    body = obj["body"]
    fjoint = obj["joints"].get(functional_part) if functional_part else None
    fadr = m.jnt_qposadr[fjoint] if fjoint is not None else None
    hand_part = _hand_part_table(scene)
    dt = m.opt.timestep
    out = Rollout()
    torque = fingertip_force_to_torque(plan.force_limits_n)
    for k, a in enumerate(scene.actuator_ids):
        m.actuator_forcerange[a] = [-torque[k], torque[k]]
    approach = plan.approach_world / np.linalg.norm(plan.approach_world)
    grasp_pose = plan.world_from_hand_base.copy()
    step_count = [0]
    hand_body = m.body("hand_base").id
    hand_qpos = scene.hand_qpos if scene.hand_qpos is not None else slice(0, 12)

    def record(phase_index: int) -> None:
        pen, table_pen, forces = 0.0, 0.0, np.zeros(6)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom1, c.geom2
            hp = hand_part[g1] if hand_part[g1] >= 0 else hand_part[g2]
            other = g2 if hand_part[g1] >= 0 else g1
            if hp >= 0 and other == scene.table_geom_id:
                table_pen = max(table_pen, -c.dist)
            if hp < 0 or m.geom_bodyid[other] == 0 or hand_part[other] >= 0:
                continue
            pen = max(pen, -c.dist)
            mujoco.mj_contactForce(m, d, i, f6)
            forces[hp] += abs(f6[0])
        out.time_s.append(d.time)
        out.phase.append(phase_index)
        out.qpos_hand.append(d.qpos[hand_qpos].copy())
        out.ctrl.append(d.ctrl[scene.actuator_ids].copy())
        out.object_pose.append(body_pose(m, d, body))
        out.hand_pose.append(body_pose(m, d, hand_body))  # where the hand is, not its target
        out.functional_q.append(float(d.qpos[fadr]) if fadr is not None else np.nan)
        out.contact_force.append(forces)
        out.penetration_m.append(pen)
        out.table_penetration_m.append(table_pen)

    def step(phase_index: int, n: int, hand_pose_at=None, ctrl_at=None) -> None:
        for i in range(n):
            u = (i + 1) / n
            if hand_pose_at is not None:
                set_hand_pose(scene, hand_pose_at(u))
            if ctrl_at is not None:
                d.ctrl[scene.actuator_ids] = ctrl_at(u)
            step_scene(scene)
            step_count[0] += 1
            if step_count[0] % timing.record_every == 0:
                record(phase_index)
        out.phase_end_index[PHASES[phase_index]] = len(out.time_s) - 1
        if snapshot is not None:
            out.frames[PHASES[phase_index]] = snapshot(d)

    def offset_pose(dist: float) -> np.ndarray:
        pose = grasp_pose.copy()
        pose[:3, 3] -= approach * dist
        return pose

    def ramp(a: np.ndarray, b: np.ndarray, frac: float = 0.6):
        return lambda u: a + (b - a) * min(1.0, u / frac)

    n = lambda seconds: max(1, int(round(seconds / dt)))  # noqa: E731
    set_hand_pose(scene, offset_pose(timing.pregrasp_offset_m), teleport=True)
    d.ctrl[scene.actuator_ids] = plan.preshape
    mujoco.mj_forward(m, d)
    step(0, n(timing.settle_s))
    # Approach: slide in along the approach axis over 80 % of the phase, then settle.
    step(1, n(timing.approach_s), hand_pose_at=lambda u: offset_pose(
        timing.pregrasp_offset_m * (1 - min(1.0, u / 0.8))))
    if plan.sweep_hand_m is not None:
        shift_world = grasp_pose[:3, :3] @ np.asarray(plan.sweep_hand_m, float)
        start_pose = grasp_pose.copy()

        def swept(u: float) -> np.ndarray:
            pose = start_pose.copy()
            pose[:3, 3] += shift_world * min(1.0, u / 0.5)
            return pose

        step(2, n(timing.close_s), hand_pose_at=swept,
             ctrl_at=ramp(plan.preshape, plan.targets, 0.5))
        grasp_pose = swept(1.0)
    else:
        step(2, n(timing.close_s), ctrl_at=ramp(plan.preshape, plan.targets, 0.5))
    tightened = plan.targets + (plan.tighten_delta if plan.tighten else 0.0)
    step(3, n(timing.tighten_s), ctrl_at=ramp(plan.targets, tightened))
    pressed = np.where(np.isnan(plan.press_targets), tightened, plan.press_targets)
    twisted = grasp_pose
    if plan.twist_rad:
        centre = plan.twist_point if plan.twist_point is not None else grasp_pose[:3, 3]
        twist_at = lambda u: _twisted(grasp_pose, approach, centre,  # noqa: E731
                                      plan.twist_rad * min(1.0, u / 0.8))
        step(4, n(timing.functional_s), hand_pose_at=twist_at, ctrl_at=ramp(tightened, pressed, 0.5))
        twisted = twist_at(1.0)
    else:
        step(4, n(timing.functional_s), ctrl_at=ramp(tightened, pressed, 0.5))
    step(5, n(timing.lift_s),
         hand_pose_at=lambda u: _lifted(twisted, timing.lift_m * min(1.0, u / 0.8)))
    step(6, n(timing.hold_s))
    return out


def _twisted(pose: np.ndarray, axis: np.ndarray, centre: np.ndarray, angle: float) -> np.ndarray:
    """pose rotated by angle (rad) about the world line through centre along axis."""
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rot = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    out = pose.copy()
    out[:3, :3] = rot @ pose[:3, :3]
    out[:3, 3] = centre + rot @ (pose[:3, 3] - centre)
    return out


def _lifted(pose: np.ndarray, dz: float) -> np.ndarray:
    out = pose.copy()
    out[2, 3] += dz
    return out
