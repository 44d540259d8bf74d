"""Grasp execution on the library (YCB) drill standing upright: success, a wrong pose, the press
verdict, the MCAP log."""
from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from stages.hand.calibrate import CALIBRATIONS, wrist_from_points
from stages.hand.execute import SimExecParams, execute_grasp
from stages.hand.fsr_cases import combination_case
from stages.hand.mcap_log import TOPICS
from stages.hand.model import build_scene
from stages.hand.phases import PhaseTiming
from stages.hand.templates import hand_template

# friction 0.75: the middle of the FSR trials' U(0.5, 1.0)
FAST = SimExecParams(render=False, timing=PhaseTiming(hold_s=2.0), friction=0.75)


def _drill_grasp(kappa: str = "press", shift_m=(0.0, 0.0, 0.0), yaw_deg: float = 0.0) -> dict:
    """The pipeline's wrist pose for ideal keypoints on the upright drill (trigger p1)."""
    cal = CALIBRATIONS[("grasptype_1", "index_finger")]
    p1 = np.asarray(cal["p1"]) + np.asarray(shift_m)
    frame = np.asarray(cal["local_frame"], float)
    a = np.radians(yaw_deg)
    frame = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) @ frame
    wrist = wrist_from_points(p1, frame, hand_template("grasptype_1", "index_finger"))
    return {"R": wrist[:3, :3].tolist(), "T": wrist[:3, 3].tolist(), "grasp_type": "grasptype_1",
            "force": "strong", "functional_finger": "index_finger", "kappa": kappa,
            "part": "drill_button"}


SCENE = combination_case("press", "drill")[0]


@pytest.fixture(scope="module")
def pressed():
    return execute_grasp(SCENE, "drill", _drill_grasp("press"), FAST)


def test_fixed_pose_grasp_lifts_holds_and_presses_the_drill(pressed):
    v = pressed.verdict
    # (a press needs the 2 s hold; this grip does not survive all six gravity directions)
    assert v["checks"]["lifted"] and v["checks"]["held_2s"]
    assert v["rise_m"] >= 0.10 and v["hold_drift_m"] <= 0.01
    assert v["checks"]["pressed"] and v["success"]
    assert v["checks"]["functional_travel_fraction"] >= 0.5
    assert v["wrist"] == "impedance"  # the library's mount for this placement


@pytest.mark.parametrize("wrist", ["rigid", "impedance"])
def test_a_wrong_pose_fails(wrist):
    # The same grasp turned 180 deg about the vertical: the fingers close on the drill's front,
    # away from the trigger, and nothing is held, however the hand base is mounted. (Raised
    # 6 cm instead, it fails rigid, but the compliant hand slides down the barrel onto the
    # trigger and succeeds: docs/results/sim.md, session 30.)
    params = dataclasses.replace(FAST, wrist=wrist)
    v = execute_grasp(SCENE, "drill", _drill_grasp("press", yaw_deg=180.0), params).verdict
    assert not v["success"] and not v["checks"]["held_2s"]
    assert v["wrist"] == wrist


def test_press_verdict_fires_only_when_the_trigger_moves(pressed):
    # Same placement, a hold with index and middle left straight: the trigger stays at rest.
    # (With them curled the trigger moves even in a hold: the drill sags onto them as it is
    # lifted, docs/results/sim.md.)
    from stages.hand.library import f2f

    J = f2f("grasptype_1", "strong", "index_finger")[0]
    J[2] = J[3] = 0.0
    held = execute_grasp(SCENE, "drill", {**_drill_grasp("hold"), "J": J.tolist()}, FAST)
    # Judged as a press, the unpressed rollout must fail the press check; the pressed passes.
    from stages.hand.verdicts import judge
    as_press = judge(held.rollout, "press", (0.0, 0.009), {"identity": True})
    assert as_press["functional_travel"] < 0.0045 < pressed.verdict["functional_travel"]
    assert not as_press["checks"]["pressed"] and not as_press["success"]


def test_mcap_log_reads_back_with_the_expected_channels(pressed, tmp_path):
    import json

    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
    from mcap.reader import make_reader

    from pipeline.payloads import write_logs  # the engine's writer, as the sim stage's log takes

    write_logs(tmp_path, {"rollout.mcap": pressed.channels})
    path = tmp_path / "rollout.mcap"
    topics: dict[str, int] = {}
    schemas, phases, children, joints = {}, [], set(), None
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            schemas[channel.topic] = schema.name if schema else channel.message_encoding
            if channel.topic == "/phase":
                phases.append(json.loads(message.data)["phase"])
            elif channel.topic == "/tf":
                children.add(FrameTransform.FromString(message.data).child_frame_id)
            elif channel.topic == "/hand/joint_states" and joints is None:
                joints = JointStates.FromString(message.data)
    assert set(TOPICS) <= set(topics)
    assert schemas["/tf"] == "foxglove.FrameTransform"
    assert schemas["/hand/joint_states"] == "foxglove.JointStates"
    assert phases == ["pre-grasp", "approach", "coarse grasp", "tighten", "functional", "lift",
                      "hold"]
    assert children == {"hand_base", "drill"}
    assert len(joints.joints) == 12
    assert topics["/hand/joint_states"] == len(pressed.rollout.time_s)


def test_scene_with_every_library_object_steps_one_second_without_warnings():
    from stages.scene.objects import get_object, list_objects

    objects = []
    for k, name in enumerate(list_objects()):
        obj = get_object(name)
        rot = next(iter(obj.rest_poses.values()))
        pose = np.eye(4)
        pose[:3, :3] = rot
        pose[:3, 3] = [-0.45 + 0.3 * (k % 4), -0.3 + 0.3 * (k // 4), obj.resting_height(rot) + 0.002]
        objects.append({"name": name, "world_from_object": pose})
    scene = build_scene(objects)
    for _ in range(int(1.0 / scene.model.opt.timestep)):
        mujoco.mj_step(scene.model, scene.data)
    assert all(w.number == 0 for w in scene.data.warning), [
        (mujoco.mjtWarning(i).name, w.number) for i, w in enumerate(scene.data.warning) if w.number]


def test_execution_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        FAST.friction = 0.3  # type: ignore[misc]


def test_franka_mount_checks_reachability_of_the_path():
    behind = dataclasses.replace(FAST, mount="franka", franka_base_xyz_m=(0.65, 0.2, 0.0),
                                 franka_base_yaw_rad=0.75 * np.pi, gravity_test=False)
    v = execute_grasp(SCENE, "drill", _drill_grasp("press"), behind).verdict
    assert v["checks"]["reachable"] and v["ik_residual_m"] < 0.002 and v["success"]
    # The default base (-0.55 m on x) faces the hand's fingertips: the path is out of reach.
    facing = dataclasses.replace(behind, franka_base_xyz_m=(-0.55, 0.0, 0.0), franka_base_yaw_rad=0.0)
    v = execute_grasp(SCENE, "drill", _drill_grasp("press"), facing).verdict
    assert not v["checks"]["reachable"] and not v["success"]


def test_open_verdict_fires_only_when_the_valve_turns():
    from stages.hand.fsr_cases import valve_case

    objects, grasp = valve_case()
    fast = dataclasses.replace(FAST, gravity_test=False, timing=PhaseTiming(hold_s=0.5))
    turned = execute_grasp(objects, "valve", grasp, fast).verdict
    assert turned["checks"]["opened"] and turned["success"]
    assert np.degrees(turned["functional_travel"]) >= 30.0
    # The same grip without the wrist twist (a hold): the fingers closing on the rim turn the
    # wheel too (about 30 deg with the compliant wrist), but from the start of the functional
    # phase, where the open verdict counts, it stays under 30 deg, and judged as an open the
    # rollout fails.
    from stages.hand.verdicts import judge

    still = execute_grasp(objects, "valve", {**grasp, "kappa": "hold"}, fast)
    as_open = judge(still.rollout, "open", (-2 * np.pi, 2 * np.pi), None)  # a free wheel
    assert np.degrees(as_open["functional_travel"]) < 30.0
    assert not as_open["checks"]["opened"] and not as_open["success"]


def test_execution_is_deterministic():
    fast = dataclasses.replace(FAST, gravity_test=False, timing=PhaseTiming(hold_s=0.3))
    a = execute_grasp(SCENE, "drill", _drill_grasp("press"), fast)
    b = execute_grasp(SCENE, "drill", _drill_grasp("press"), fast)
    np.testing.assert_array_equal(a.rollout.as_arrays()["object_pose"],
                                  b.rollout.as_arrays()["object_pose"])
    assert {k: v for k, v in a.verdict.items() if k != "sim_seconds"} == \
        {k: v for k, v in b.verdict.items() if k != "sim_seconds"}


def test_the_mouse_is_clicked_in_place_and_only_by_the_press():
    from stages.hand.verdicts import judge

    objects, _, grasp, _ = combination_case("click", "mouse")
    fast = dataclasses.replace(FAST, timing=PhaseTiming(hold_s=0.5))
    clicked = execute_grasp(objects, "mouse", grasp, fast).verdict
    assert clicked["checks"]["in_place"] and not clicked["checks"]["lifted"]
    assert clicked["checks"]["pressed"] and clicked["success"]
    # The same placement without the index's press motion leaves the button up.
    resting = execute_grasp(objects, "mouse", {**grasp, "kappa": "hold"}, fast)
    button_range_m = (0.0, 0.0008)  # stages/scene/primitives.py mouse()
    as_click = judge(resting.rollout, "click", button_range_m, None, in_place=True)
    assert not as_click["checks"]["pressed"] and not as_click["success"]


def test_a_free_bottle_is_held_while_its_cap_is_turned():
    objects, target, grasp, _ = combination_case("open", "bottle")
    free = [dict(o, fixed=False) for o in objects]
    fast = dataclasses.replace(FAST, gravity_test=False, timing=PhaseTiming(hold_s=0.5))
    supported = execute_grasp(free, target, grasp, fast).verdict
    assert supported["supported"] and supported["checks"]["opened"] and supported["success"]
    # standing free, the bottle turns with the cap: one hand cannot open it
    alone = execute_grasp(free, target, grasp, dataclasses.replace(fast, open_support=False))
    assert not alone.verdict["supported"] and not alone.verdict["checks"]["opened"]
