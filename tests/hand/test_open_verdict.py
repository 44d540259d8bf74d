"""The open verdict counts only the turn the twist makes, in the twist's direction."""
import numpy as np

from stages.hand.phases import PHASES, Rollout
from stages.hand.verdicts import judge

CAP_RANGE = (-2 * np.pi, 2 * np.pi)


def _rollout(turn_by_phase: dict[str, float]) -> Rollout:
    """Ten samples per phase; the cap angle moves linearly by turn_by_phase[phase] (rad) in
    that phase; the object stays put in the hand."""
    r = Rollout()
    q = 0.0
    for index, name in enumerate(PHASES):
        for _ in range(10):
            q += turn_by_phase.get(name, 0.0) / 10
            r.time_s.append(len(r.time_s) * 0.01)
            r.phase.append(index)
            r.qpos_hand.append(np.zeros(12))
            r.ctrl.append(np.zeros(6))
            r.object_pose.append(np.eye(4))
            r.hand_pose.append(np.eye(4))
            r.functional_q.append(q)
            r.contact_force.append(np.zeros(6))
            r.penetration_m.append(0.0)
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
