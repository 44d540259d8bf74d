"""The background constraint and the class-agnostic masks on a rendered scene."""
from __future__ import annotations

import numpy as np

from stages.perception.features import baseline_view, hse_view
from stages.perception.oracle import oracle_candidates
from stages.perception.segment import SegmentParams, segment_view


def _covered(labels: np.ndarray, stride: int) -> np.ndarray:
    H, W = labels.shape
    return (labels.reshape(H // stride, stride, W // stride, stride) > 0).any(axis=(1, 3))


def test_features_are_zero_outside_every_mask_of_a_level(rendered_scene, random_head_encoder):
    s = rendered_scene
    cands, oi, pi = oracle_candidates(s.object_id[0], s.part_id[0])
    vf = hse_view(random_head_encoder, s.rgb[0], cands, 0.1, 0.4, 4, levels=(oi, pi))
    assert vf.part_features.shape == (60, 80, 384)
    for feats, labels in ((vf.object_features, vf.object_masks), (vf.part_features, vf.part_masks)):
        norms = np.linalg.norm(feats, axis=-1)
        assert np.all(norms[~_covered(labels, 4)] == 0)          # background constraint
        assert np.allclose(norms[norms > 0], 1.0, atol=1e-3)     # unit inside the masks
        assert (norms > 0).sum() > 20
    # the table (no object) never carries a feature
    table = s.object_id[0].reshape(60, 4, 80, 4).max(axis=(1, 3)) == 0
    assert np.all(np.linalg.norm(vf.object_features, axis=-1)[table] == 0)


def test_baseline_does_not_zero_the_background(rendered_scene, random_head_encoder):
    s = rendered_scene
    cands, _, _ = oracle_candidates(s.object_id[0], s.part_id[0])
    vf = baseline_view(random_head_encoder, s.rgb[0], cands, 4)
    assert np.all(np.linalg.norm(vf.part_features, axis=-1) > 0.99)


def test_segmenter_recalls_the_rendered_objects(rendered_scene):
    s = rendered_scene
    hits = total = 0
    for v in range(len(s.rgb)):
        cands = segment_view(s.rgb[v], s.depth[v], s.K, SegmentParams(), seed=v)
        objects = [c.mask for i, c in enumerate(cands) if c.parent == i]
        for oid in np.unique(s.object_id[v]):
            gt = s.object_id[v] == oid
            if oid == 0 or gt.sum() < 150:
                continue
            total += 1
            hits += any((gt & m).sum() / (gt | m).sum() >= 0.5 for m in objects)
    assert total >= 3
    assert hits / total >= 0.9


def test_depth_linking_keeps_thin_structures_and_splits_at_depth_steps():
    from stages.perception.segment import depth_linked_components

    depth = np.full((40, 60), 1.0, np.float32)
    foreground = np.zeros(depth.shape, bool)
    foreground[10, 5:55] = True          # a rim one pixel wide, 10 cm above the table
    depth[10, 5:55] = 0.9
    foreground[20:30, 5:25] = True       # two boxes touching in the image ...
    depth[20:30, 5:25] = 0.5
    foreground[20:30, 25:45] = True      # ... 30 cm apart in depth
    depth[20:30, 25:45] = 0.8
    labels = depth_linked_components(foreground, depth, 0.03)
    assert np.all(labels[~foreground] == -1)
    assert len(np.unique(labels[10, 5:55])) == 1
    assert labels[25, 10] != labels[25, 30]
    assert len(np.unique(labels[foreground])) == 3


def test_part_colour_space_discounts_shading():
    from stages.perception.segment import shading_tolerant_lab

    red, shaded_red, white = (220, 30, 30), (150, 20, 20), (230, 230, 230)
    lab = shading_tolerant_lab(np.array([[red, shaded_red, white]], np.uint8), 0.2)[0]
    rgb = np.array([red, shaded_red, white], np.float32) / 255.0
    # a shade of the cap is nearer the lit cap than the white body is, and much nearer than in RGB
    assert np.linalg.norm(lab[0] - lab[1]) < 0.5 * np.linalg.norm(lab[0] - lab[2])
    assert np.linalg.norm(lab[0] - lab[1]) < 0.5 * np.linalg.norm(rgb[0] - rgb[1])


def test_segmenter_recalls_the_rendered_parts(rendered_scene):
    s = rendered_scene
    hits = total = 0
    for v in range(len(s.rgb)):
        cands = segment_view(s.rgb[v], s.depth[v], s.K, SegmentParams(), seed=v)
        for oid in np.unique(s.object_id[v]):
            for pid in np.unique(s.part_id[v][s.object_id[v] == oid]):
                gt = (s.object_id[v] == oid) & (s.part_id[v] == pid)
                if oid == 0 or pid == 0 or gt.sum() < 30:
                    continue
                total += 1
                hits += max((gt & c.mask).sum() / (gt | c.mask).sum() for c in cands) >= 0.5
    assert total >= 10
    assert hits / total >= 0.9


def test_large_sub_segments_are_split_again(rendered_scene):
    import dataclasses

    s = rendered_scene
    params = SegmentParams()
    cands = segment_view(s.rgb[0], s.depth[0], s.K, params, seed=0)
    coarse = segment_view(s.rgb[0], s.depth[0], s.K,
                          dataclasses.replace(params, refine_ratio=1.0), seed=0)
    assert len(cands) > len(coarse)
    keys = {c.mask.tobytes() for c in coarse}
    assert keys <= {c.mask.tobytes() for c in cands}          # the coarse level is kept whole
    large = [c for i, c in enumerate(coarse) if c.parent != i and c.ratio >= params.refine_ratio]
    for c in cands:
        if c.mask.tobytes() in keys:
            continue
        # every added piece lies inside a large coarse sub-segment of its own object
        assert any(l.parent == c.parent and (c.mask & ~l.mask).sum() == 0 for l in large)


def test_segmentation_does_not_depend_on_earlier_calls(rendered_scene):
    s = rendered_scene
    first = segment_view(s.rgb[0], s.depth[0], s.K, SegmentParams(), seed=0)
    segment_view(s.rgb[1], s.depth[1], s.K, SegmentParams(), seed=1)   # moves OpenCV's RNG
    again = segment_view(s.rgb[0], s.depth[0], s.K, SegmentParams(), seed=0)
    assert [c.mask.tobytes() for c in first] == [c.mask.tobytes() for c in again]


def _table_view():
    """A fronto-parallel table 0.6 m away (grey, as bright as a white part), a blue box 15 cm
    above it, and K for a 160 x 120 image."""
    K = np.array([[300.0, 0, 80], [0, 300.0, 60], [0, 0, 1]])
    rng = np.random.default_rng(0)
    rgb = np.clip(rng.normal(225, 12, (120, 160, 3)), 0, 255).astype(np.uint8)
    depth = np.full((120, 160), 0.6, np.float32)
    rgb[40:80, 40:90] = (30, 60, 200)
    depth[40:80, 40:90] = 0.45
    return rgb, depth, K


def test_grabcut_keeps_what_depth_puts_well_above_the_table():
    from stages.perception.segment import object_candidates

    rgb, depth, K = _table_view()
    rgb[80:100, 60:63] = (228, 228, 228)     # a thin lever the table's colour, below the box
    depth[80:100, 60:63] = 0.45
    params = SegmentParams()
    objects, _ = object_candidates(rgb, depth, K, params, np.random.default_rng(0))
    box = [m for m in objects if m[60, 65]]
    assert len(box) == 1 and box[0][80:100, 60:63].all()


def test_depth_fragments_become_parts_of_the_object_they_touch():
    import dataclasses

    rgb, depth, K = _table_view()
    depth[50:55, 90:95] = 0.40                # 25 px, 5 cm in front of the box, touching it
    depth[10:15, 130:135] = 0.40              # 25 px alone on the table
    params = SegmentParams()
    cands = segment_view(rgb, depth, K, params, seed=0)
    box = next(i for i, c in enumerate(cands) if c.parent == i and c.mask[60, 65])
    near = np.zeros(depth.shape, bool)
    near[50:55, 90:95] = True
    assert cands[box].mask[near].all()                          # the object grew by it
    assert any(c.parent == box and np.array_equal(c.mask, near) for c in cands)
    assert not any(c.mask[10:15, 130:135].any() for c in cands)  # a lone speck stays out
    off = segment_view(rgb, depth, K, dataclasses.replace(params, fragment_reach_px=0), seed=0)
    assert not any(c.mask[near].any() for c in off)


def test_an_object_left_whole_is_split_by_the_finer_segmentation():
    from stages.perception.segment import part_candidates

    rgb = np.zeros((60, 80, 3), np.float32)
    rgb[10:50, 10:70] = 230                  # a light grey head ...
    rgb[30:50, 30:40] = 250                  # ... with a white lever: lightness only
    rgb = np.clip(rgb + np.random.default_rng(0).normal(0, 4, rgb.shape), 0, 255).astype(np.uint8)
    rgb[:10] = 0
    obj = np.zeros((60, 80), bool)
    obj[10:50, 10:70] = True
    lever = np.zeros_like(obj)
    lever[30:50, 30:40] = True
    parts = part_candidates(rgb, [obj], SegmentParams())
    assert parts and all(oi == 0 for oi, _ in parts)
    assert max((m & lever).sum() / (m | lever).sum() for _, m in parts) > 0.8
