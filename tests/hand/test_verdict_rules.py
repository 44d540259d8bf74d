"""Verdict rules on hand-made rollouts: the open turn, the hold's penetration bound, the
in-place click, the table's; the six directions of the gravity test; unstable runs."""
import numpy as np
from scipy.spatial.transform import Rotation

from stages.hand.phases import PHASES, Rollout
from stages.hand.verdicts import GRAVITY_TESTS, gravity_directions, judge

CAP_RANGE = (-2 * np.pi, 2 * np.pi)


def _rollout(turn_by_phase: dict[str, float], rise_m: float = 0.0,
             penetration_m: float = 0.0, push_m: float = 0.0,
             table_penetration_m: float = 0.0) -> Rollout:
    """Ten samples per phase; the cap angle moves linearly by turn_by_phase[phase] (rad) in
    that phase; hand and object rise together by rise_m in the lift and stay put in the
    hand; the hand sinks penetration_m into the object from the coarse grasp on; the object
    (not the hand) slides push_m along x in the functional phase; the hand is
    table_penetration_m into the table in the coarse grasp."""
    r = Rollout()
    q = 0.0
    for index, name in enumerate(PHASES):
        for _ in range(10):
            q += turn_by_phase.get(name, 0.0) / 10
            pose = np.eye(4)
            pose[2, 3] = rise_m if index >= PHASES.index("lift") else 0.0
            r.time_s.append(len(r.time_s) * 0.01)
            r.phase.append(index)
            r.qpos_hand.append(np.zeros(12))
            r.ctrl.append(np.zeros(6))
            r.hand_pose.append(pose.copy())
            if index >= PHASES.index("functional"):
                pose[0, 3] = push_m * (1.0 if index > PHASES.index("functional")
                                       else 0.5)
            r.object_pose.append(pose)
            r.functional_q.append(q)
            r.contact_force.append(np.zeros(6))
            r.penetration_m.append(penetration_m if index >= PHASES.index("coarse grasp")
                                   else 0.0)
            r.table_penetration_m.append(table_penetration_m
                                         if index == PHASES.index("coarse grasp") else 0.0)
        r.phase_end_index[name] = len(r.phase) - 1
    return r


def _opened(turns, direction):
    verdict = judge(_rollout(turns), "open", CAP_RANGE, None, open_direction=direction)
    return verdict["checks"]["opened"], verdict["functional_travel"]


def test_a_turn_by_the_twist_in_its_direction_opens():
    assert _opened({"functional": np.radians(45)}, +1.0)[0]
    assert _opened({"functional": -np.radians(45)}, -1.0)[0]


def test_a_turn_before_the_twist_or_against_it_does_not():
    # fingers spinning a loose cap while they close, then a twist that does nothing
    opened, travel = _opened({"coarse grasp": np.radians(60), "tighten": np.radians(20)}, +1.0)
    assert not opened and abs(travel) < 1e-9
    # a twist that turns the cap the wrong way (closing it)
    assert not _opened({"functional": -np.radians(45)}, +1.0)[0]
    # without a known direction either way counts, still only from the twist on
    assert _opened({"functional": -np.radians(45)}, None)[0]
    assert not _opened({"approach": np.radians(90)}, None)[0]


def test_a_hold_that_sinks_the_object_into_the_hand_is_no_hold():
    gravity = {"identity": True}
    lifted = judge(_rollout({}, rise_m=0.15, penetration_m=0.002), "hold", None, gravity)
    assert lifted["checks"]["held_2s"] and lifted["success"]
    squeezed = judge(_rollout({}, rise_m=0.15, penetration_m=0.03), "hold", None, gravity)
    assert not squeezed["checks"]["held_2s"] and not squeezed["success"]
    assert squeezed["penetration_m"] == 0.03


def test_a_simulation_that_ran_away_or_diverged_succeeds_at_nothing():
    """An object carried 5 m up with the hand (a run-away state) or a rollout MuJoCo reset
    for diverging accelerations is unstable, and neither holds nor opens however its numbers
    read; the same 15 cm lift without a divergence holds."""
    gravity = {"identity": True}
    steady = judge(_rollout({}, rise_m=0.15), "hold", None, gravity)
    assert steady["success"] and steady["checks"]["stable"]
    away = judge(_rollout({}, rise_m=5.0), "hold", None, gravity)
    assert away["checks"]["held_2s"] and not away["checks"]["stable"] and not away["success"]
    reset = judge(_rollout({}, rise_m=0.15), "hold", None, gravity, diverged=1)
    assert not reset["checks"]["stable"] and not reset["success"]
    spun = judge(_rollout({"functional": np.radians(60)}), "open", CAP_RANGE, None,
                 open_direction=+1.0, diverged=1)
    assert spun["checks"]["opened"] and not spun["success"]


BUTTON_RANGE = (0.0, 0.004)  # a mouse button's travel, m


def _click(**kw):
    return judge(_rollout(**kw), "click", BUTTON_RANGE, None, in_place=True)


def test_an_in_place_click_needs_the_button_down_and_the_tool_left_where_it_lay():
    clicked = _click(turn_by_phase={"functional": 0.003})
    assert clicked["success"] and clicked["checks"]["in_place"]
    assert not clicked["checks"]["lifted"]  # nothing is lifted, yet the tool counts as held
    assert not _click(turn_by_phase={"functional": 0.001})["checks"]["pressed"]
    # the button pressed while the tool was pushed 2 cm across the table: no click
    pushed = _click(turn_by_phase={"functional": 0.003}, push_m=0.02)
    assert not pushed["checks"]["held_2s"] and not pushed["success"]
    # a lifting click (not in place) of the same rollout fails: the tool never rose
    lifted = judge(_rollout({"functional": 0.003}), "click", BUTTON_RANGE, None)
    assert not lifted["success"]


def test_a_grasp_that_goes_through_the_table_fails_every_kind():
    gravity = {"identity": True}
    hold = judge(_rollout({}, rise_m=0.15), "hold", None, gravity)
    through = judge(_rollout({}, rise_m=0.15, table_penetration_m=0.02), "hold", None, gravity)
    assert hold["success"] and hold["checks"]["table_clear"]
    assert through["checks"]["held_2s"] and not through["checks"]["table_clear"]
    assert not through["success"] and through["table_penetration_peak_m"] == 0.02
    # a few millimetres of soft contact against the table are no fault
    assert judge(_rollout({}, rise_m=0.15, table_penetration_m=0.004), "hold", None,
                 gravity)["success"]
    assert not _click(turn_by_phase={"functional": 0.003}, table_penetration_m=0.03)["success"]
    opened = judge(_rollout({"functional": np.radians(45)}, table_penetration_m=0.02), "open",
                   CAP_RANGE, None, open_direction=+1.0)
    assert opened["checks"]["opened"] and not opened["success"]


def _turned_in_hold(rotation: np.ndarray) -> Rollout:
    """A held rollout whose object turns by ``rotation`` [3, 3] from the lift on."""
    r = _rollout({}, rise_m=0.12)
    for i, phase in enumerate(r.phase):
        if phase >= PHASES.index("lift"):
            r.object_pose[i][:3, :3] = rotation
    return r


def test_hold_tilt_reports_how_far_the_object_leans_not_its_spin():
    a = np.radians(50)
    tip = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    spin = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    tipped = judge(_turned_in_hold(tip), "hold", None, {"identity": True})
    assert abs(tipped["hold_tilt_deg"] - 50.0) < 0.1
    assert tipped["success"]          # reported, not judged: the hold rules are the issue's
    assert judge(_turned_in_hold(spin), "hold", None, {"identity": True})["hold_tilt_deg"] == 0.0


def test_gravity_along_minus_y_takes_dexgraspnets_six_rotations():
    """With the lifted gravity along the hand's -y, as in DexGraspNet's validator, the six
    directions are its z and x test rotations of that gravity: -y, +y, +-x and +-z."""
    g = np.array([0.0, -9.81, 0.0])
    dirs = gravity_directions(g)
    for name, (axis, angle) in GRAVITY_TESTS.items():
        rotation = Rotation.from_euler(axis, angle).as_matrix()
        assert np.allclose(dirs[name], rotation @ g, atol=1e-9), name


def test_a_palm_down_grasp_is_tested_along_all_six_hand_axes():
    """A lying part scooped palm down lifts against gravity along the hand's -x. Rotated about
    the hand's own x that gravity would not move (three of the six tests would repeat the
    lifted one and gravity along the fingers would never be tried); the six directions are
    the hand's +-x, +-y and +-z."""
    g = 9.81 * np.array([-0.996, 0.0, -0.09]) / np.linalg.norm([-0.996, 0.0, -0.09])
    dirs = np.array(list(gravity_directions(g).values()))
    assert np.allclose(dirs[0], g)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 9.81)
    gram = dirs @ dirs.T / 9.81 ** 2
    # each direction is the reverse of exactly one other and orthogonal to the other four
    assert np.allclose(np.sort(gram, axis=1), [[-1, 0, 0, 0, 0, 1]] * 6, atol=1e-9)
    along_fingers = np.abs(dirs[:, 2]).max() / 9.81
    assert along_fingers > 0.99
