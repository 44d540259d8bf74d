"""Object context of the region head: which rows are a region's parent, its layout in the
object, and what the head reads."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stages.perception.context import GEOMETRY_SCALE, SELF_GEOMETRY, head_rows, region_geometry
from stages.perception.dataset import VARIANT_BOX, VARIANT_PADDED, VARIANT_WHOLE
from stages.perception.encoder import DESCRIPTOR_DIM, BuiltinEncoder, Head, head_input_dim
from stages.perception.features import object_context
from stages.perception.select import Candidate
from stages.perception.training import head_inputs, parent_rows


def _view_rows(levels):
    """Variant and level columns of one view as scene_descriptors writes them."""
    crops = [v for _ in levels for v in (VARIANT_PADDED, VARIANT_BOX)]
    variant = crops + [VARIANT_WHOLE] * len(levels)
    level = [lv for lv in levels for _ in (0, 1)] + list(levels)
    return variant, level


def _rect(x0, y0, x1, y1, shape=(100, 100)):
    m = np.zeros(shape, bool)
    m[y0:y1, x0:x1] = True
    return m


def test_parent_rows_point_at_the_objects_whole_image_row():
    v1, l1 = _view_rows(["object", "part", "part", "object", "part"])
    v2, l2 = _view_rows(["object"])
    variant, level = np.array(v1 + v2, np.int8), np.array(l1 + l2)
    parent = parent_rows(variant, level)
    # view 1: rows 0-9 crops, 10-14 whole; view 2: rows 15-16 crops, 17 whole
    assert parent.tolist() == [10, 10, 10, 10, 10, 10, 13, 13, 13, 13,
                               10, 10, 10, 13, 13, 17, 17, 17]
    assert (variant[parent] == VARIANT_WHOLE).all() and (level[parent] == "object").all()


def test_parent_rows_reject_a_broken_layout():
    variant, level = _view_rows(["object", "part"])
    with pytest.raises(ValueError, match="crop rows"):
        parent_rows(np.array(variant[1:], np.int8), np.array(level[1:]))
    variant, level = _view_rows(["part", "object"])
    with pytest.raises(ValueError, match="before any object"):
        parent_rows(np.array(variant, np.int8), np.array(level))


def test_region_geometry_of_a_part_in_its_object():
    obj = _rect(10, 20, 60, 60)     # 50 x 40 box, filled: 2000 px
    part = _rect(40, 30, 50, 50)    # 10 x 20: 200 px
    g = region_geometry(part, obj)
    np.testing.assert_allclose(g, [0.1, (44.5 - 10) / 50, (39.5 - 20) / 40, 0.2, 0.5,
                                   np.log(0.5), 1.0], rtol=1e-6)
    np.testing.assert_allclose(region_geometry(_rect(0, 0, 8, 8), _rect(0, 0, 8, 8)),
                               SELF_GEOMETRY * [1, 0.875, 0.875, 1, 1, 1, 1], rtol=1e-6)
    with pytest.raises(ValueError, match="empty"):
        region_geometry(np.zeros((4, 4), bool), obj[:4, :4])


def test_head_inputs_append_parent_and_geometry_as_the_recipe_says():
    variant, level = _view_rows(["object", "part"])
    desc = np.arange(6 * 3, dtype=np.float16).reshape(6, 3)
    geometry = np.arange(6 * 7, dtype=np.float32).reshape(6, 7)
    data = {"desc": desc, "variant": np.array(variant, np.int8), "level": np.array(level),
            "geometry": geometry}
    assert head_inputs(data, {}).shape == (6, 3)
    x = head_inputs(data, {"parent_context": True, "geometry": True})
    assert x.shape == (6, 13) and x.dtype == np.float32
    np.testing.assert_array_equal(x[:, 3:6], np.repeat(desc[4:5], 6, 0))  # row 4: the object's whole
    np.testing.assert_array_equal(x[:, 6:], GEOMETRY_SCALE * geometry)
    assert head_input_dim({"parent_context": True, "geometry": True}) == 2 * DESCRIPTOR_DIM + 7
    with pytest.raises(ValueError, match="agree"):
        head_rows(desc, desc[:2], geometry, True, False)


def test_a_context_head_reads_the_object_descriptor_and_geometry():
    torch.manual_seed(0)
    plain = BuiltinEncoder(Head())
    ctx = BuiltinEncoder(Head(parent_context=True, geometry=True))
    desc, other = torch.randn(3, DESCRIPTOR_DIM), torch.randn(3, DESCRIPTOR_DIM)
    geometry = np.random.default_rng(0).uniform(0, 1, (3, 7)).astype(np.float32)
    np.testing.assert_array_equal(plain.embed(desc, other, geometry), plain.embed(desc))  # ignored
    own = ctx.embed(desc, desc, np.repeat(SELF_GEOMETRY[None], 3, 0))
    np.testing.assert_allclose(ctx.embed(desc), own, atol=1e-6)  # default: its own object
    assert not np.allclose(ctx.embed(desc, other, np.repeat(SELF_GEOMETRY[None], 3, 0)), own)
    assert not np.allclose(ctx.embed(desc, desc, geometry), own)
    assert ctx.embed(desc[:0], other[:0], geometry[:0]).shape == (0, 384)


def test_object_context_follows_each_candidates_parent():
    masks = [_rect(0, 0, 40, 40), _rect(0, 0, 10, 10), _rect(50, 50, 90, 70), _rect(50, 50, 70, 70)]
    cands = [Candidate(m, (0, 0, 1, 1), p, (0, 0, 1, 1)) for m, p in zip(masks, (0, 0, 2, 2))]
    whole = torch.arange(4.0)[:, None].repeat(1, 5)
    parent_desc, geometry = object_context(cands, [1, 3, 2], whole)
    assert parent_desc[:, 0].tolist() == [0.0, 2.0, 2.0]
    np.testing.assert_allclose(geometry[:, 0], [100 / 1600, 400 / 800, 1.0])
    assert object_context(cands, [], whole)[1].shape == (0, 7)


def test_retrieval_metrics_count_per_level_and_within_it():
    from stages.language.text_encoder import encode_texts
    from stages.perception.training import class_names, level_names, retrieval_metrics
    from stages.perception.vocab import canonical_text

    names = class_names()
    assert "drill" in level_names(names, "object") and "drill_button" in level_names(names, "part")
    assert not set(level_names(names, "object")) & set(level_names(names, "part"))
    labels = ["drill", "drill_handle", "mug_body"]
    # the part rows are embedded as wrong names: their tool, then another tool's part
    emb = encode_texts([canonical_text(n) for n in ("drill", "drill", "drill_handle")])
    data = {"variant": np.array([VARIANT_PADDED] * 3, np.int8), "label": np.array(labels),
            "level": np.array(["object", "part", "part"])}
    m = retrieval_metrics(emb, data, names, prefix="t")
    assert m["t_top1_object_padded"] == 1.0 and m["t_top1_part_padded"] == 0.0
    # among part names "drill" is no candidate, and its nearest part name is the right one
    assert m["t_top1_part_padded_in_level"] == 0.5
    assert np.isnan(m["t_top1_part_box"])


def test_proposal_regions_are_pure_segmenter_masks_in_the_training_layout(rendered_scene):
    """The segmenter's candidates become training rows: each labelled object is followed by
    its sub-segments, every kept mask is mostly its label, and parent_rows reads the layout."""
    from stages.perception.training import proposal_regions

    sc = rendered_scene
    regions = proposal_regions(sc.rgb[0], sc.depth[0], sc.K, sc.object_id[0], sc.part_id[0],
                               sc.objects, sc.part_names, purity=0.8, seed=0)
    levels = [r[2] for r in regions]
    assert levels and levels[0] == "object"
    assert levels.count("part") > levels.count("object")      # fragments, not only objects
    current = None
    for name, mask, level in regions:
        if level == "object":
            current = sc.objects.index(name) + 1
            share = (sc.object_id[0][mask] == current).mean()
        else:
            assert name in sc.part_names
            share = ((sc.object_id[0][mask] == current)
                     & (sc.part_id[0][mask] == sc.part_names.index(name) + 1)).mean()
        assert share >= 0.8, (name, share)
    # a stricter purity keeps a subset
    strict = proposal_regions(sc.rgb[0], sc.depth[0], sc.K, sc.object_id[0], sc.part_id[0],
                              sc.objects, sc.part_names, purity=0.99, seed=0)
    assert len(strict) <= len(regions)
    variant, level = _view_rows(levels)
    parent = parent_rows(np.array(variant), np.array(level))
    assert (parent >= 2 * len(regions)).all()
