"""The 14 benchmark combinations' ideal-keypoint grasps and the grasp stage's record keys."""
from __future__ import annotations

import numpy as np
import pytest

from stages.hand.execute import hand_base_pose, normalise_grasp
from stages.hand.fsr_cases import COMBINATIONS, combination_case, ideal_keypoint
from stages.language import load_kb
from stages.scene.objects import get_object


def test_fourteen_combinations():
    assert len(set(COMBINATIONS)) == 14
    assert {k for k, _ in COMBINATIONS} == {"hold", "press", "open", "click"}


@pytest.mark.parametrize("kappa,tool", COMBINATIONS)
def test_ideal_grasp_follows_the_kb_and_touches_the_part(kappa, tool):
    objects, target, grasp, _ = combination_case(kappa, tool)
    entry = load_kb().entries[f"{kappa}_{tool}"]
    assert (grasp["grasp_type"], grasp["functional_finger"], grasp["force"], grasp["part"]) == (
        entry.g_t, entry.g_r, entry.g_f, entry.g_a)
    pose = objects[0]["world_from_object"]
    p1, frame = ideal_keypoint(kappa, tool, entry.tau, entry.g_a, pose)
    assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-9) and np.linalg.det(frame) > 0
    # p1 lies on (or inside) the functional part: within 1.5 cm of its surface
    import trimesh

    surface, _ = trimesh.sample.sample_surface(get_object(tool).part_mesh(entry.g_a), 4000, seed=0)
    pts = surface @ pose[:3, :3].T + pose[:3, 3]
    assert np.linalg.norm(pts - p1, axis=1).min() < 0.015
    # the wrist's approach axis is the local frame's z (palm heel -> fingertip)
    assert np.allclose(np.asarray(grasp["R"])[:, 2], frame[:, 2], atol=1e-6)


def test_grasp_stage_record_keys_give_the_same_hand_pose():
    _, _, grasp, _ = combination_case("press", "drill")
    record = {"R": grasp["R"], "T": grasp["T"], "g_t": grasp["grasp_type"],
              "g_f": grasp["force"], "g_r": grasp["functional_finger"], "g_a": grasp["part"],
              "kappa": "press"}
    assert normalise_grasp(record)["grasp_type"] == "grasptype_1"
    assert np.allclose(hand_base_pose(record), hand_base_pose(grasp))
    with pytest.raises(ValueError, match="grasp_type"):
        normalise_grasp({"R": grasp["R"], "T": grasp["T"]})


def test_scene_ideal_grasp_turns_with_the_object():
    """The ground-truth-keypoint grasp of eval fsr's upper bound, for a standing bottle turned
    by 40 deg about the vertical: the case pose's grasp turned with it (the round-section
    default approach is the object's own x, the side its hold was calibrated on)."""
    from stages.hand.fsr_cases import scene_ideal_grasp

    objects, tool, case_grasp, _ = combination_case("hold", "bottle")
    entry = load_kb().entries["hold_bottle"]
    sextuple = {"kappa": "hold", "tau": entry.tau, "g_a": entry.g_a, "g_t": entry.g_t,
                "g_f": entry.g_f, "g_r": entry.g_r}
    a = np.radians(40.0)
    turn = np.eye(4)
    turn[:3, :3] = [[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]
    turned = [dict(objects[0], world_from_object=turn @ np.asarray(objects[0]["world_from_object"]))]
    grasp = scene_ideal_grasp(turned, tool, sextuple)
    np.testing.assert_allclose(grasp["R"], turn[:3, :3] @ np.asarray(case_grasp["R"]), atol=1e-9)
    np.testing.assert_allclose(grasp["T"], turn[:3, :3] @ np.asarray(case_grasp["T"]), atol=1e-9)
    assert (grasp["g_t"], grasp["g_a"]) == (entry.g_t, entry.g_a)


@pytest.mark.parametrize("tool,part", [("bottle", "bottle_head"), ("valve", "valve_head")])
def test_open_keypoint_sits_on_the_axis_at_the_parts_outer_face(tool, part):
    """The open's ideal p1 is where the frame stage puts it (open_at_centre): on the rotation
    axis, at the turning part's face toward the hand, not at its hidden centre, so that the
    calibrated open placement and the pipeline's grasp agree on the anchor."""
    obj = get_object(tool)
    a = np.radians(25.0)
    pose = np.eye(4)
    pose[:3, :3] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
    pose[:3, 3] = [0.1, -0.05, 0.0]
    p1, frame = ideal_keypoint("open", tool, "knob", part, pose)
    axis = pose[:3, :3] @ np.asarray(obj.frames["rotation_axis"], float)
    axis /= np.linalg.norm(axis)
    centre = pose[:3, :3] @ np.asarray(obj.frames["rotation_axis_point"], float) + pose[:3, 3]
    off_axis = (p1 - centre) - ((p1 - centre) @ axis) * axis
    assert np.linalg.norm(off_axis) < 1e-9
    vertices = obj.part_mesh(part).vertices @ pose[:3, :3].T + pose[:3, 3]
    outward = -frame[:, 2]                       # z points into the tool
    assert abs(p1 @ outward - (vertices @ outward).max()) < 1e-9
    assert (p1 - centre) @ outward > 0.005       # the face, well above the part's centre


def test_lying_hold_keypoint_moves_toward_the_tools_centroid_as_the_frame_does():
    """The hammer's ideal hold sits on its handle toward the head, as the frame stage's
    lying_hold_toward_centroid rule takes it, at least the end margin inside the handle."""
    import trimesh

    objects, _, _, _ = combination_case("hold", "hammer")
    pose = np.asarray(objects[0]["world_from_object"])
    entry = load_kb().entries["hold_hammer"]
    p1, frame = ideal_keypoint("hold", "hammer", entry.tau, entry.g_a, pose)
    hammer = get_object("hammer")
    axis = frame[:, 1]

    def along(mesh):
        return (trimesh.sample.sample_surface(mesh, 20000, seed=0)[0] @ pose[:3, :3].T
                + pose[:3, 3]) @ axis

    low, high = np.percentile(along(hammer.part_mesh(entry.g_a)), [5, 95])
    whole = along(trimesh.util.concatenate([hammer.part_mesh(p) for p in hammer.parts])).mean()
    toward = np.sign(whole - 0.5 * (low + high))
    assert toward * (p1 @ axis - 0.5 * (low + high)) > 0.05
    assert low + 0.02 - 1e-6 <= p1 @ axis <= high - 0.02 + 1e-6


def test_the_ground_truth_hold_follows_a_runs_frame_rules():
    """A run with frame.lying_hold_toward_centroid off gets its upper bound from the same rule:
    the ideal hammer hold goes back to the middle of the handle, and the eval's conversion of
    the run's frame section gives the frame stage's own settings."""
    import dataclasses

    from pipeline.evaluation import frame_fit
    from stages.frame import FrameParams
    from stages.geometry.local_frame import FrameFitParams

    objects, _, _, _ = combination_case("hold", "hammer")
    pose = np.asarray(objects[0]["world_from_object"])
    entry = load_kb().entries["hold_hammer"]
    section = dataclasses.asdict(FrameParams(lying_hold_toward_centroid=False))
    fit = frame_fit(section)
    assert fit == FrameFitParams(lying_hold_toward_centroid=False)
    assert frame_fit(None) is None
    default, _ = ideal_keypoint("hold", "hammer", entry.tau, entry.g_a, pose)
    middle, frame = ideal_keypoint("hold", "hammer", entry.tau, entry.g_a, pose, fit)
    handle = get_object("hammer").part_mesh(entry.g_a).vertices @ pose[:3, :3].T + pose[:3, 3]
    axis = frame[:, 1]
    centre = handle.mean(0) @ axis
    assert abs(middle @ axis - centre) < abs(default @ axis - centre) - 0.03
