"""Verdicts of an executed grasp, computed from a Rollout (stages.hand.phases).

hold:  the object rose >= 10 cm and stayed within 1 cm of its grasp pose relative to the hand
       for the whole hold phase (2 s) without sinking more than 1 cm into the hand (contact
       penetration), then stayed in the hand under gravity from six
       directions: the lifted one, its reverse and the four orthogonal to it (DexGraspNet's
       identity, z pi, z +-pi/2, x +-pi/2 test rotations, see gravity_directions).
press/click: the functional joint travelled >= 50 % of its range beyond its rest value while
       the object was held; a click on a surface tool (a mouse, a switch) is made in place:
       the object stays on the table within 1 cm of where the coarse grasp left it instead.
open:  the cap or valve joint turned >= 30 deg by the twist (from its start, in the twist's
       direction, and stayed turned); no lift needed.
Every kind: the hand never went more than 1 cm into the table (table_clear), and the
       simulation stayed stable (stable: no reset for diverging accelerations, the object
       never more than 1 m from where it started).
Also: penetration depth (deepest hand-object contact, m), slip (object drift in the hand
during the hold, m) and hold tilt (deg: how far the object's initially vertical direction
leans while held; a bottle tipped into the palm passes the hold and shows here).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from stages.hand.model import SimScene, body_pose, step_scene
from stages.hand.phases import PHASES, Rollout


@dataclass(frozen=True)
class VerdictParams:
    """Thresholds of the checks."""

    lift_min_m: float = 0.10
    """Minimum rise of the object (m)."""
    hold_tolerance_m: float = 0.01
    """Maximum drift of the object relative to the hand during the hold (m)."""
    hold_max_penetration_m: float = 0.01
    """Deepest hand-object penetration allowed while held (m): a "hold" that squeezes the
    object centimetres into the palm (soft contacts allow it, a hand cannot) is no hold."""
    press_fraction: float = 0.5
    """Minimum functional-joint travel as a fraction of its range (press/click)."""
    open_min_deg: float = 30.0
    """Minimum cap/valve rotation (deg)."""
    max_table_penetration_m: float | None = 0.01
    """Deepest hand-table penetration allowed at any time (m); None: not judged. A rigid
    (mocap) hand base driven below the table top goes through it (the mouse click's library
    placement reached 32 mm): a success that needs that is no success on a real table."""
    max_excursion_m: float = 1.0
    """Farthest the object may get from where it started (m) for the rollout to count: the
    lift is 15 cm, so beyond this the simulation ran away (a calibration probe's 31 g knife
    "rose" 185 m) and proves nothing either way."""
    gravity_steps: int = 100
    """Steps per gravity direction (DexGraspNet uses 100)."""
    gravity_tolerance_m: float = 0.02
    """Maximum object drift relative to the hand after each gravity direction (m)."""


def _hand_from_object(rollout: Rollout, index: int) -> np.ndarray:
    return np.linalg.inv(rollout.hand_pose[index]) @ rollout.object_pose[index]


GRAVITY_TESTS = {"identity": ("z", 0.0), "z_pi": ("z", np.pi), "z_+pi/2": ("z", np.pi / 2),
                 "z_-pi/2": ("z", -np.pi / 2), "x_+pi/2": ("x", np.pi / 2),
                 "x_-pi/2": ("x", -np.pi / 2)}
"""DexGraspNet's six test rotations of the hand-object pair (grasp_generation/utils/
isaac_validator.py), named by their axis and angle. There gravity points along the pair's -y,
so these give gravity along -y, +y, +-x and +-z of the pair."""


def gravity_directions(g_hand: np.ndarray) -> dict[str, np.ndarray]:
    """The six gravity vectors of the test, in the hand base frame (m/s^2), for the gravity
    g_hand [3] the grasp was lifted against (hand base frame).

    DexGraspNet's rotations about z and x only span six directions because its gravity lies
    along -y. Here the lifted gravity may lie along any hand axis (along -x for a palm-down
    scoop, where x rotations would leave it unchanged), so the rotations act in a frame whose
    -y is the lifted gravity and whose z is the hand's z made orthogonal to it (the hand's x
    where z is nearly parallel): the lifted direction, its reverse and the four orthogonal
    to it, every time. With g_hand along -y that frame is the hand's own."""
    g = np.asarray(g_hand, float)
    y_axis = -g / np.linalg.norm(g)
    ref = np.array([0.0, 0.0, 1.0]) if abs(y_axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z_axis = ref - (ref @ y_axis) * y_axis
    z_axis /= np.linalg.norm(z_axis)
    frame = np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis])
    g_frame = frame.T @ g  # (0, -|g|, 0)
    return {name: frame @ (_rot(axis, angle) @ g_frame)
            for name, (axis, angle) in GRAVITY_TESTS.items()}


def gravity_test(scene: SimScene, target: str, params: VerdictParams) -> dict[str, bool]:
    """Apply gravity (9.81 m/s^2) along the six directions of gravity_directions (the lifted
    one, its reverse and the four orthogonal to it, in the hand base frame), the hand fixed
    and the fingers at their current targets, starting each from the state at call time.

    The protocol rotates the object-hand pair under a fixed gravity; rotating gravity instead
    is equivalent for a fixed hand.
    """
    m, d = scene.model, scene.data
    body = scene.objects[target]["body"]
    saved = (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(), d.time,
             d.mocap_pos.copy(), d.mocap_quat.copy())
    gravity0 = m.opt.gravity.copy()
    hand_rot = d.xmat[m.body("hand_base").id].reshape(3, 3).copy()
    start = np.linalg.inv(body_pose(m, d, m.body("hand_base").id)) @ body_pose(m, d, body)
    result = {}
    for name, g_hand in gravity_directions(hand_rot.T @ gravity0).items():
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = saved[0], saved[1], saved[2], saved[3]
        d.time = saved[4]
        mujoco.mj_forward(m, d)
        m.opt.gravity[:] = hand_rot @ g_hand
        for _ in range(params.gravity_steps):
            step_scene(scene)
        now = np.linalg.inv(body_pose(m, d, m.body("hand_base").id)) @ body_pose(m, d, body)
        result[name] = bool(np.linalg.norm(now[:3, 3] - start[:3, 3]) <= params.gravity_tolerance_m)
    m.opt.gravity[:] = gravity0
    d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = saved[0], saved[1], saved[2], saved[3]
    d.time = saved[4]
    d.mocap_pos[:], d.mocap_quat[:] = saved[5], saved[6]
    mujoco.mj_forward(m, d)
    return result


def _rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def judge(rollout: Rollout, kappa: str, functional_range: tuple[float, float] | None,
          gravity: dict[str, bool] | None, params: VerdictParams = VerdictParams(),
          open_direction: float | None = None, in_place: bool = False,
          diverged: int = 0) -> dict:
    """The verdict dict {success, checks: {...}, penetration_m, slip_m, ...}.

    kappa: press | click | open | hold; functional_range: (low, high) of the functional joint
    (m or rad) or None; gravity: result of gravity_test (None: not run, counts as failed).
    open_direction: +1 or -1, the sign in which the wrist twist turns the functional joint
    (open only): a turn counts from the start of the twist and in that direction only, so
    that fingers spinning a loose cap while closing, or a turn the wrong way, is no opening.
    None: either direction counts (still from the start of the twist).
    diverged: how often MuJoCo reset the simulation for diverging accelerations
    (mjWARN_BADQACC). With any, or with the object beyond max_excursion_m of where it started,
    the rollout is unstable (checks.stable false) and no kind succeeds.
    in_place: press/click without a lift (surface tools): "held" means the object stayed
    within hold_tolerance_m of its pose at the end of the coarse grasp through the lift and
    hold phases (the hand keeps still there), without penetrating the hand beyond
    hold_max_penetration_m.
    """
    arr = rollout.as_arrays()
    phase = arr["phase"]
    grasp_end = rollout.phase_end_index["coarse grasp"]
    hold_idx = np.flatnonzero(phase == PHASES.index("hold"))
    obj_z = arr["object_pose"][:, 2, 3]
    rise = float(obj_z[hold_idx].min() - obj_z[0]) if len(hold_idx) else 0.0
    rel0 = _hand_from_object(rollout, hold_idx[0])
    drift = max(float(np.linalg.norm(_hand_from_object(rollout, i)[:3, 3] - rel0[:3, 3]))
                for i in hold_idx)
    # Slip: motion of the object in the hand from the end of the coarse grasp to the end.
    rel_grasp = _hand_from_object(rollout, grasp_end)
    slip = float(np.linalg.norm(_hand_from_object(rollout, len(phase) - 1)[:3, 3]
                                - rel_grasp[:3, 3]))
    # Tilt: how far the object's initially vertical direction leans while held (a bottle
    # tipped into the palm is "held" too; reported, not judged)
    up0 = arr["object_pose"][0, :3, :3].T @ np.array([0.0, 0.0, 1.0])
    leaning = [float(arr["object_pose"][i, :3, :3] @ up0 @ np.array([0.0, 0.0, 1.0]))
               for i in hold_idx]
    tilt_deg = float(np.degrees(np.arccos(np.clip(min(leaning), -1.0, 1.0)))) if leaning else 0.0
    lifted = rise >= params.lift_min_m
    penetration_held = float(arr["penetration_m"][hold_idx].max())
    if in_place:
        kept = np.isin(phase, [PHASES.index("lift"), PHASES.index("hold")])
        moved = np.linalg.norm(arr["object_pose"][kept, :3, 3]
                               - arr["object_pose"][grasp_end, :3, 3], axis=1)
        held = bool(kept.any() and moved.max() <= params.hold_tolerance_m
                    and penetration_held <= params.hold_max_penetration_m)
    else:
        held = bool(lifted and drift <= params.hold_tolerance_m
                    and penetration_held <= params.hold_max_penetration_m)
    gravity_ok = bool(gravity) and all(gravity.values())
    table_peak = float(arr["table_penetration_m"].max())
    checks = {"lifted": bool(lifted), "held_2s": held, "gravity_6dir": gravity_ok}
    if params.max_table_penetration_m is not None:
        checks["table_clear"] = bool(table_peak <= params.max_table_penetration_m)
    if in_place:
        checks["in_place"] = True
    q = arr["functional_q"]
    travel = 0.0
    if functional_range is not None and not np.all(np.isnan(q)):
        rest = float(q[0])
        held_phase = np.isin(phase, [PHASES.index("lift"), PHASES.index("hold")])
        if kappa == "open":  # the twist is the functional phase; the turn must last
            held_phase = phase >= PHASES.index("functional")
        span = functional_range[1] - functional_range[0]
        # 90th percentile over lift and hold: a sustained press, not a one-sample spike.
        if kappa == "open":
            twist_start = int(np.argmax(phase >= PHASES.index("functional")))
            turn = q[held_phase] - float(q[twist_start])
            turn = np.abs(turn) if open_direction is None else open_direction * turn
            travel = float(np.nanpercentile(turn, 90))
        else:
            travel = float(np.nanpercentile(q[held_phase] - rest, 90))
        frac = travel / span if span > 0 else 0.0
        checks["functional_travel_fraction"] = round(frac, 3)
    if kappa in ("press", "click"):
        checks["pressed"] = bool(functional_range is not None and held
                                 and travel >= params.press_fraction
                                 * (functional_range[1] - functional_range[0]))
        success = held and checks["pressed"]
    elif kappa == "open":
        # A cap or valve turns while the hand grips it; the object need not leave the table.
        checks["opened"] = bool(functional_range is not None
                                and np.degrees(travel) >= params.open_min_deg)
        success = checks["opened"]
    else:
        success = held and gravity_ok
    excursion = float(np.linalg.norm(arr["object_pose"][:, :3, 3]
                                     - arr["object_pose"][0, :3, 3], axis=1).max())
    checks["stable"] = bool(diverged == 0 and excursion <= params.max_excursion_m)
    success = bool(success and checks.get("table_clear", True) and checks["stable"])
    if gravity is not None:
        checks["gravity"] = gravity
    return {"success": bool(success), "kappa": kappa, "checks": checks,
            "rise_m": round(rise, 4), "hold_drift_m": round(drift, 4),
            "slip_m": round(slip, 4), "hold_tilt_deg": round(tilt_deg, 1),
            # Deepest hand-object contact while statically held (BODex-style) and overall.
            "penetration_m": round(penetration_held, 4),
            "penetration_peak_m": round(float(arr["penetration_m"].max()), 4),
            "table_penetration_peak_m": round(table_peak, 4),
            "functional_travel": round(travel, 5)}
