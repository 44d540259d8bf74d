"""The grasp library (F2F) and the hand three-point templates."""
from __future__ import annotations

import numpy as np
import pytest

from stages.hand import f2f, hand_template, load_grasp_library, wrist_from_hand_base
from stages.hand.library import CTRL_HIGH, GRASP_TYPES
from stages.hand.templates import frame_from_points, place_p2_p3, template_from_points


def test_library_has_all_14_grasp_types_within_limits():
    lib = load_grasp_library()
    assert sorted(lib["grasp_types"]) == sorted(GRASP_TYPES)
    for g in GRASP_TYPES:
        J, F, plan = f2f(g, "medium")
        assert J.shape == (6,) and F.shape == (6,)
        assert np.all(J >= 0) and np.all(J <= CTRL_HIGH)
        assert np.all(J + plan["tighten_delta"] <= CTRL_HIGH + 1e-9)
        assert np.all((F > 0) & (F <= 10.0))


def test_tool_use_grasps_do_not_tighten_and_have_a_press_motion():
    for g in ("grasptype_1", "grasptype_3", "grasptype_10"):
        _, _, plan = f2f(g, "strong")
        assert plan["tool_use"] and not np.any(plan["tighten_delta"])
        assert np.any(~np.isnan(plan["press_targets"]))
    _, _, plan = f2f("grasptype_7", "strong")
    # a hold tightens every finger that is not at its limit already
    fingers = slice(2, 6)
    at_limit = plan["targets"][fingers] >= CTRL_HIGH[fingers] - 1e-9
    assert not plan["tool_use"] and np.any(plan["tighten_delta"][fingers] > 0)
    assert np.all((plan["tighten_delta"][fingers] > 0) | at_limit)
    _, _, plan = f2f("grasptype_12", "medium")
    assert plan["twist_rad"] > 0


def test_force_profiles_scale_the_functional_finger():
    _, strong, _ = f2f("grasptype_1", "strong", "index_finger")
    _, weak, _ = f2f("grasptype_1", "weak", "index_finger")
    index = 2
    assert weak[index] < strong[index]
    _, weak_thumb, _ = f2f("grasptype_3", "weak", "thumb")
    assert weak_thumb[0] == weak_thumb[1] < weak_thumb[2]


def test_unknown_grasp_type_or_force_is_rejected():
    with pytest.raises(ValueError, match="grasptype_99"):
        f2f("grasptype_99", "strong")
    with pytest.raises(ValueError, match="unknown force"):
        f2f("grasptype_1", "brutal")


def test_template_arithmetic_round_trips():
    rng = np.random.default_rng(0)
    t = hand_template("grasptype_1", "index_finger")
    p = t["points_hand"]
    measured = template_from_points(*(np.asarray(p[k]) for k in ("p1", "p2", "p3")))
    for k in ("L12", "L13", "L23", "A1"):
        assert measured[k] == pytest.approx(t[k], abs=1e-4)
    # The frame stage's rule puts p2, p3 so that the triangle has the template's edges.
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    p1 = rng.normal(size=3)
    p2, p3 = place_p2_p3(p1, q, t)
    again = template_from_points(p1, p2, p3)
    for k in ("L12", "L13", "L23", "A1"):
        assert again[k] == pytest.approx(t[k], abs=1e-4)  # the YAML keeps 0.01 mm
    # The wrist frame's z runs from p3 to p1 and is the local frame's z.
    wrist = frame_from_points(p1, p2, p3)
    np.testing.assert_allclose(wrist[:3, 2], q[:, 2], atol=1e-9)
    np.testing.assert_allclose(wrist[:3, 3], p3)
    assert np.linalg.det(wrist[:3, :3]) == pytest.approx(1.0)


def test_uncalibrated_wrist_from_hand_base_puts_the_hand_points_on_the_keypoints():
    # grasptype_13 (no benchmark task) keeps its template placement; calibrated types do not
    t = hand_template("grasptype_13", "none")
    assert t.get("calibrated") is None
    pts = {k: np.append(np.asarray(v), 1.0) for k, v in t["points_hand"].items()}
    world_from_wrist = frame_from_points(np.array([0.1, 0.2, 0.3]),
                                         np.array([0.1, 0.15, 0.25]), np.array([0.0, 0.2, 0.2]))
    # Keypoints that match the template's shape: take them from the hand itself.
    hand = world_from_wrist @ wrist_from_hand_base("grasptype_13", "none")
    p1, p2, p3 = ((hand @ pts[k])[:3] for k in ("p1", "p2", "p3"))
    wrist = frame_from_points(p1, p2, p3)
    np.testing.assert_allclose(wrist, world_from_wrist, atol=1e-4)  # YAML keeps 6 digits


def test_templates_differ_by_functional_finger_and_are_hand_sized():
    index = hand_template("grasptype_1", "index_finger")
    thumb = hand_template("grasptype_1", "thumb")
    assert index["L13"] != pytest.approx(thumb["L13"], abs=1e-3)
    for g in GRASP_TYPES:
        t = hand_template(g, "index_finger")
        assert 0.03 < t["L12"] < 0.2 and 0.03 < t["L13"] < 0.2


def test_remeasuring_a_template_keeps_its_object_calibrations():
    # grasptype_1's spray-trigger placement lives in calibrated_parts; a re-measurement of the
    # posture must carry it over with the type's general calibration
    from stages.hand.measure_templates import keep_calibrations
    from stages.hand.templates import load_templates

    stored = load_templates()["grasptype_1"]
    assert "spray_bottle_button" in stored["index_finger"]["calibrated_parts"]
    measured = {finger: {"L12": t["L12"]} for finger, t in stored.items()}
    merged = keep_calibrations(measured, stored)
    for finger, t in stored.items():
        for key in ("calibrated", "calibrated_parts", "placement_offset"):
            assert merged[finger].get(key) == t.get(key), (finger, key)


def test_every_template_is_measured_in_its_grasp_types_library_posture():
    # data/grasps/templates.yaml must be re-measured (stages.hand.measure_templates, then
    # stages.hand.calibrate) whenever a posture in data/grasps/library.yaml changes
    from stages.hand.templates import load_templates

    templates = load_templates()
    for g in GRASP_TYPES:
        J = f2f(g, "strong")[0]
        for finger, t in templates[g].items():
            assert np.allclose(t["posture"], J, atol=1e-3), (g, finger, t["posture"], J)


def test_a_re_expressed_calibration_keeps_the_approach_it_was_found_with():
    # the sprayer's press placement was searched approaching along object +y and re-expressed
    # on the head's forward axis (17 deg away): the stored approach_wrist turns the wrist z back
    from stages.hand.calibrate import CALIBRATIONS, calibrate, wrist_from_points
    from stages.hand.templates import approach_in_wrist

    assert np.allclose(approach_in_wrist("grasptype_13", "none"), [0.0, 0.0, 1.0])
    key = ("grasptype_1", "index_finger", "spray_bottle_button")
    entry = CALIBRATIONS[key]
    local_frame = np.asarray(entry["local_frame"])
    approach = approach_in_wrist(*key)
    stored = calibrate(*key[:2], entry)
    assert np.allclose(stored["approach_wrist"], approach, atol=1e-6)
    wrist = wrist_from_points(np.asarray(entry["p1"]), local_frame, hand_template(*key[:2]))
    world = wrist[:3, :3] @ approach
    assert np.allclose(world, entry["approach_world"], atol=1e-5)
    assert np.degrees(np.arccos(np.clip(local_frame[:, 2] @ world, -1, 1))) > 15.0
    # with no approach_world the calibration leaves the approach at the wrist z
    plain = calibrate(*key[:2], {k: v for k, v in entry.items() if k != "approach_world"})
    assert "approach_wrist" not in plain


def test_each_placement_names_the_wrist_mount_it_works_with(tmp_path, monkeypatch):
    from stages.hand import library

    assert library.calibrated_wrist("grasptype_7", "drill_handle") == "impedance"
    assert library.calibrated_wrist("grasptype_10", "mouse_button") == "rigid"  # the default
    assert library.calibrated_wrist("grasptype_7", scoop=True) == "rigid"  # lying_scoop's
    text = library.LIBRARY_YAML.read_text().replace("wrist: impedance  # valve",
                                                    "wrist: springy  # valve")
    assert "springy" in text
    bad = tmp_path / "library.yaml"
    bad.write_text(text)
    monkeypatch.setattr(library, "LIBRARY_YAML", bad)
    library.load_grasp_library.cache_clear()
    try:
        with pytest.raises(ValueError, match="grasptype_12.wrist"):
            library.load_grasp_library()
    finally:
        monkeypatch.undo()
        library.load_grasp_library.cache_clear()
