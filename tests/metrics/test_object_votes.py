"""Per-Gaussian object retrieval of a field: Gaussians placed on two library objects' real
surfaces, their latents decoded by a hand-set object head to chosen tool names."""
from __future__ import annotations

import numpy as np
import pytest

from stages.metrics import object_votes as ov

TOOLS = ["drill", "hammer", "mouse", "spatula"]


@pytest.fixture(scope="module")
def encode():
    from stages.language.text_encoder import encode_texts

    return encode_texts


def _record():
    drill, mouse = np.eye(4), np.eye(4)
    mouse[:3, 3] = [0.4, 0.0, 0.0]
    return {"objects": [{"name": "drill", "world_from_object": drill.tolist()},
                        {"name": "mouse", "world_from_object": mouse.tolist()},
                        {"name": "table_lamp", "world_from_object": np.eye(4).tolist()}]}


def test_votes_count_the_gaussians_on_each_objects_surface(encode):
    record = _record()
    drill = ov.object_surface_points(record, "drill")[::40]
    mouse = ov.object_surface_points(record, "mouse")[::40]
    far = np.array([[2.0, 2.0, 2.0]] * 5)          # off every object: not counted
    means = np.concatenate([drill, mouse, far])
    # latent channel 0 decodes to "drill", channel 1 to "spatula": the mouse is misread
    latents = np.zeros((len(means), 2), np.float32)
    latents[:len(drill), 0] = 1.0
    latents[len(drill):, 1] = 1.0
    emb = encode(["drill", "spatula"])
    splat = {"means": means, "latents": latents,
             "opacity_logits": np.full(len(means), 3.0, np.float32),
             "decoder/hidden.weight": np.eye(2, dtype=np.float32),
             "decoder/hidden.bias": np.zeros(2, np.float32),
             "decoder/heads.object.weight": emb.T.astype(np.float32),
             "decoder/heads.object.bias": np.zeros(emb.shape[1], np.float32)}
    votes = ov.field_object_votes(record, splat, encode, TOOLS)
    assert set(votes) == {"drill", "mouse"}            # the lamp is not a KB tool here
    assert votes["drill"]["gaussians"] == len(drill) and votes["drill"]["own_vote"] == 1.0
    assert votes["mouse"]["own_vote"] == 0.0 and votes["mouse"]["runner_up"] == "spatula"
    # transparent Gaussians do not vote
    splat["opacity_logits"][:len(drill)] = -5.0
    assert ov.field_object_votes(record, splat, encode, TOOLS)["drill"]["gaussians"] == 0


def test_surface_points_follow_the_pose_and_are_deterministic():
    record = _record()
    a, b = ov.object_surface_points(record, "mouse"), ov.object_surface_points(record, "mouse")
    np.testing.assert_array_equal(a, b)
    assert abs(a[:, 0].mean() - 0.4) < 0.05


def test_markdown_has_a_mean_row():
    rows = [{"scene": "s", "tool": "drill", "teacher": 0.7, "ours": 0.4, "baseline": 0.8,
             "runner_up": "bottle"}]
    text = ov.votes_markdown(rows)
    assert "| s | drill | 0.70 | 0.40 | 0.80 | bottle |" in text and "**mean**" in text
