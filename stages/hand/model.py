"""The simulated Inspire-like hand and the MuJoCo scene it acts in.

Hand base frame (``hand_base`` body of data/hand/inspire_right.xml): origin at the wrist
flange, fingers extend along -z, the palm faces -x, the index finger lies toward +y, the
thumb sits on the palm side (-x, +y). The grasp stage's wrist frame (KGT3D+) is a different
frame defined by the hand's three template points; ``stages.hand.templates`` maps between them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Literal

import mujoco
import numpy as np

from stages.hand.derive_model import ACTUATORS, HAND_XML, robosuite_grippers_dir

# Actuator order of every 6-vector J (rad) and F (N) in this package.
ACTUATOR_NAMES = ACTUATORS
FINGER_OF_ACTUATOR = {"thumb_yaw": "thumb", "thumb_pitch": "thumb", "index": "index",
                      "middle": "middle", "ring": "ring", "little": "little"}
PAD_SITES = {"thumb": "thumb_pad", "index": "index_pad", "middle": "middle_pad",
             "ring": "ring_pad", "little": "little_pad"}
# Fingertip force (N) = actuator torque (Nm) / this lever (m): 1 Nm <-> 10 N, the real hand's
# ~10 N fingertip limit (REFERENCE.md: the index pushes ~10.5-11.4 N at a 1 Nm limit).
FINGERTIP_LEVER_M = 0.1

AddObject = Callable[..., object]
WRIST_TARGET = "wrist_target"
"""The mocap body a compliant hand base is pulled to (build_scene's wrist)."""


@dataclass(frozen=True)
class WristImpedance:
    """A Cartesian spring-damper between the hand base and its commanded pose (an arm's
    Cartesian impedance controller, acting at the flange, the hand base origin).

    The wrench is explicit (xfrc_applied, one step behind), so the damping is set below
    critical: at 2 ms steps critical damping for the 1.2 kg hand (about 100 N s/m, 0.5 N m s)
    oscillates and grows; these defaults settle a 10 N push at 5 mm and 0.5 N m at 1.4 deg
    within 0.5 s.
    """

    stiffness_n_per_m: float = 2000.0
    rot_stiffness_nm_per_rad: float = 20.0
    damping_ns_per_m: float = 40.0
    rot_damping_nms_per_rad: float = 0.2


def hand_spec() -> mujoco.MjSpec:
    """The hand as an MjSpec with its meshes resolved from the installed robosuite."""
    spec = mujoco.MjSpec.from_file(str(HAND_XML))
    spec.meshdir = str(robosuite_grippers_dir())
    return spec


def hand_model() -> mujoco.MjModel:
    """The hand alone, its base fixed in the world (for tests and template measurement)."""
    return hand_spec().compile()


@dataclass
class SimScene:
    """A compiled scene: the hand on a mocap base, a table, the objects.

    objects maps object prefix (the name unless the capture gave another) -> {"body": body id,
    "prefix": str, "joints": {part: joint id}}.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    mocap_id: int
    actuator_ids: np.ndarray
    hand_geom_ids: np.ndarray
    table_geom_id: int
    objects: dict[str, dict] = field(default_factory=dict)
    hand_qpos: np.ndarray | None = None
    """qpos addresses of the hand's 12 joints (None: the first 12)."""
    hand_free_qpos: int | None = None
    """qpos (and hand_free_qvel: qvel) address of a compliant hand base's free joint."""
    hand_free_qvel: int | None = None
    wrist: WristImpedance | None = None

    def site_pos(self, name: str) -> np.ndarray:
        return self.data.site_xpos[self.model.site(name).id].copy()


def _add_table(spec: mujoco.MjSpec, friction: float) -> None:
    """Table top at z = 0 (the table frame of docs/CONTRACTS.md)."""
    table = spec.worldbody.add_geom()
    table.name = "table"
    table.type = mujoco.mjtGeom.mjGEOM_BOX
    table.size = [0.6, 0.45, 0.02]
    table.pos = [0, 0, -0.02]
    table.rgba = [0.62, 0.5, 0.38, 1]
    table.friction = [friction, 0.005, 0.0001]
    table.condim = 4
    light = spec.worldbody.add_light()
    light.pos = [0.3, -0.3, 1.2]
    light.dir = [-0.25, 0.25, -1]
    light.diffuse = [0.7, 0.7, 0.7]
    light.castshadow = False


def default_add_object() -> AddObject:
    """The scene engineer's ``stages.scene.objects.add_object``."""
    from stages.scene.objects import add_object  # imported late: optional dependency
    return add_object


def build_scene(scene_objects: list[dict], *, friction: float = 1.0,
                add_object: AddObject | None = None,
                mount: Literal["floating", "franka"] = "floating",
                hand_from_world_init: np.ndarray | None = None,
                timestep: float = 0.002,
                wrist: WristImpedance | None = None) -> SimScene:
    """Compile the hand, a table and ``scene_objects`` (dicts with ``name`` and
    ``world_from_object`` 4x4, metres, table frame) into one MuJoCo model.

    friction: sliding friction of hand, table and object geoms (MuJoCo takes the max of a pair).
    add_object: ``add_object(spec, name, world_from_object, *, prefix, functional, free)``.
    mount: "floating" puts the hand base on a mocap body; "franka" does too, the arm's flange
    path coming from stages.hand.franka (the arm links are kinematic, not simulated).
    wrist: None: the hand base is the mocap body itself (infinitely stiff). A WristImpedance:
    the hand base is a free, gravity-compensated body pulled to a mocap target by a Cartesian
    spring-damper (step_scene), so contacts can push the hand as they push an arm under
    Cartesian impedance control.
    """
    add = add_object or default_add_object()
    spec = hand_spec()
    spec.modelname = "blada_sim"
    base = spec.body("hand_base")
    base.pos = [0, 0, 0.6]
    if wrist is None:
        base.mocap = True
    else:
        target = spec.worldbody.add_body()
        target.name = WRIST_TARGET
        target.mocap = True
        target.pos = [0, 0, 0.6]
        base.add_freejoint()
        base.mass, base.inertia = 0.05, [1e-5, 1e-5, 1e-5]  # the flange's own
        for body in spec.bodies:
            if body.name == "hand_base" or body.name.startswith("r_"):
                body.gravcomp = 1.0  # the arm carries the hand's weight
    for geom in spec.geoms:
        if geom.name.endswith("_col"):
            geom.friction = [friction, 0.005, 0.0001]
    _add_table(spec, friction)
    spec.option.timestep = timestep
    prefixes = {}
    for obj in scene_objects:
        prefix = obj.get("prefix") or obj["name"]
        extra = {}
        scale = obj.get("scale")
        if add_object is None and scale is not None and not np.allclose(scale, 1.0):
            from stages.scene.objects import get_object
            extra["model"] = get_object(obj["name"]).scaled(scale)  # a varied instance
        add(spec, obj["name"], np.asarray(obj["world_from_object"], float), prefix=prefix,
            functional=True, free=not obj.get("fixed", False), **extra)
        prefixes[prefix] = prefix
    for geom in spec.geoms:
        if any(geom.name.startswith(p + "/") for p in prefixes.values()) and geom.contype != 0:
            geom.friction = [friction, 0.005, 0.0001]
            geom.condim = 4
    model = spec.compile()
    data = mujoco.MjData(model)
    scene = SimScene(
        model=model, data=data,
        mocap_id=int(model.body("hand_base" if wrist is None else WRIST_TARGET).mocapid[0]),
        actuator_ids=np.array([model.actuator(a).id for a in ACTUATOR_NAMES]),
        hand_geom_ids=np.array([g for g in range(model.ngeom)
                                if model.geom(g).name.endswith("_col")]),
        table_geom_id=model.geom("table").id)
    if wrist is not None:
        scene.wrist = wrist
        free = model.body("hand_base").jntadr[0]
        scene.hand_free_qpos = int(model.jnt_qposadr[free])
        scene.hand_free_qvel = int(model.jnt_dofadr[free])
        scene.hand_qpos = np.array([model.jnt_qposadr[j] for j in range(model.njnt)
                                    if model.jnt_bodyid[j] != model.body("hand_base").id
                                    and model.body(model.jnt_bodyid[j]).name.startswith("r_")])
    for name, prefix in prefixes.items():
        joints = {}
        for j in range(model.njnt):
            jname = model.joint(j).name
            if jname.startswith(prefix + "/") and jname.endswith("_joint"):
                joints[jname[len(prefix) + 1:-len("_joint")]] = j
        scene.objects[name] = {"body": model.body(prefix).id, "prefix": prefix,
                               "joints": joints}
    if hand_from_world_init is not None:
        set_hand_pose(scene, np.linalg.inv(hand_from_world_init), teleport=True)
    mujoco.mj_forward(model, data)
    return scene


def step_scene(scene: SimScene) -> None:
    """One mj_step; a compliant hand base first gets the impedance wrench toward its target."""
    if scene.wrist is not None:
        _apply_wrist_wrench(scene)
    mujoco.mj_step(scene.model, scene.data)


def _apply_wrist_wrench(scene: SimScene) -> None:
    m, d, w = scene.model, scene.data, scene.wrist
    body = m.body("hand_base").id
    target_rot = np.zeros(9)
    mujoco.mju_quat2Mat(target_rot, d.mocap_quat[scene.mocap_id])
    vel = np.zeros(6)  # [angular, linear] at the body origin, world axes
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    quat, err_rot = np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(quat, (target_rot.reshape(3, 3) @ d.xmat[body].reshape(3, 3).T).ravel())
    mujoco.mju_quat2Vel(err_rot, quat, 1.0)  # world-axis rotation vector, target from current
    # xfrc_applied acts at the body's centre of mass, which for hand_base is its origin
    offset = d.mocap_pos[scene.mocap_id] - d.xpos[body]
    d.xfrc_applied[body, :3] = w.stiffness_n_per_m * offset - w.damping_ns_per_m * vel[3:]
    d.xfrc_applied[body, 3:] = (w.rot_stiffness_nm_per_rad * err_rot
                                - w.rot_damping_nms_per_rad * vel[:3])


def set_hand_pose(scene: SimScene, world_from_hand_base: np.ndarray,
                  teleport: bool = False) -> None:
    """Move the mocap target of the hand base to a 4x4 pose (metres, table frame); teleport:
    a compliant hand base jumps there too, at rest (a rigid one always does)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(world_from_hand_base[:3, :3]).ravel())
    scene.data.mocap_pos[scene.mocap_id] = world_from_hand_base[:3, 3]
    scene.data.mocap_quat[scene.mocap_id] = quat
    if teleport and scene.hand_free_qpos is not None:
        adr, vadr = scene.hand_free_qpos, scene.hand_free_qvel
        scene.data.qpos[adr:adr + 3] = world_from_hand_base[:3, 3]
        scene.data.qpos[adr + 3:adr + 7] = quat
        scene.data.qvel[vadr:vadr + 6] = 0.0


def body_pose(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    """world_from_body 4x4 of a body after mj_forward/mj_step."""
    pose = np.eye(4)
    pose[:3, :3] = data.xmat[body].reshape(3, 3)
    pose[:3, 3] = data.xpos[body]
    return pose


def fingertip_force_to_torque(force_n: np.ndarray) -> np.ndarray:
    """Per-actuator force limit (N at the fingertip) -> torque limit (Nm)."""
    return np.asarray(force_n, float) * FINGERTIP_LEVER_M
