"""sim: execute the grasp stage's functional grasp in MuJoCo and judge it.

The scene is the capture's objects at their ground-truth poses (capture.record["objects"],
table frame) with their functional sub-bodies; the hand is the Inspire-like hand of
data/hand/ on a floating mocap base or a Franka path (sim.mount). Heavy code: stages/hand/.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

from pipeline.api import Artifact, Output, StageInputError, stage


@dataclass(frozen=True)
class SimParams:
    """Config section `sim`."""

    mount: Literal["floating", "franka"] = "floating"
    """floating: mocap hand base; franka: the same path, and a Panda (Pinocchio IK) with the
    hand on its flange must reach each of its waypoints (a check of the verdict)."""
    franka_base_xyz_m: tuple[float, float, float] = (-0.55, 0.0, 0.0)
    """mount=franka: the Panda's base in the table frame, metres."""
    franka_base_yaw_rad: float = 0.0
    """mount=franka: the Panda base's yaw about table z, radians."""
    wrist: Literal["library", "rigid", "impedance"] = "library"
    """rigid: the hand base follows its path exactly (a mocap body; a path below the table top
    goes through it, which the verdict's table check fails); impedance: an arm's Cartesian
    impedance (2000 N/m, 20 N m/rad, stages.hand.model.WristImpedance) pulls it along, and
    contacts push it off; library: each grasp with the mount its library placement works with
    (data/grasps/library.yaml `wrist`; docs/results/sim.md, session 30)."""
    seed: int = 0
    """Seed of anything random in the execution (the rollout itself is deterministic)."""
    timestep: float = 0.002
    """MuJoCo timestep, seconds (contacts are tuned for 2 ms)."""
    friction: float = 0.75
    """Sliding friction of hand, table and object geoms: the middle of the FSR trials'
    U(0.5, 1.0). At 0.85 and above the upright drill, held at the nominal pose with the
    ideal press grasp, slides out of the hand in the lift (docs/results/sim.md)."""
    hold_s: float = 2.0
    """Duration of the hold check, seconds."""
    lift_m: float = 0.15
    """Lift height of the hand, metres (the hold check needs >= 0.10 m of object rise)."""
    pregrasp_offset_m: float = 0.10
    """Pre-grasp distance back along the approach axis, metres."""
    gravity_test: bool = True
    """Apply gravity from six directions after the hold (DexGraspNet protocol: the lifted one,
    its reverse and the four orthogonal to it)."""
    render: bool = True
    """Render the six-phase strip phases.png."""
    open_support: bool = True
    """Open of a free tool (a bottle): the tool is held in place while the hand turns the
    cap, as the other hand or a clamp would (stages.hand.execute.SimExecParams.open_support;
    the record's `supported`); False: the tool stands free and turns with the cap."""


@stage(inputs=("capture", "klp", "grasp"), params=SimParams,
       outputs=("record", "files", "logs"))
def sim(capture: Artifact, klp: Artifact, grasp: Artifact, params: SimParams) -> Output:
    from stages.hand.execute import SimExecParams, execute_grasp
    from stages.hand.phases import PhaseTiming

    objects = capture.record.get("objects") or []
    if not objects:
        raise StageInputError("sim: the capture has no object poses (a real capture?); the "
                              "simulated execution needs a synthetic scene")
    tool = klp.record.get("tool")
    names = [o["name"] for o in objects]
    if tool not in names:
        raise StageInputError(f"sim: tool {tool!r} is not in the scene (objects: {names}); "
                              f"fix the instruction or the scene")
    g = grasp.record
    for key in ("R", "T", "g_t"):
        if key not in g:
            raise StageInputError(f"sim: the grasp record has no {key!r}; rerun the grasp stage")
    request = {"R": g["R"], "T": g["T"], "grasp_type": g["g_t"], "force": g.get("g_f", "strong"),
               "functional_finger": g.get("g_r", "none"),
               "kappa": g.get("kappa", klp.record.get("kappa", "hold")),
               "part": g.get("g_a", klp.record.get("g_a")),
               "tau": g.get("tau", klp.record.get("tau")), "J": g.get("J"), "F": g.get("F"),
               "scoop": g.get("scoop")}
    exec_params = SimExecParams(
        mount=params.mount, friction=params.friction, render=params.render,
        gravity_test=params.gravity_test, timestep=params.timestep,
        franka_base_xyz_m=tuple(params.franka_base_xyz_m),
        franka_base_yaw_rad=params.franka_base_yaw_rad,
        wrist=params.wrist, open_support=params.open_support,
        timing=replace(PhaseTiming(), hold_s=params.hold_s, lift_m=params.lift_m,
                       pregrasp_offset_m=params.pregrasp_offset_m))
    scene = [{"name": o["name"], "prefix": o.get("prefix"), "scale": o.get("scale"),
              "fixed": bool(o.get("fixed", False)), "world_from_object": o["world_from_object"]}
             for o in objects]
    result = execute_grasp(scene, tool, request, exec_params)
    record = {**result.verdict, "tool": tool, "grasp_type": request["grasp_type"],
              "mount": params.mount,
              "world_from_hand_base": result.world_from_hand_base.tolist()}
    files = {"phases.png": result.strip_png} if result.strip_png else {}
    return Output(record=record, files=files, logs={"rollout.mcap": result.channels})
