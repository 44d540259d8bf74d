"""The lying-part grid probe (stages/hand/lying_grid.py): its poses put the part where asked,
and the executor runs the probe's own pre-grasp posture."""
from __future__ import annotations

import numpy as np
import pytest

from stages.hand.execute import SimExecParams, execute_grasp
from stages.hand.lying_grid import GridPoint, evaluate_point, grid_pose, lying_part_axis
from stages.hand.placement_search import load_case


@pytest.fixture(scope="module")
def flashlight():
    return load_case("hold_flashlight")


def test_the_lying_flashlight_axis_is_horizontal_and_its_centre_below_its_top(flashlight):
    centre, axis, radius = lying_part_axis(flashlight)
    assert abs(axis[2]) < 1e-6 and np.isclose(np.linalg.norm(axis), 1.0)
    # the flashlight's body (stages/scene/primitives.py) is a 28 mm cylinder on a 40 mm head
    assert 0.012 < radius < 0.016
    assert np.allclose(centre, flashlight.p1 - [0.0, 0.0, radius])


@pytest.mark.parametrize("tilt", [0.0, 20.0, -20.0])
def test_grid_pose_puts_the_centre_at_the_asked_hand_point(flashlight, tilt):
    centre, axis, _ = lying_part_axis(flashlight)
    at = (-0.05, 0.005, -0.13)
    pose = grid_pose(centre, axis, tilt, at)
    assert np.allclose(np.linalg.inv(pose)[:3, :3] @ centre + np.linalg.inv(pose)[:3, 3], at)
    rot = pose[:3, :3]
    assert np.allclose(rot.T @ rot, np.eye(3)) and np.isclose(np.linalg.det(rot), 1.0)
    assert np.isclose(abs(rot[:, 1] @ axis), 1.0)           # index-little line along the part
    palm_normal, fingers = -rot[:, 0], -rot[:, 2]
    assert np.isclose(palm_normal[2], -np.cos(np.radians(tilt)))  # palm down at tilt 0
    # positive tilt: fingertips down
    assert np.sign(round(fingers[2], 9)) == -np.sign(tilt)


def test_the_executor_runs_the_probe_preshape(flashlight):
    pre = [1.3, 0.33, 0.1, 0.0, 0.0, 0.2]
    grasp = dict(flashlight.grasp, preshape=pre)
    rollout = execute_grasp(flashlight.objects, flashlight.target, grasp,
                            SimExecParams(render=False, gravity_test=False)).rollout
    assert np.allclose(rollout.ctrl[0], pre)
    plain = execute_grasp(flashlight.objects, flashlight.target, flashlight.grasp,
                          SimExecParams(render=False, gravity_test=False)).rollout
    assert not np.allclose(plain.ctrl[0], pre)


def test_a_point_far_above_the_part_holds_nothing(flashlight):
    point = GridPoint(0.0, (-0.20, 0.005, -0.13), 0.3, 0.4, 0.9, 10.0)
    res = evaluate_point(flashlight, point, trials=1, seed=1)
    assert res["fsr"] == 0.0 and res["hold_rate"] == 0.0 and res["score"] < 0.1
    assert res["centre_in_hand"] == (-0.20, 0.005, -0.13)


def test_the_end_on_strip_looks_along_the_part(flashlight):
    from stages.hand.lying_grid import end_on_strip

    point = GridPoint(0.0, (-0.056, 0.005, -0.135), 0.3, 0.35, 0.9, 10.0)
    png, verdict = end_on_strip(flashlight, point, size=(160, 120))
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and "rise_m" in verdict
    # the same execution through the default camera and through the end-on one
    from stages.hand.execute import SimExecParams, execute_grasp
    runs = [execute_grasp(flashlight.objects, flashlight.target, flashlight.grasp,
                          SimExecParams(render_size=(160, 120), strip_view=view))
            for view in (None, (0.0, -3.0, 4.0))]
    assert runs[0].verdict["rise_m"] == runs[1].verdict["rise_m"]
    assert runs[0].strip_png != runs[1].strip_png


def test_a_standing_part_is_refused():
    with pytest.raises(ValueError, match="not lying"):
        lying_part_axis(load_case("hold_bottle"))
