"""The hand model: couplings, limits, fingertip force, and warning-free compile-and-step."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from stages.hand import model as hm
from stages.hand.derive_model import FINGERS


def _settle(model, data, ctrl, seconds=1.0):
    data.ctrl[:] = ctrl
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def _q(model, data, joint):
    return float(data.qpos[model.jnt_qposadr[model.joint(joint).id]])


def test_hand_has_6_actuators_12_joints_and_published_ranges():
    model = hm.hand_model()
    assert model.nu == 6 and model.njnt == 12 and model.neq == 6
    assert [model.actuator(i).name for i in range(6)] == list(hm.ACTUATOR_NAMES)
    np.testing.assert_allclose(model.actuator_ctrlrange[:, 1], [1.30, 0.52, 1.34, 1.34, 1.34, 1.34])
    np.testing.assert_allclose(model.actuator_forcerange, [[-1.0, 1.0]] * 6)
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 3.0)
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


@pytest.mark.parametrize("flex", [0.3, 0.8, 1.2])
def test_finger_and_thumb_couplings_hold(flex):
    model = hm.hand_model()
    data = mujoco.MjData(model)
    _settle(model, data, [0.4, 0.4 * flex, flex, flex, flex, flex])
    for f in FINGERS:
        prox, dist = _q(model, data, f"joint_r_{f}_proximal"), _q(model, data, f"joint_r_{f}_distal")
        assert prox == pytest.approx(flex, abs=0.03)
        assert dist == pytest.approx(1.117 * prox - 0.15, abs=0.01)
    pitch = _q(model, data, "joint_r_thumb_proximal_2")
    middle = _q(model, data, "joint_r_thumb_middle")
    assert middle == pytest.approx(1.14 * pitch, abs=0.01)
    assert _q(model, data, "joint_r_thumb_distal") == pytest.approx(0.75 * middle, abs=0.01)


def test_commands_beyond_limits_stay_within_joint_ranges():
    model = hm.hand_model()
    data = mujoco.MjData(model)
    _settle(model, data, [5, 5, 5, 5, 5, 5])  # clamped by ctrlrange
    for j in range(model.njnt):
        lo, hi = model.jnt_range[j]
        assert lo - 0.02 <= data.qpos[model.jnt_qposadr[j]] <= hi + 0.02


def test_fingertip_force_is_about_10_newton():
    """The index pad pushing on a fixed plate at full command: ~10 N (the real hand's limit)."""
    spec = hm.hand_spec()
    plate = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.003],
                                    pos=[-0.06, 0.03, -0.155])
    plate.name = "plate"
    model = spec.compile()
    data = mujoco.MjData(model)
    _settle(model, data, [0, 0, 1.34, 0, 0, 0], seconds=1.5)
    force, f6 = 0.0, np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if model.geom("plate").id in (c.geom1, c.geom2):
            mujoco.mj_contactForce(model, data, i, f6)
            force += f6[0]
    assert 5.0 < force < 20.0


def test_hand_compiles_and_steps_one_second_without_warnings():
    model = hm.hand_model()
    data = mujoco.MjData(model)
    _settle(model, data, [1.3, 0.3, 0.8, 0.8, 0.8, 0.8])
    assert all(w.number == 0 for w in data.warning)


def _empty_scene(wrist=None) -> hm.SimScene:
    return hm.build_scene([], add_object=lambda *a, **k: None, wrist=wrist)


def _hand_table_depth(scene: hm.SimScene) -> float:
    """Deepest hand-table contact now (m)."""
    d = scene.data
    return max([-d.contact[i].dist for i in range(d.ncon)
                if scene.table_geom_id in (d.contact[i].geom1, d.contact[i].geom2)], default=0.0)


def test_a_compliant_wrist_yields_like_a_spring_and_returns():
    scene = _empty_scene(hm.WristImpedance())
    pose = np.eye(4)
    pose[:3, 3] = [0.0, 0.0, 0.4]
    hm.set_hand_pose(scene, pose, teleport=True)
    base, palm = scene.model.body("hand_base").id, scene.model.body("r_palm").id
    for _ in range(250):
        hm.step_scene(scene)
    assert np.linalg.norm(scene.data.xpos[base] - pose[:3, 3]) < 2e-4  # gravity compensated
    scene.data.xfrc_applied[palm, :3] = [10.0, 0.0, 0.0]
    for _ in range(500):
        hm.step_scene(scene)
    assert 0.004 < scene.data.xpos[base][0] - 0.0 < 0.006  # 10 N / 2000 N/m = 5 mm
    scene.data.xfrc_applied[palm, :3] = 0.0
    for _ in range(500):
        hm.step_scene(scene)
    assert np.linalg.norm(scene.data.xpos[base] - pose[:3, 3]) < 5e-4
    assert all(w.number == 0 for w in scene.data.warning)


def test_a_rigid_hand_base_goes_through_the_table_and_a_compliant_one_rests_on_it():
    # fingers down (along the hand base's -z), the flange 8 cm above the table: the
    # stretched fingers would reach several centimetres below its top
    pose = np.eye(4)
    pose[:3, 3] = [0.0, 0.0, 0.08]
    depth = {}
    for name, wrist in (("rigid", None), ("compliant", hm.WristImpedance())):
        scene = _empty_scene(wrist)
        high = pose.copy()
        high[2, 3] += 0.1
        hm.set_hand_pose(scene, high, teleport=True)
        for k in range(600):  # lower it onto the table over 0.6 s, then press there
            lowered = pose.copy()
            lowered[2, 3] += 0.1 * max(0.0, 1.0 - k / 300)
            hm.set_hand_pose(scene, lowered)
            hm.step_scene(scene)
        depth[name] = _hand_table_depth(scene)
    assert depth["rigid"] > 0.015
    assert depth["compliant"] < 0.006
