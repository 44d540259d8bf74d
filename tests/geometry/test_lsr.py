"""LSR: the success test on synthetic ground truth and on posed library tools."""
import numpy as np
import pytest

from stages.geometry import synthetic
from stages.geometry.keypoints import HandTemplate, template_keypoints
from stages.geometry.local_frame import FrameFitParams, local_frame
from stages.metrics.lsr import (LsrParams, LsrVerdict, ground_truth_axes,
                                ground_truth_from_points, lsr_table, lsr_trial,
                                oracle_geometry_trial)

TEMPLATE = HandTemplate.from_sides(0.0721, 0.1070, 0.0566)


def _cylinder_normals(points, centre, axis):
    d = points - centre
    radial = d - np.outer(d @ axis, axis)
    return radial / np.linalg.norm(radial, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def hammer_gt():
    tool = synthetic.hammer(noise_m=0.0)
    rng = np.random.default_rng(5)
    axis, centre, r = tool["handle_axis"], tool["handle_centre"], tool["radius_m"]
    handle = synthetic.cylinder_surface(rng, centre, axis, r, 0.22, caps=False)
    head_centre = centre + 0.125 * axis + np.array([0, 0, 0.01])
    head = synthetic.box_surface(rng, head_centre, synthetic.yaw(0.4), (0.03, 0.10, 0.04))
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    head_hull = head_centre + (corners * np.array([0.015, 0.05, 0.02])) @ synthetic.yaw(0.4).T
    handle_hull = synthetic.cylinder_surface(rng, centre, axis, r, 0.22, density_per_m2=2e4)
    head_normals = np.tile([0, 0, 1.0], (len(head), 1))        # unused by hold rows
    gt = ground_truth_from_points(
        handle, _cylinder_normals(handle, centre, axis), np.vstack([handle, head]),
        np.vstack([_cylinder_normals(handle, centre, axis), head_normals]),
        [handle_hull, head_hull], {"handle_axis": axis, "handle_axis_point": centre})
    return tool, gt


def _estimate(tool, kappa, tau, params=FrameFitParams()):
    fitted = local_frame(kappa, tau, tool["points"], tool["points"][tool["part"]], tool["p1"],
                         params=params)
    p2, p3 = template_keypoints(fitted.p1, fitted.world_from_local, TEMPLATE)
    return fitted.world_from_local, p2, p3


@pytest.mark.parametrize("toward_centroid,max_error_deg", [(False, 5.0), (True, 8.0)])
def test_fitted_frames_succeed_on_the_hammer(hammer_gt, toward_centroid, max_error_deg):
    """At the handle's middle the fitted axes are within 5 deg; toward the head, 8 cm from the
    middle, a handle's radial z takes the line fit's small vertical tilt times that distance
    (6.6 deg here; the LSR allows 25)."""
    tool, gt = hammer_gt
    params = FrameFitParams(lying_hold_toward_centroid=toward_centroid)
    for kappa, tau in (("hold", "rod"), ("hold", "handle")):
        rot, p2, p3 = _estimate(tool, kappa, tau, params)
        verdict = lsr_trial(kappa, tau, tool["p1"], p2, p3, rot, gt)
        assert verdict.success, (kappa, tau, verdict)
        assert verdict.z_error_deg < max_error_deg and verdict.y_error_deg < max_error_deg


def test_each_check_can_fail(hammer_gt):
    tool, gt = hammer_gt
    rot, p2, p3 = _estimate(tool, "hold", "rod")
    tilt = np.radians(40)
    about_y = np.array([[np.cos(tilt), 0, np.sin(tilt)], [0, 1, 0], [-np.sin(tilt), 0, np.cos(tilt)]])
    verdict = lsr_trial("hold", "rod", tool["p1"], p2, p3, rot @ about_y, gt)
    assert not verdict.checks["z_axis"] and not verdict.success
    on_head = tool["handle_centre"] + 0.125 * tool["handle_axis"] + np.array([0, 0, 0.03])
    verdict = lsr_trial("hold", "rod", on_head, p2, p3, rot, gt)
    assert not verdict.checks["p1_on_part"]
    # turn the frame about z by 90 deg: y now crosses the handle
    quarter = np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 1.0]])
    verdict = lsr_trial("hold", "rod", tool["p1"], p2, p3, rot @ quarter, gt)
    assert not verdict.checks["y_axis"] and verdict.checks["z_axis"]
    # a keypoint in the middle of the handle is inside the solid
    verdict = lsr_trial("hold", "rod", tool["p1"], tool["handle_centre"], p3, rot, gt)
    assert not verdict.checks["p2_outside"] and verdict.p2_depth_m > 0.01
    strict = lsr_trial("hold", "rod", tool["p1"], p2, p3, rot, gt, LsrParams(contact_tolerance_m=0))
    assert strict.checks["p2_outside"] == (strict.p2_depth_m == 0.0)


def test_hold_axis_is_sign_free_press_axis_is_signed(hammer_gt):
    tool, gt = hammer_gt
    axes = ground_truth_axes("hold", "rod", tool["p1"], gt)
    assert axes.y_mode == "axis"
    np.testing.assert_allclose(axes.z, [0, 0, -1.0])
    gt_press = ground_truth_from_points(gt.part_points, gt.part_normals, gt.object_points,
                                        gt.object_normals, [], {"forward_axis": [1.0, 0, 0],
                                                                "handle_axis": [0, 0.2, 1.0]})
    axes = ground_truth_axes("press", "handle", tool["p1"], gt_press)
    assert axes.y_mode == "signed"
    np.testing.assert_allclose(axes.y, [0, 0.19611614, 0.98058068], atol=1e-6)   # _|_ forward


def test_table_per_intent():
    ok = LsrVerdict(True, {}, 0.0, 0.0, 0.0)
    bad = LsrVerdict(False, {}, 0.0, 90.0, 0.0)
    table = lsr_table([("hold", ok), ("hold", bad), ("press", ok)])
    assert table["per_intent"] == {"hold": 0.5, "press": 1.0}
    assert table["mean"] == pytest.approx(2 / 3)
    assert table["mean_of_intents"] == pytest.approx(0.75)


@pytest.mark.parametrize("task", ["hold_hammer", "hold_flashlight", "click_mouse"])
def test_library_tools_with_oracle_points_ours_beats_the_normal_frame(task):
    ours = oracle_geometry_trial(task, "task_topology", yaw_rad=0.7)
    ablation = oracle_geometry_trial(task, "gaussian_normal", yaw_rad=0.7)
    assert ours.success, ours
    assert not ablation.success


def test_runs_from_records_with_a_library_tool():
    """lsr_of_runs on records shaped like capture / klp / frame artifacts."""
    from stages.scene.annotations import frames_in_world
    from stages.scene.objects import get_object
    from stages.metrics.lsr import lsr_of_runs, oracle_surface_samples

    model = get_object("hammer")
    pose = np.eye(4)
    pose[:3, :3] = model.rest_poses["lying"]
    pose[:3, 3] = [0.1, 0.0, model.resting_height(pose[:3, :3])]
    capture = {"objects": [{"name": "hammer", "world_from_object": pose.tolist(), "scale": [1, 1, 1],
                            "frames": frames_in_world(model, pose)}]}
    points, _, part = oracle_surface_samples("hammer", pose, "hammer_handle")
    fitted = local_frame("hold", "rod", points, points[part], points[part].mean(axis=0))
    p2, p3 = template_keypoints(fitted.p1, fitted.world_from_local, TEMPLATE)
    frame = {"kappa": "hold", "tau": "rod", "R": fitted.world_from_local.tolist(),
             "p1": fitted.p1.tolist(), "p2": p2.tolist(), "p3": p3.tolist()}
    klp = {"tool": "hammer", "g_a": "hammer_handle", "kappa": "hold", "tau": "rod"}
    table = lsr_of_runs([(capture, klp, frame), (capture, dict(klp, tool="drill"), frame)])
    assert table["per_intent"]["hold"] == 0.5
    assert table["trials"][0]["success"] and "not in the capture" in table["trials"][1]["error"]
