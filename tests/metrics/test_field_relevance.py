"""Relevance metrics of feature maps rendered from a Gaussian field vs the 2D teacher's.

Fast tests run on a small field built here and rendered with the project's rasteriser: a
"drill" of two flat patches (button, body) and a "mug handle" patch in front of a table
plane, each region's Gaussians carrying a one-hot latent that a hand-set decoder maps to the MiniLM embedding of a phrase. The
ground truth is the rendered region label; the teacher maps are an oracle made from that label
(the phrase embedding on each object cell, zero elsewhere), named as such. The slow test runs
the real pipeline (capture -> splat, CI-sized) and the CLI on its store.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stages.metrics import field_relevance as fr
from stages.metrics.parts import NEGATIVES, _gt_cells, all_metrics, relevance

REPO = Path(__file__).resolve().parents[2]
W, H, STRIDE = 64, 48, 4
PHRASES = ("drill button", "drill body", "mug handle", "wooden table")  # regions 0..3
PART_NAMES = ["drill_button", "drill_handle", "drill_body", "mug_handle", "mug_body"]


def _plane(x_range, y_range, depth, spacing):
    xs = np.arange(x_range[0], x_range[1] + 1e-9, spacing)
    ys = np.arange(y_range[0], y_range[1] + 1e-9, spacing)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, depth)], axis=1), spacing


def _camera(shift_x_m: float) -> np.ndarray:
    cfw = np.eye(4)
    cfw[0, 3] = -shift_x_m  # camera moved by +shift along x: the scene slides left
    return cfw


@pytest.fixture(scope="module")
def embeddings():
    from stages.language.text_encoder import encode_texts

    texts = [*PHRASES, *NEGATIVES]
    return dict(zip(texts, encode_texts(texts)))


@pytest.fixture(scope="module")
def scene(embeddings):
    """(capture_arrays, capture_record, sfm_arrays, masks_arrays, masks_record, splat_arrays).

    View 0 sees button, body and table; view 1 is shifted 2 m so the button leaves the frame.
    """
    regions = [_plane((-0.2, 0.2), (-0.55, -0.25), 2.0, 0.03),   # button (above the body)
               _plane((-0.45, 0.45), (-0.2, 0.35), 2.0, 0.03),   # body
               _plane((0.65, 0.9), (-0.3, 0.3), 2.0, 0.03),      # mug handle
               _plane((-1.7, 3.7), (-1.3, 1.3), 3.0, 0.05)]      # table
    means = np.concatenate([r[0] for r in regions])
    label = np.concatenate([np.full(len(r[0]), i) for i, r in enumerate(regions)])
    scale = np.concatenate([np.full(len(r[0]), r[1] * 0.7) for r in regions])
    n = len(means)
    splat = {"means": means.astype(np.float32),
             "log_scales": np.log(np.repeat(scale[:, None], 3, 1)).astype(np.float32),
             "quats": np.tile(np.float32([1, 0, 0, 0]), (n, 1)),
             "opacity_logits": np.full(n, 4.0, np.float32),
             "colors": np.eye(4, dtype=np.float32)[label][:, :3] * 0.8 + 0.1,
             "latents": np.eye(4, dtype=np.float32)[label],
             "decoder/hidden.weight": np.eye(4, dtype=np.float32),
             "decoder/hidden.bias": np.zeros(4, np.float32),
             "decoder/heads.part.weight": np.stack([embeddings[p] for p in PHRASES], axis=1),
             "decoder/heads.part.bias": np.zeros(384, np.float32),
             "heldout_views": np.array([0, 1])}
    K = np.array([[64.0, 0, W / 2], [0, 64.0, H / 2], [0, 0, 1]])
    cams = np.stack([_camera(0.0), _camera(2.0)])
    rgbs, object_id, part_id, teacher = [], [], [], []
    for cfw in cams:
        # ground truth: the rendered region label where the render is opaque
        _rgb, onehot, alpha = fr.render_field({**splat, "colors": np.zeros((n, 3), np.float32)},
                                            cfw, K, W, H)
        region = np.where(alpha > 0.5, onehot.argmax(-1), -1)
        rgbs.append((fr.render_field(splat, cfw, K, W, H)[0] * 255).astype(np.uint8))
        object_id.append(np.select([region <= 1, region == 2], [1, 2], 0).astype(np.int16))
        part_id.append(np.select([region == 0, region == 1, region == 2], [1, 3, 4], 0).astype(np.int16))
        # oracle teacher: the phrase of each cell's majority object region, zero on the table
        cells = region.reshape(H // STRIDE, STRIDE, W // STRIDE, STRIDE).transpose(0, 2, 1, 3)
        cells = cells.reshape(H // STRIDE, W // STRIDE, -1)
        maps = np.zeros((H // STRIDE, W // STRIDE, 384), np.float32)
        for r in (0, 1, 2):
            maps[(cells == r).mean(-1) >= 0.5] = embeddings[PHRASES[r]]
        teacher.append(maps.astype(np.float16))
    capture = {"rgb": np.stack(rgbs), "object_id": np.stack(object_id), "part_id": np.stack(part_id)}
    record = {"objects": [{"name": "drill", "parts": PART_NAMES[:3]},
                          {"name": "mug", "parts": PART_NAMES[3:]}], "part_names": PART_NAMES}
    sfm = {"cam_from_world": cams, "K": np.stack([K, K])}
    return capture, record, sfm, {"part_features": np.stack(teacher)}, {"feature_stride": STRIDE}, splat


def test_rendered_part_heat_concentrates_on_the_part_and_skips_hidden_views(scene, embeddings):
    res = fr.field_relevance_table(*scene, queries=[("drill button", "drill_button")],
                                   text_embeddings=embeddings)
    item = res["items"]["drill button"]
    assert item["views_scored"] == 1 and item["views_skipped"] == [1]  # button out of view 1
    gt = fr.gt_part_mask(scene[0], scene[1], 0, "drill_button")
    assert gt.sum() >= fr.MIN_PART_PIXELS
    uniform = _gt_cells(gt, STRIDE).mean()  # P_En of a flat heat
    assert item["field"]["P_En"] > 3 * uniform
    assert item["field"]["NSS"] > 1.0
    assert item["cosine"] > 0.9  # decoded field features agree with the teacher on its support


def test_teacher_side_reproduces_parts_metrics_on_the_same_maps(scene, embeddings):
    capture, record, _sfm, masks, _mrec, _splat = scene
    res = fr.field_relevance_table(*scene, views=[0], queries=[("drill button", "drill_button")],
                                   text_embeddings=embeddings)
    negatives = np.stack([embeddings[k] for k in NEGATIVES])
    heat = relevance(np.asarray(masks["part_features"][0], np.float32),
                     embeddings["drill button"], negatives)
    cells = _gt_cells(fr.gt_part_mask(capture, record, 0, "drill_button"), STRIDE)
    assert res["items"]["drill button"]["teacher"] == all_metrics(heat, cells)


def test_a_mismatched_query_scores_low(scene, embeddings):
    """The drill button's heat scored on the mug handle's mask, and the mug handle's on the
    button's, score below the matched pairs on P_En, NSS and KLD."""
    pairs = {"right": ("drill button", "drill_button"), "wrong": ("drill button", "mug_handle"),
             "right2": ("mug handle", "mug_handle"), "wrong2": ("mug handle", "drill_button")}
    res = {k: fr.field_relevance_table(*scene, views=[0], queries=[q], text_embeddings=embeddings)
           ["items"][q[0]] for k, q in pairs.items()}
    for side in ("teacher", "field"):
        for right, wrong in (("right", "wrong"), ("right2", "wrong2")):
            r, w = res[right][side], res[wrong][side]
            assert w["P_En"] < r["P_En"] and w["NSS"] < r["NSS"] and w["KLD"] > r["KLD"], \
                (side, wrong, r, w)


def test_default_queries_and_absent_parts(scene, embeddings):
    _capture, record, *_ = scene
    assert fr.scene_queries(record) == [("drill button", "drill_button"),
                                        ("drill handle", "drill_handle")]
    res = fr.field_relevance_table(*scene, views=[0], queries=[("valve head", "valve_head")],
                                   text_embeddings=embeddings)
    assert res["items"] == {} and res["absent"] == [["valve head", "valve_head"]]


def test_field_map_pools_the_latent_before_decoding():
    latent = np.zeros((8, 8, 2), np.float32)
    latent[:4, :4, 0] = 1.0  # one quadrant +1 on channel 0, the rest 0
    decoder = {"hidden.weight": np.eye(2, dtype=np.float32), "hidden.bias": np.zeros(2, np.float32),
               "heads.part.weight": np.float32([[1, 0], [0, 1]]), "heads.part.bias": np.zeros(2, np.float32)}
    out = fr.field_feature_map(latent, decoder, (2, 2))
    assert out.shape == (2, 2, 2)
    np.testing.assert_allclose(out[..., 0], [[1, 0], [0, 0]])
    with pytest.raises(ValueError, match="no 'object' head"):
        fr.field_feature_map(latent, decoder, (2, 2), head="object")


def test_field_map_reads_the_cell_gate_over_alpha_as_a_mask_or_a_probability():
    """Cells (2 x 2 of 4 x 4 pixels): gate/alpha 1.0, 0.6 (half-opaque, gate 0.3), 0.3, 0."""
    latent = np.zeros((8, 8, 2), np.float32)
    latent[..., 0] = 1.0
    alpha = np.ones((8, 8), np.float32)
    latent[:4, :4, 1] = 1.0
    latent[:4, 4:, 1], alpha[:4, 4:] = 0.3, 0.5
    latent[4:, :4, 1] = 0.3
    decoder = {"hidden.weight": np.eye(1, dtype=np.float32), "hidden.bias": np.zeros(1, np.float32),
               "heads.part.weight": np.float32([[2.0]]), "heads.part.bias": np.zeros(1, np.float32)}
    hard = fr.field_feature_map(latent, decoder, (2, 2), alpha=alpha)[..., 0]
    soft = fr.field_feature_map(latent, decoder, (2, 2), alpha=alpha, gate="soft")[..., 0]
    np.testing.assert_allclose(hard, [[2.0, 2.0], [0.0, 0.0]])
    np.testing.assert_allclose(soft, [[2 / 1.001, 2 * 0.3 / 0.501], [2 * 0.3 / 1.001, 0.0]], rtol=1e-5)
    no_alpha = fr.field_feature_map(latent, decoder, (2, 2), gate="soft")[..., 0]
    np.testing.assert_allclose(no_alpha, [[2.0, 0.6], [0.6, 0.0]], rtol=1e-5)
    with pytest.raises(ValueError, match="gate must be one of"):
        fr.field_feature_map(latent, decoder, (2, 2), gate="round")


def test_tolerance_follows_each_metrics_direction():
    assert fr.relative_gap(0.9, 1.0) == pytest.approx(-0.1)
    assert fr.within_tolerance("P_En", -0.09) and not fr.within_tolerance("P_En", -0.11)
    assert fr.within_tolerance("MAE", 0.09) and not fr.within_tolerance("MAE", 0.11)
    assert fr.within_tolerance("MAE", -0.5) and fr.within_tolerance("NSS", 0.5)  # better passes


def test_latest_run_takes_the_newest_complete_record_of_the_scene(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    full = {s: {"key": s + "-k"} for s in ("capture", "sfm", "masks", "splat")}
    rows = [("a.json", {"scene": "drill", "started_ns": 2, "stages": full, "run_id": "old"}),
            ("b.json", {"scene": "drill", "started_ns": 3, "stages": {**full, "splat": {}}}),
            ("c.json", {"scene": "mug", "started_ns": 9, "stages": full}),
            ("d.json", {"scene": "drill", "started_ns": 5, "stages": full, "run_id": "new"}),
            ("e.json", {"scene": "drill", "started_ns": 7, "stages": full, "run_id": "ablation",
                        "config": {"masks": {"features": "baseline"}}})]
    for name, rec in rows:
        (runs / name).write_text(json.dumps(rec))
    assert fr.latest_run(str(tmp_path), "drill")["run_id"] == "new"   # not the newer ablation
    assert fr.latest_run(str(tmp_path), "drill", "baseline")["run_id"] == "ablation"
    assert fr.latest_run(str(tmp_path), "drill", None)["run_id"] == "ablation"
    with pytest.raises(FileNotFoundError, match="no run of scene 'hammer'"):
        fr.latest_run(str(tmp_path), "hammer")


@pytest.mark.slow
def test_cli_on_a_real_drill_run(tmp_path):
    """capture -> splat on a CI-sized drill scene, then the CLI: renders reproduce the stored
    held-out renders, the teacher side equals parts.py on the masks artifact, the picture is
    written, and on the teacher's support the field's heat beats a flat one."""
    from pipeline.store import Store

    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    small = ["--set", "capture.views=8", "--set", "splat.iterations=200",
             "--set", "splat.max_gaussians=6000", "--set", "splat.depth_init_points=4000"]
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "run", "--scene", "drill",
                           "--until", "splat", "--store", str(tmp_path), "--json", *small],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out_json, picture = tmp_path / "fr.json", tmp_path / "fr.png"
    res = fr.main(["--store", str(tmp_path), "--scene", "drill", "--json", str(out_json),
                   "--picture", str(picture)])
    assert json.loads(out_json.read_text())["splat_key"] == res["splat_key"]
    assert picture.stat().st_size > 10000

    run = fr.latest_run(str(tmp_path), "drill")
    store = Store(tmp_path)
    art = {s: store.load(s, run["stages"][s]["key"]) for s in ("capture", "sfm", "masks", "splat")}
    splat, sfm = art["splat"].arrays, art["sfm"].arrays
    v = int(splat["heldout_views"][0])
    H0, W0 = splat["heldout_rgb"].shape[1:3]
    rgb, _lat, _alpha = fr.render_field(splat, sfm["cam_from_world"][v], sfm["K"][v], W0, H0)
    assert np.abs((rgb * 255).round() - splat["heldout_rgb"][0]).mean() < 0.5

    scored = {t: d for t, d in res["items"].items() if d["views_scored"]}
    assert "hammer handle" in scored  # the hammer is large in every view
    from stages.language.text_encoder import encode_texts

    q, *neg = encode_texts(["hammer handle", *NEGATIVES])
    capture, record = art["capture"].arrays, art["capture"].record
    row = scored["hammer handle"]["per_view"][0]
    gt = _gt_cells(fr.gt_part_mask(capture, record, row["view"], "hammer_handle"), res["stride"])
    heat = relevance(np.asarray(art["masks"].arrays["part_features"][row["view"]], np.float32),
                     q, np.stack(neg))
    assert row["teacher"] == pytest.approx(all_metrics(heat, gt), rel=1e-6)
    assert row["field_on_support"]["P_En"] > gt.mean()
