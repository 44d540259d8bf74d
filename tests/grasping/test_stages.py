"""The frame and grasp stages called as the engine calls them, on a synthetic drill."""
import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.api import Artifact, StageInputError
from stages.frame import FrameParams, frame
from stages.geometry import synthetic
from stages.grasp import GraspParams, grasp

KLP = {"tool": "drill", "task": "press_drill", "g_a": "drill_button", "g_r": "index_finger",
       "g_t": "grasptype_1", "g_f": "strong", "tau": "handle", "kappa": "press"}


def _artifact(stage, arrays, record):
    return Artifact(stage, "0" * 64, Path("/nonexistent"), arrays, record, {})


@pytest.fixture(scope="module")
def query_artifact():
    tool = synthetic.drill(yaw_rad=0.3)
    pts = tool["points"] + np.array([0.0, 0.0, 0.0])
    part = pts[tool["part"]]
    p1 = part[np.argmin(np.linalg.norm(part - part.mean(0), axis=1))]
    return _artifact("query", {"p1": p1, "object_points": pts, "part_points": part,
                               "p1_quat": np.array([1.0, 0, 0, 0]),
                               "p1_log_scales": np.log([0.01, 0.01, 0.001])},
                     {"tool": "drill", "g_a": "drill_button"}), tool


def test_frame_stage_places_p2_p3_with_the_measured_template(query_artifact):
    from stages.hand import hand_template

    art, tool = query_artifact
    out = frame(art, _artifact("klp", {}, KLP), FrameParams())
    rot = out.arrays["R"]
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
    # z is the tool's forward axis, turned only by the template's clearance turn (recorded:
    # grasptype_1's index template reaches 5 mm into this drill's grip unturned)
    angle = np.degrees(np.arccos(rot[:, 2] @ tool["forward_axis"]))
    assert angle == pytest.approx(out.record["template_tilt_deg"], abs=1.0)
    t = hand_template("grasptype_1", "index_finger")
    p1, p2, p3 = (out.arrays[k] for k in ("p1", "p2", "p3"))
    assert np.linalg.norm(p3 - p1) == pytest.approx(t["L13"], abs=1e-9)
    assert np.linalg.norm(p3 - p2) == pytest.approx(t["L23"], abs=1e-4)   # A1 is stored rounded
    assert out.record["z_rule"] == "forward_axis"
    assert out.files["frame.png"][:8] == b"\x89PNG\r\n\x1a\n"


def test_frame_stage_ablation_uses_the_gaussian_normal(query_artifact):
    art, _ = query_artifact
    out = frame(art, _artifact("klp", {}, KLP),
                FrameParams(rule="gaussian_normal", template_max_tilt_deg=0))
    assert out.record["z_rule"] == "gaussian_normal"
    assert abs(abs(out.arrays["R"][2, 2]) - 1.0) < 1e-9       # the Gaussian's short axis is z
    # with the clearance turn (default) the frame tilts only where the template went inside
    turned = frame(art, _artifact("klp", {}, KLP), FrameParams(rule="gaussian_normal"))
    depth = turned.record["template_depth_m"]
    if turned.record["template_tilt_deg"]:
        assert depth["before"] > 0.002 >= depth["after"]
    else:
        np.testing.assert_allclose(turned.arrays["R"], out.arrays["R"])


def test_frame_stage_refuses_an_unknown_row(query_artifact):
    art, _ = query_artifact
    with pytest.raises(StageInputError, match="no local-frame rule"):
        frame(art, _artifact("klp", {}, dict(KLP, kappa="open", tau="surface")), FrameParams())


def test_grasp_stage_wrist_jf_and_reachability(query_artifact):
    art, _ = query_artifact
    klp = _artifact("klp", {}, KLP)
    fr = frame(art, klp, FrameParams())
    out = grasp(_artifact("frame", fr.arrays, fr.record), klp, GraspParams())
    rec = out.record
    json.dumps(rec, allow_nan=False)                     # the engine stores it as JSON
    json.dumps(fr.record, allow_nan=False)
    rot = np.asarray(rec["R"])
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rec["T"], fr.arrays["p3"])
    assert len(rec["J"]) == 6 and len(rec["F"]) == 6
    ik = rec["ik"]
    assert set(ik) >= {"reachable", "residual_m", "q", "grasp", "pregrasp"}
    assert isinstance(ik["reachable"], bool) and len(ik["q"]) == 7
    if ik["reachable"]:
        assert ik["residual_m"] < GraspParams().position_tol_m


def test_grasp_stage_reports_an_unreachable_pose(query_artifact):
    art, _ = query_artifact
    klp = _artifact("klp", {}, KLP)
    fr = frame(art, klp, FrameParams())
    far = dict(fr.arrays)
    for k in ("p1", "p2", "p3"):
        far[k] = far[k] + np.array([2.0, 0.0, 0.0])                 # 2.5 m from the base
    out = grasp(_artifact("frame", far, fr.record), klp, GraspParams(ik_restarts=1))
    assert out.record["ik"]["reachable"] is False
    assert out.record["ik"]["residual_m"] > 0.5


def test_frame_stage_takes_the_next_part_cluster_when_the_template_cannot_clear(query_artifact):
    """The query's most confident part cluster sits where grasptype_1's template stays deep in
    the tool at every turn (the back of the drill's body); its second one is the trigger. The
    frame stage takes the trigger, and with feasible_part off keeps the first."""
    art, tool = query_artifact
    pts = art.arrays["object_points"]
    wrong_p1 = pts[21893]
    wrong = np.linalg.norm(pts - wrong_p1, axis=1) < 0.015
    rank = np.where(wrong, 0, np.where(tool["part"], 1, -1)).astype(np.int16)
    arrays = dict(art.arrays, p1=wrong_p1, part_points=pts[wrong], object_part_rank=rank,
                  part_candidates_p1=np.vstack([wrong_p1, art.arrays["p1"]]))
    ranked = _artifact("query", arrays, art.record)
    klp = _artifact("klp", {}, KLP)
    out = frame(ranked, klp, FrameParams())
    assert out.record["part_candidate"] == 1 and out.record["part_candidates"] == 2
    assert out.record["template_depth_m"]["after"] <= FrameParams().template_clearance_m
    on_trigger = frame(art, klp, FrameParams())          # the trigger as the only cluster
    np.testing.assert_allclose(out.arrays["p1"], on_trigger.arrays["p1"])
    kept = frame(ranked, klp, FrameParams(feasible_part=False))
    assert kept.record["part_candidate"] == 0 and kept.record["part_candidates"] == 1
    assert kept.record["template_depth_m"]["after"] > 0.01
