"""The table scoop of a lying part (stages/hand/scoop.py) and its grid probe
(stages/hand/lying_grid.py): which holds scoop, where the hand goes, and that the sweep is what
lifts the lying flashlight."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stages.hand.execute import SimExecParams, execute_grasp, grasp_p1, hand_base_pose, lying_scoop
from stages.hand.lying_grid import GridPoint, evaluate_point, lying_axis
from stages.hand.placement_search import load_case
from stages.hand.scoop import (ScoopPosture, is_lying_hold, scoop_hand_pose, scoop_p1_in_hand,
                               scoop_posture)

NOMINAL = SimExecParams(render=False)


@pytest.fixture(scope="module")
def flashlight():
    return load_case("hold_flashlight")


def test_only_holds_of_lying_rods_and_handles_scoop(flashlight):
    down, side = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    tilted = np.array([np.sin(np.radians(20)), 0.0, -np.cos(np.radians(20))])
    assert is_lying_hold("hold", "rod", down) and is_lying_hold("hold", "handle", tilted)
    assert not is_lying_hold("hold", "rod", side)          # a standing part: from the side
    assert not is_lying_hold("click", "rod", down)
    assert not is_lying_hold("hold", "surface", down)
    assert lying_scoop(flashlight.grasp) is not None
    assert lying_scoop(dict(flashlight.grasp, scoop=False)) is None
    assert lying_scoop(load_case("hold_bottle").grasp) is None


@pytest.mark.parametrize("tilt", [0.0, 8.0, -20.0])
def test_the_scoop_pose_puts_p1_at_its_hand_point_palm_down_along_the_axis(tilt):
    p1, axis = np.array([0.1, -0.05, 0.03]), np.array([0.6, 0.8, 0.0])
    posture = replace(scoop_posture(None), tilt_deg=tilt)
    pose = scoop_hand_pose(p1, axis, posture)
    hand_from_world = np.linalg.inv(pose)
    assert np.allclose(hand_from_world[:3, :3] @ p1 + hand_from_world[:3, 3],
                       scoop_p1_in_hand(p1, posture))
    rot = pose[:3, :3]
    assert np.allclose(rot.T @ rot, np.eye(3)) and np.isclose(np.linalg.det(rot), 1.0)
    assert np.isclose(rot[:, 1] @ axis, 1.0)                # index-little line along the part
    palm_normal, fingers = -rot[:, 0], -rot[:, 2]
    assert np.isclose(palm_normal[2], -np.cos(np.radians(tilt)))
    assert np.sign(round(fingers[2], 9)) == -np.sign(tilt)   # positive tilt: fingertips down


def test_a_table_depth_keeps_the_hand_at_one_height_above_the_table():
    posture = replace(scoop_posture(None), tilt_deg=0.0, table_depth_m=-0.066)
    axis = np.array([1.0, 0.0, 0.0])
    for height in (0.02, 0.04):          # a thin and a thick part's top above the table
        p1 = np.array([0.0, 0.0, height])
        assert np.isclose(scoop_p1_in_hand(p1, posture)[0], -0.066 + height)
        pose = scoop_hand_pose(p1, axis, posture)
        assert np.isclose(pose[2, 3], 0.066)   # the hand base 6.6 cm above the table top
    fixed = replace(posture, table_depth_m=None)
    assert np.allclose(scoop_p1_in_hand(np.array([0.0, 0.0, 0.04]), fixed), fixed.p1_in_hand)


def test_a_lying_hold_is_placed_by_its_scoop(flashlight):
    posture = lying_scoop(flashlight.grasp)
    expected = scoop_hand_pose(grasp_p1(flashlight.grasp), flashlight.world_from_wrist[:3, 0],
                               posture)
    assert np.allclose(hand_base_pose(flashlight.grasp), expected)


def test_a_bad_posture_is_refused():
    entry = scoop_posture(None).as_dict()
    with pytest.raises(ValueError, match="preshape"):
        ScoopPosture.from_dict(dict(entry, preshape=[1.3, 0.9, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="sweep_m"):
        ScoopPosture.from_dict(dict(entry, sweep_m=[0.0, -0.06]))


def test_the_sweep_is_what_lifts_the_lying_flashlight(flashlight):
    scooped = execute_grasp(flashlight.objects, flashlight.target, flashlight.grasp, NOMINAL)
    assert scooped.verdict["checks"]["held_2s"] and scooped.verdict["rise_m"] > 0.10
    # the scoop's first control step is its own pre-grasp posture
    assert np.allclose(scooped.rollout.ctrl[0], lying_scoop(flashlight.grasp).preshape)
    still = dict(lying_scoop(flashlight.grasp).as_dict(), sweep_m=[0.0, 0.0, 0.0])
    closed = execute_grasp(flashlight.objects, flashlight.target,
                           dict(flashlight.grasp, scoop=still), NOMINAL)
    assert not closed.verdict["checks"]["held_2s"] and closed.verdict["rise_m"] < 0.05


def test_the_pliers_own_scoop_lifts_them_where_the_default_does_not():
    """The pliers' handle has its own library posture (table closer, fingers at their limit,
    shorter sweep): on the nominal lying pliers it lifts them and keeps them through the
    six gravity directions; the default posture leaves them on the table."""
    pliers = load_case("hold_pliers")
    assert lying_scoop(pliers.grasp) == scoop_posture("pliers_handle") != scoop_posture(None)
    own = execute_grasp(pliers.objects, pliers.target, pliers.grasp, NOMINAL).verdict
    assert own["success"] and own["rise_m"] > 0.10
    default = dict(pliers.grasp, scoop=scoop_posture(None).as_dict())
    left = execute_grasp(pliers.objects, pliers.target, default, NOMINAL).verdict
    assert not left["checks"]["held_2s"] and left["rise_m"] < 0.05


def test_the_umbrellas_own_scoop_keeps_it_in_six_directions_where_the_default_does_not():
    """The umbrella's handle has its own posture (1 cm further toward the handle's end, the
    thumb lower, a 3 cm sweep; session 37, against the gravity test's six orthogonal
    directions): the nominal lying umbrella is lifted and stays in the hand in all six
    gravity directions; with the default posture it is not even lifted."""
    umbrella = load_case("hold_umbrella")
    assert lying_scoop(umbrella.grasp) == scoop_posture("umbrella_handle")
    own = execute_grasp(umbrella.objects, umbrella.target, umbrella.grasp, NOMINAL).verdict
    assert own["success"] and own["checks"]["gravity_6dir"] and own["rise_m"] > 0.10
    default = dict(umbrella.grasp, scoop=scoop_posture(None).as_dict())
    left = execute_grasp(umbrella.objects, umbrella.target, default, NOMINAL).verdict
    assert not left["success"] and not left["checks"]["gravity_6dir"]


def test_the_hammers_scoop_keeps_it_toward_the_palm_where_its_earlier_one_did_not():
    """The hammer handle's posture (session 37: 2 cm further toward the handle's end, the
    thumb lower, against the six orthogonal gravity directions) keeps the nominal hammer in
    all six; its session-21 posture lifted it but lost it with gravity toward the palm
    (z_pi)."""
    hammer = load_case("hold_hammer")
    assert lying_scoop(hammer.grasp) == scoop_posture("hammer_handle")
    own = execute_grasp(hammer.objects, hammer.target, hammer.grasp, NOMINAL).verdict
    assert own["success"] and own["checks"]["gravity_6dir"]
    earlier = ScoopPosture(2.0, (-0.034, 0.005, -0.125), (1.3, 0.3, 0.5, 0.5, 0.5, 0.5),
                           (1.3, 0.52, 1.34, 1.34, 1.34, 1.34), (10.0,) * 6, (0.0, 0.0, -0.06),
                           table_depth_m=-0.063)
    lost = execute_grasp(hammer.objects, hammer.target,
                         dict(hammer.grasp, scoop=earlier.as_dict()), NOMINAL).verdict
    assert lost["checks"]["held_2s"] and not lost["checks"]["gravity"]["z_pi"]


def test_a_point_far_above_the_part_holds_nothing(flashlight):
    point = GridPoint(8.0, (-0.20, 0.005, -0.125), 0.3, 0.52, 0.5, 1.2, 10.0, -0.06)
    res = evaluate_point(flashlight, point, trials=1, seed=1)
    assert res["fsr"] == 0.0 and res["hold_rate"] == 0.0 and res["score"] < 0.1
    assert res["p1_in_hand"] == (-0.20, 0.005, -0.125)


def test_the_end_on_strip_looks_along_the_part(flashlight):
    from stages.hand.lying_grid import end_on_strip

    png, verdict = end_on_strip(flashlight, size=(160, 120))
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and "rise_m" in verdict
    # the same execution through the default camera and through the end-on one
    runs = [execute_grasp(flashlight.objects, flashlight.target, flashlight.grasp,
                          SimExecParams(render_size=(160, 120), strip_view=view))
            for view in (None, (0.0, -3.0, 4.0))]
    assert runs[0].verdict["rise_m"] == runs[1].verdict["rise_m"]
    assert runs[0].strip_png != runs[1].strip_png


def test_a_standing_part_is_refused():
    with pytest.raises(ValueError, match="not lying"):
        lying_axis(load_case("hold_bottle"))
