"""Object context of the part head: which rows are a region's parent, and what the head reads."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stages.perception.dataset import VARIANT_BOX, VARIANT_PADDED, VARIANT_WHOLE
from stages.perception.encoder import DESCRIPTOR_DIM, BuiltinEncoder, Head, head_input_dim
from stages.perception.features import parent_descriptors
from stages.perception.select import Candidate
from stages.perception.training import head_inputs, parent_rows


def _view_rows(levels):
    """Variant and level columns of one view as scene_descriptors writes them."""
    crops = [v for _ in levels for v in (VARIANT_PADDED, VARIANT_BOX)]
    variant = crops + [VARIANT_WHOLE] * len(levels)
    level = [lv for lv in levels for _ in (0, 1)] + list(levels)
    return variant, level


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


def test_head_inputs_append_the_parent_only_with_parent_context():
    variant, level = _view_rows(["object", "part"])
    desc = np.arange(6 * 3, dtype=np.float16).reshape(6, 3)
    data = {"desc": desc, "variant": np.array(variant, np.int8), "level": np.array(level)}
    assert head_inputs(data, {}).shape == (6, 3)
    x = head_inputs(data, {"parent_context": True})
    assert x.shape == (6, 6) and x.dtype == np.float32
    np.testing.assert_array_equal(x[:, 3:], np.repeat(desc[4:5], 6, 0))  # row 4: the object's whole
    assert head_input_dim({"parent_context": True}) == 2 * DESCRIPTOR_DIM


def test_parent_context_head_reads_the_object_descriptor():
    torch.manual_seed(0)
    plain, ctx = BuiltinEncoder(Head()), BuiltinEncoder(Head(in_dim=2 * DESCRIPTOR_DIM))
    assert not plain.parent_context and ctx.parent_context
    desc, other = torch.randn(3, DESCRIPTOR_DIM), torch.randn(3, DESCRIPTOR_DIM)
    np.testing.assert_array_equal(plain.embed(desc, other), plain.embed(desc))  # ignored
    assert not np.allclose(ctx.embed(desc, other), ctx.embed(desc))  # read
    np.testing.assert_allclose(ctx.embed(desc), ctx.embed(desc, desc), atol=1e-6)  # own parent
    assert ctx.embed(desc[:0], other[:0]).shape == (0, 384)


def test_parent_descriptors_follow_each_candidates_parent():
    m = np.ones((4, 4), bool)
    cands = [Candidate(m, (0, 0, 4, 4), p, (0, 0, 4, 4)) for p in (0, 0, 2, 2)]
    whole = torch.arange(4.0)[:, None].repeat(1, 5)
    assert parent_descriptors(cands, [1, 3, 2], whole)[:, 0].tolist() == [0.0, 2.0, 2.0]
