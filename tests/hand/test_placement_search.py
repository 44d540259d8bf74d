"""The placement search tool (stages/hand/placement_search.py) on a tiny budget, and a hold grasp
calibrated with it lifting the bottle."""
from __future__ import annotations

import numpy as np
import pytest

from stages.hand.execute import SimExecParams, execute_grasp, hand_base_pose
from stages.hand.library import CTRL_HIGH, CTRL_LOW
from stages.hand.placement_search import (SearchParams, calibration_entry, current_placement,
                                          load_case, perturb, placement_in_place,
                                          power_starts, search)
from stages.hand.templates import wrist_from_hand_base

TINY = SearchParams(candidates=2, local=1, trials=1, seed=3)


@pytest.fixture(scope="module")
def hammer():
    return load_case("hold_hammer")


def test_a_tiny_search_is_no_worse_than_its_start_and_deterministic(hammer):
    first = search(hammer, [current_placement(hammer)], TINY, progress=False)
    again = search(hammer, [current_placement(hammer)], TINY, progress=False)
    assert len(first.scores) == 1 + TINY.candidates + TINY.local
    assert first.best.score >= first.start.score
    assert np.array_equal(first.best.world_from_hand_base, again.best.world_from_hand_base)
    assert np.array_equal(first.best.J, again.best.J) and first.scores == again.scores
    other = search(hammer, [current_placement(hammer)], SearchParams(candidates=1, local=0,
                                                                     trials=1, seed=4),
                   progress=False)
    assert other.scores[0] == first.scores[0]  # the start is scored on the same trials


def test_candidates_stay_in_their_ranges(hammer):
    start = current_placement(hammer)
    rng = np.random.default_rng(0)
    params = SearchParams(shift_m=0.02, turn_deg=15.0, joint_rad=0.3)
    p1 = hammer.p1
    for _ in range(50):
        cand = perturb(hammer, start, rng, params)
        assert np.all(cand.J >= CTRL_LOW) and np.all(cand.J <= CTRL_HIGH)
        assert np.all(np.abs(cand.J - start.J) <= 0.3 + 1e-9)
        rot = cand.world_from_hand_base[:3, :3] @ start.world_from_hand_base[:3, :3].T
        angle = np.degrees(np.arccos(np.clip((np.trace(rot) - 1) / 2, -1, 1)))
        assert angle <= 15.0 + 1e-6
        # a turn about p1 plus a shift of at most 2 cm per wrist axis
        moved = p1 + rot @ (start.world_from_hand_base[:3, 3] - p1)
        assert np.linalg.norm(cand.world_from_hand_base[:3, 3] - moved) <= np.sqrt(3) * 0.02 + 1e-9


def test_the_candidate_placement_is_executed_and_then_removed(hammer):
    g = dict(hammer.grasp, scoop=False)  # the template placement, not the lying part's scoop
    before = wrist_from_hand_base(g["grasp_type"], "none", g["part"])
    target = hand_base_pose(g).copy()
    target[:3, 3] += [0.0, 0.0, 0.05]
    with placement_in_place(hammer, target):
        assert np.allclose(hand_base_pose(g), target)
    assert np.array_equal(wrist_from_hand_base(g["grasp_type"], "none", g["part"]), before)


def test_the_calibration_entry_reproduces_the_placement(hammer):
    from stages.hand.calibrate import wrist_from_points
    from stages.hand.templates import hand_template

    start = current_placement(hammer)
    entry = calibration_entry(hammer, start, "test")
    wrist = wrist_from_points(np.asarray(entry["p1"]), np.asarray(entry["local_frame"]),
                              hand_template("grasptype_2", "none"))
    assert np.allclose(wrist, hammer.world_from_wrist, atol=1e-5)


@pytest.mark.slow
def test_the_calibrated_hold_grasp_lifts_the_bottle():
    # ideal keypoints, the stored grasptype_7 calibration (a placement_search result),
    # friction 0.75, no jitter: lifted, held 2 s, kept under the six gravity directions
    bottle = load_case("hold_bottle")
    v = execute_grasp(bottle.objects, bottle.target, bottle.grasp,
                      SimExecParams(render=False, friction=0.75)).verdict
    assert v["checks"]["lifted"] and v["checks"]["held_2s"], v
    assert v["rise_m"] >= 0.10 and v["hold_drift_m"] <= 0.01
    assert v["success"] and v["checks"]["gravity_6dir"]


def test_power_seeds_face_the_part_and_tilt_about_its_axis(hammer):
    flat = power_starts(hammer)
    tilted = power_starts(hammer, tilts_deg=(0.0, 20.0))
    assert len(tilted) == 2 * len(flat)
    assert np.allclose(tilted[0].world_from_hand_base, flat[0].world_from_hand_base)
    approach = hammer.world_from_wrist[:3, 2]
    palm = -flat[0].world_from_hand_base[:3, 0]  # the palm faces -x of the hand base
    assert np.allclose(palm, approach)
    fingers = -tilted[1].world_from_hand_base[:3, 2]
    assert np.degrees(np.arcsin(fingers @ approach)) == pytest.approx(20.0, abs=1e-6)


def test_frame_errors_turn_about_p1_within_their_bounds_and_repeat(hammer):
    from stages.hand.placement_search import frame_errors

    errs = frame_errors(hammer, 20, 5.0, 0.004, seed=7)
    assert all(np.array_equal(a, b) for a, b in zip(errs, frame_errors(hammer, 20, 5.0, 0.004, 7)))
    wrist, p1 = hammer.world_from_wrist, hammer.p1
    l13 = np.linalg.norm(p1 - wrist[:3, 3])
    angles = []
    for e in errs:
        rot = e[:3, :3] @ wrist[:3, :3].T
        angles.append(np.degrees(np.arccos(np.clip((np.trace(rot) - 1) / 2, -1, 1))))
        erred_p1 = e[:3, 3] + e[:3, 2] * l13          # p1 rides on the erred wrist's z
        assert np.all(np.abs(erred_p1 - p1) <= 0.004 + 1e-9)
    assert max(angles) <= 5.0 + 1e-6 and max(angles) > 2.0
    assert all(np.allclose(e, wrist) for e in frame_errors(hammer, 3, 0.0, 0.0, seed=7))


def test_a_placement_scored_under_frame_errors_moves_the_hand_with_the_frame(hammer, monkeypatch):
    import stages.hand.placement_search as ps

    seen = []
    real = ps.evaluate_fsr

    def spy(objects, target, grasp, **kw):
        seen.append(hand_base_pose(grasp))
        return real(objects, target, grasp, **kw)

    monkeypatch.setattr(ps, "evaluate_fsr", spy)
    start = current_placement(hammer)
    scored = ps.evaluate_placement(hammer, start, 2, 1, SimExecParams(render=False),
                                   frame_turn_deg=5.0, frame_shift_m=0.004)
    assert len(seen) == 2 and 0.0 <= scored.fsr <= 1.0
    for wrist, pose in zip(ps.frame_errors(hammer, 2, 5.0, 0.004, 1), seen):
        # the hand keeps the placement's pose relative to each erred wrist frame
        expected = wrist @ np.linalg.inv(hammer.world_from_wrist) @ start.world_from_hand_base
        assert np.allclose(pose, expected, atol=1e-9)
