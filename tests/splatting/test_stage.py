"""The splat stage on a tiny rendered scene, called with in-memory upstream artifacts."""
from pathlib import Path

import numpy as np
import pytest

from pipeline.api import Artifact, StageInputError
from stages.splat import splat
from stages.splatting.ply import read_ply
from stages.splatting.params import SplatParams

from .synthetic import orbit_scene


def _artifacts(registered=None):
    rgb, cfw, K, gt = orbit_scene(n_views=9, n_gauss=50, width=48, height=32, seed=1)
    v = rgb.shape[0]
    rng = np.random.default_rng(0)
    points = gt["means"].numpy() + rng.normal(0, 0.02, (50, 3))
    capture = Artifact("capture", "c" * 64, Path("."), {"rgb": rgb}, {"has_depth": False}, {})
    sfm = Artifact("sfm", "s" * 64, Path("."), {
        "cam_from_world": cfw, "K": K, "points": points,
        "colors": np.full((50, 3), 128, np.uint8),
        "registered": np.ones(v, bool) if registered is None else registered}, {}, {})
    small = rgb[:, ::4, ::4].astype(np.float32) / 255.0
    part = np.concatenate([small, 1.0 - small], -1)
    part[small.max(-1) < 0.05] = 0
    masks = Artifact("masks", "m" * 64, Path("."), {"part_features": part.astype(np.float16),
                                                   "object_features": part.astype(np.float16)}, {}, {})
    return capture, sfm, masks


def test_splat_stage_outputs_follow_the_contract():
    out = splat(*_artifacts(), params=SplatParams(iterations=40, densify_from=20, densify_until=20,
                                                  densify_every=20, latent_dim=4, n_threads=1))
    n = out.arrays["means"].shape[0]
    assert out.arrays["quats"].shape == (n, 4) and out.arrays["latents"].shape == (n, 5)  # 4 + the gate
    assert {"decoder/hidden.weight", "decoder/heads.part.weight", "decoder/heads.object.weight"} <= set(out.arrays)
    assert out.arrays["curve"].shape[0] == 40
    assert out.record["heldout_views"] == [0, 8] and out.record["n_gaussians"] == n
    assert np.isfinite(out.record["psnr_heldout"])
    ply = read_ply(out.files["splat.ply"])
    np.testing.assert_allclose(ply["means"], out.arrays["means"], rtol=1e-6)
    assert out.files["heldout.png"].startswith(b"\x89PNG")


def test_splat_stage_rejects_unregistered_capture():
    registered = np.zeros(9, bool)
    registered[0] = True
    with pytest.raises(StageInputError, match="registered"):
        splat(*_artifacts(registered), params=SplatParams(iterations=1))
