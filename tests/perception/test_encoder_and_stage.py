"""The committed head on rendered crops, and the masks stage end to end."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from pipeline.api import Artifact, StageInputError
from stages.masks import MasksParams, encode_query, load_builtin_encoder, masks
from stages.perception.crops import mask_box, pad_box
from stages.perception.dataset import gt_regions
from stages.perception.features import (ImageMaps, crop_descriptors, object_context,
                                        whole_image_descriptors)
from stages.perception.select import Candidate
from stages.perception.vocab import canonical_text


def test_backbone_classifies_imagenet_pictures():
    import skimage.data

    from stages.perception.backbone import load_backbone

    model = load_backbone()
    for name, classes in (("chelsea", range(281, 286)), ("coffee", (504, 967, 968))):
        img = torch.from_numpy(getattr(skimage.data, name)()[..., :3]).permute(2, 0, 1)[None] / 255.0
        img = torch.nn.functional.interpolate(img.float(), size=(224, 224), mode="bilinear", antialias=True)
        with torch.no_grad():
            assert int(model(img).argmax()) in classes


def test_rendered_parts_retrieve_their_names(rendered_scene):
    """Text-to-region sanity on a scene the head never saw: each ground-truth region's
    embedding (with its object's descriptor and its layout in it as context) ranks its own name first
    among the names of the regions in view."""
    encoder, _ = load_builtin_encoder(MasksParams())
    assert encoder.head.parent_context and encoder.head.geometry
    s = rendered_scene
    hits = total = 0
    for v in range(len(s.rgb)):
        regions = gt_regions(s, v, min_px=60)
        names = sorted({n for n, _, _ in regions})
        texts = encode_query([canonical_text(n) for n in names])
        cands, parent = [], 0
        for i, (_, m, level) in enumerate(regions):  # gt_regions: each object, then its parts
            parent = i if level == "object" else parent
            cands.append(Candidate(m, mask_box(m), parent, mask_box(regions[parent][1])))
        whole = whole_image_descriptors(ImageMaps.of(s.rgb[v]), cands)
        emb = encoder.embed(crop_descriptors(s.rgb[v], cands, 0.4, True, encoder.crop_size),
                            *object_context(cands, list(range(len(cands))), whole))
        pred = np.array(names)[np.argmax(emb @ texts.T, axis=1)]
        hits += int((pred == np.array([n for n, _, _ in regions])).sum())
        total += len(regions)
    assert total >= 6
    assert hits / total >= 0.6


def _capture_artifact(scene, with_depth=True):
    V = len(scene.rgb)
    arrays = {"rgb": scene.rgb, "K": np.repeat(scene.K[None], V, 0),
              "object_id": scene.object_id, "part_id": scene.part_id}
    if with_depth:
        arrays["depth"] = scene.depth
    record = {"synthetic": True, "views": V, "part_names": scene.part_names}
    return Artifact("capture", "test", None, arrays, record, {})


@pytest.mark.slow
def test_masks_stage_outputs_follow_the_contract(rendered_scene):
    out = masks(_capture_artifact(rendered_scene), MasksParams(n_threads=1))
    a = out.arrays
    V, H, W = rendered_scene.rgb.shape[:3]
    assert a["object_features"].shape == (V, H // 4, W // 4, 384)
    assert a["part_features"].dtype == np.float16 and a["dense_features"].dtype == np.float16
    assert a["object_masks"].shape == (V, H, W) and a["part_masks"].dtype == np.int16
    assert out.record["backend"] == "builtin" and len(out.record["parts_per_view"]) == V
    assert max(out.record["parts_per_view"]) > 0
    norms = np.linalg.norm(a["part_features"].astype(np.float32), axis=-1)
    assert set(np.round(np.unique(norms), 2)) <= {0.0, 1.0}


def test_masks_stage_rejects_bad_input(rendered_scene):
    with pytest.raises(StageInputError, match="depth"):
        masks(_capture_artifact(rendered_scene, with_depth=False), MasksParams())
    with pytest.raises(StageInputError, match="head_key"):
        masks(_capture_artifact(rendered_scene), MasksParams(head_key="0" * 16))
    with pytest.raises(StageInputError, match="feature_stride"):
        masks(_capture_artifact(rendered_scene), MasksParams(feature_stride=7))


def test_part_cover_gives_every_part_pixel_a_part_feature(rendered_scene, random_head_encoder):
    """With the part cover the part level reaches the large parts (bodies, handles) that
    the select rule keeps at the object level; the background stays zero either way."""
    from stages.perception.features import hse_view
    from stages.perception.segment import SegmentParams, segment_view

    s = rendered_scene
    share = {}
    for cover in (False, True):
        inside, outside = [], []
        for v in range(len(s.rgb)):
            cands = segment_view(s.rgb[v], s.depth[v], s.K, SegmentParams(), seed=v)
            f = hse_view(random_head_encoder, s.rgb[v], cands, 0.1, 0.4, 4, cover=cover)
            has = np.linalg.norm(f.part_features, axis=-1) > 0
            h, w = has.shape
            part_cells = (s.part_id[v] > 0).reshape(h, 4, w, 4).mean(axis=(1, 3)) >= 0.5
            inside.append(has[part_cells].mean())
            outside.append(has[~part_cells].mean())
        share[cover] = (float(np.mean(inside)), float(np.mean(outside)))
    assert share[False][0] < 0.5 < 0.95 < share[True][0]
    assert share[True][1] < 0.02
