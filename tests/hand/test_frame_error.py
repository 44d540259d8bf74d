"""The frame-error diagnostic (stages/hand/frame_error.py): the error it reports is the one
that moves the ideal grasp onto the pipeline's, and it finds a grasp's scene upstream."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.store import Store
from stages.hand.fsr_cases import combination_case
from stages.hand.frame_error import find_key, moved, upstream, variants, wrist, wrist_error


@pytest.fixture(scope="module")
def ideal():
    return combination_case("hold", "drill")[2]


def test_moving_the_ideal_by_the_reported_error_gives_the_grasp_back(ideal):
    rotvec, shift = np.radians([6.5, -4.7, 2.8]), np.array([-0.0076, 0.0032, 0.0065])
    grasp = moved(ideal, rotvec, shift)
    got_rotvec, got_shift = wrist_error(ideal, grasp)
    assert np.allclose(got_rotvec, rotvec) and np.allclose(got_shift, shift)
    # the turn is about p1: a pure turn leaves the functional point where it was
    assert np.allclose(wrist(moved(ideal, rotvec, np.zeros(3)))[1], wrist(ideal)[1])
    # T stays the palm heel, L13 behind p1 along the approach
    R, p1 = wrist(grasp)
    assert np.isclose(np.linalg.norm(np.asarray(grasp["T"]) - p1),
                      np.linalg.norm(np.asarray(ideal["T"]) - wrist(ideal)[1]))
    assert np.allclose((p1 - np.asarray(grasp["T"])) / np.linalg.norm(p1 - grasp["T"]), R[:, 2])


def test_the_variants_split_the_error_into_its_parts(ideal):
    rotvec, shift = np.radians([3.0, 0.0, -2.0]), np.array([0.004, 0.0, 0.0])
    out = variants(ideal, moved(ideal, rotvec, shift))
    assert out["ideal"] is ideal
    r, s = wrist_error(ideal, out["ideal, turned about wrist x only"])
    assert np.allclose(r, [rotvec[0], 0, 0]) and np.allclose(s, 0)
    r, s = wrist_error(ideal, out["ideal, p1 shift only"])
    assert np.allclose(r, 0) and np.allclose(s, shift)
    r, s = wrist_error(ideal, out["ideal, whole turn"])
    assert np.allclose(r, rotvec) and np.allclose(s, 0)


def test_the_capture_is_found_upstream_of_a_grasp(tmp_path):
    store = Store(tmp_path)
    chain = {"grasp": ("g" * 64, {"frame": "f" * 64, "klp": "k" * 64}),
             "frame": ("f" * 64, {"query": "q" * 64}), "klp": ("k" * 64, {}),
             "query": ("q" * 64, {"splat": "s" * 64}), "splat": ("s" * 64, {"capture": "c" * 64})}
    for stage, (key, inputs) in chain.items():
        folder = store.folder(stage, key)
        folder.mkdir(parents=True)
        (folder / "meta.json").write_text(json.dumps({"inputs": inputs}))
    assert find_key(store, "grasp", "ggg") == "g" * 64
    assert upstream(store, "grasp", "g" * 64, "capture") == "c" * 64
    assert upstream(store, "grasp", "g" * 64, "klp") == "k" * 64
    with pytest.raises(SystemExit, match="no sfm artifact"):
        upstream(store, "grasp", "g" * 64, "sfm")
    with pytest.raises(SystemExit, match="0 grasp artifacts"):
        find_key(store, "grasp", "abc")
