"""A tiny training run on a scene rendered by the reference renderer."""
import numpy as np
import pytest

from stages.splatting.params import SplatParams
from stages.splatting.train import decode_features, train_gaussians

from .synthetic import orbit_scene


@pytest.fixture(scope="module")
def scene():
    rgb, cfw, K, gt = orbit_scene(n_views=17, n_gauss=80, width=64, height=48, seed=0)
    rng = np.random.default_rng(0)
    # A noisy, partly wrong "SfM" cloud: jittered true centres plus clutter.
    points = np.concatenate([gt["means"].numpy() + rng.normal(0, 0.03, (80, 3)),
                             rng.uniform(-0.3, 0.3, (120, 3))])
    colors = np.full((points.shape[0], 3), 128, np.uint8)
    return rgb, cfw, K, gt, points, colors


def _feature_maps(rgb, seed=0):
    """Per-pixel targets a field can reproduce: a fixed random lift of the pixel colour, on
    pixels that are not background (zero elsewhere), at 1/4 resolution."""
    rng = np.random.default_rng(seed)
    lift = rng.normal(size=(3, 8))
    small = rgb.reshape(rgb.shape[0], rgb.shape[1] // 4, 4, rgb.shape[2] // 4, 4, 3).mean((2, 4)) / 255.0
    feats = (small - 0.5) @ lift
    feats[small.max(-1) < 0.05] = 0.0
    return {"part": feats.astype(np.float16)}


def test_training_reduces_loss_and_fits_heldout_views(scene):
    rgb, cfw, K, _, points, colors = scene
    params = SplatParams(iterations=150, densify_from=50, densify_until=100, densify_every=50,
                         n_threads=1)
    out = train_gaussians(rgb, cfw, K, points, colors, None, params)
    curve = out["curve"]
    assert curve.shape == (150, 7)
    assert curve[-20:, 1].mean() < 0.4 * curve[:20, 1].mean()
    assert list(out["heldout_views"]) == [0, 8, 16]
    assert out["psnr_heldout"] > 28.0, out["psnr_heldout"]
    assert out["ssim_heldout"] > 0.9
    assert out["n_gaussians"] > points.shape[0]  # densification added Gaussians
    assert out["heldout_rgb"].shape == (3, 48, 64, 3)


def test_latent_distillation_learns_the_feature_maps(scene):
    rgb, cfw, K, _, points, colors = scene
    maps = _feature_maps(rgb)
    params = SplatParams(iterations=120, densify_until=0, weight_features=1.0, latent_dim=4,
                         decoder_hidden=16, lr_decoder=1e-2, lr_latents=2e-2, n_threads=1)
    out = train_gaussians(rgb, cfw, K, points, colors, maps, params)
    feat_loss = out["curve"][:, 4]
    assert feat_loss[-10:].mean() < 0.5 * feat_loss[:10].mean()
    decoded = decode_features(out["latents"], out["decoder"])
    assert decoded["part"].shape == (out["n_gaussians"], 8)
    # The held-out view's rendered latent, decoded, points the same way as its target.
    v = int(out["heldout_views"][1])
    lat = out["heldout_latent"][1].reshape(12, 4, 16, 4, -1).mean((1, 3)).reshape(12 * 16, -1)
    pred = decode_features(lat, out["decoder"])["part"]
    target = maps["part"][v].reshape(-1, 8).astype(np.float32)
    mask = np.linalg.norm(target, axis=1) > 0
    cos = np.sum(pred[mask] * target[mask], 1) / (np.linalg.norm(pred[mask], axis=1) * np.linalg.norm(target[mask], axis=1) + 1e-9)
    assert cos.mean() > 0.8, cos.mean()


def test_norm_penalty_pulls_the_background_features_closer_to_zero(scene):
    """Where the teacher map is zero, penalising the decoded norm (not its square) leaves a
    smaller decoded norm on the held-out view."""
    rgb, cfw, K, _, points, colors = scene
    maps = _feature_maps(rgb)
    v = 8
    background = np.linalg.norm(maps["part"][v].astype(np.float32), axis=-1) == 0
    norms = {}
    for penalty in ("squared_norm", "norm"):
        params = SplatParams(iterations=120, densify_until=0, weight_features=1.0, latent_dim=4,
                             decoder_hidden=16, lr_decoder=1e-2, lr_latents=2e-2, n_threads=1,
                             background_penalty=penalty, feature_gate=False)
        out = train_gaussians(rgb, cfw, K, points, colors, maps, params)
        lat = out["heldout_latent"][1].reshape(12, 4, 16, 4, -1).mean((1, 3)).reshape(12 * 16, -1)
        pred = decode_features(lat, out["decoder"])["part"].reshape(12, 16, 8)
        norms[penalty] = float(np.linalg.norm(pred, axis=-1)[background].mean())
    assert norms["norm"] < 0.8 * norms["squared_norm"], norms


def test_feature_gate_makes_the_background_features_vanish(scene):
    """With the feature gate the decoded part features where the teacher is zero are far
    smaller than the decoder alone leaves them, and the covered cells keep their direction."""
    rgb, cfw, K, _, points, colors = scene
    maps = _feature_maps(rgb)
    v = 8
    target = maps["part"][v].astype(np.float32).reshape(-1, 8)
    background = np.linalg.norm(target, axis=-1) == 0
    norms, cosines = {}, {}
    for gate in (False, True):
        params = SplatParams(iterations=120, densify_until=0, weight_features=1.0, latent_dim=4,
                             decoder_hidden=16, lr_decoder=1e-2, lr_latents=2e-2, n_threads=1,
                             feature_gate=gate)
        out = train_gaussians(rgb, cfw, K, points, colors, maps, params)
        assert out["latents"].shape[1] == 4 + gate
        gates = out["latents"][:, -1]
        assert not gate or (gates.min() >= 0 and gates.max() <= 1)
        lat = out["heldout_latent"][1].reshape(12, 4, 16, 4, -1).mean((1, 3)).reshape(12 * 16, -1)
        pred = decode_features(lat, out["decoder"])["part"]
        norms[gate] = float(np.linalg.norm(pred[background], axis=-1).mean())
        covered = pred[~background]
        cosines[gate] = float(np.mean(np.sum(covered * target[~background], 1) / (
            np.linalg.norm(covered, axis=1) * np.linalg.norm(target[~background], axis=1) + 1e-9)))
    assert norms[True] < 0.3 * norms[False], norms
    assert cosines[True] > 0.8, cosines


def test_decode_features_scales_the_language_heads_by_the_gate():
    from stages.splatting.train import split_gate

    rng = np.random.default_rng(1)
    w = {"hidden.weight": rng.normal(size=(6, 4)).astype(np.float32),
         "hidden.bias": rng.normal(size=6).astype(np.float32)}
    for head in ("part", "dense"):
        w[f"heads.{head}.weight"] = rng.normal(size=(5, 6)).astype(np.float32)
        w[f"heads.{head}.bias"] = rng.normal(size=5).astype(np.float32)
    lat = rng.normal(size=(10, 4)).astype(np.float32)
    gate = rng.uniform(size=10).astype(np.float32)
    plain = decode_features(lat, w)
    gated = decode_features(np.concatenate([lat, gate[:, None]], 1), w)
    np.testing.assert_allclose(gated["part"], plain["part"] * gate[:, None], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(gated["dense"], plain["dense"], rtol=1e-6)
    assert split_gate(lat, 4)[1] is None
    with pytest.raises(ValueError, match="columns"):
        split_gate(np.zeros((3, 7)), 4)


def test_training_is_deterministic_for_a_seed(scene):
    rgb, cfw, K, _, points, colors = scene
    params = SplatParams(iterations=30, densify_from=10, densify_until=20, densify_every=10, n_threads=2)
    a = train_gaussians(rgb, cfw, K, points, colors, None, params)
    b = train_gaussians(rgb, cfw, K, points, colors, None, params)
    np.testing.assert_array_equal(a["means"], b["means"])
    np.testing.assert_array_equal(a["curve"][:, 1], b["curve"][:, 1])


def test_depth_initialisation_draws_its_share_from_the_foreground():
    """Half of each view's depth points come from the predicted object pixels (4 % of the image)."""
    from stages.splatting.train import _backproject_depth

    H, W = 40, 60
    depth = np.full((2, H, W), 0.5, np.float32)
    fg = np.zeros((2, H, W), bool)
    fg[:, 10:20, 20:30] = True                  # 100 of 2400 pixels
    K = np.array([[50.0, 0, W / 2], [0, 50.0, H / 2], [0, 0, 1]])
    K = np.stack([K, K])
    cfw = np.stack([np.eye(4), np.eye(4)])
    rgb = np.zeros((2, H, W, 3), np.uint8)
    rgb[fg] = 255                               # colour marks where a point came from
    for share, low, high in ((0.0, 0, 20), (0.5, 100, 115)):
        _, cols = _backproject_depth(rgb, depth, cfw, K, [0, 1], 200, np.random.default_rng(0),
                                     fg, share)
        assert len(cols) == 200
        assert low <= int((cols[:, 0] == 255).sum()) <= high


def _own_feature_cosine(out, rgb, cfw, K, maps) -> float:
    """Mean cosine, over every view's visible-surface Gaussians that land on a target cell,
    of each Gaussian's own decoded part feature and the target at its centre."""
    import torch

    from stages.splatting.rasterize import rasterize
    from stages.splatting.train import _visible_surface

    H, W = rgb.shape[1:3]
    t = {k: torch.tensor(np.asarray(out[k], np.float32)) for k in
         ("means", "quats", "log_scales", "opacity_logits", "colors")}
    total, count = 0.0, 0
    for v in range(len(rgb)):
        cam = torch.tensor(cfw[v], dtype=torch.float32)
        _img, depth, alpha, meta = rasterize(t["means"], t["quats"], torch.exp(t["log_scales"]),
                                             torch.sigmoid(t["opacity_logits"]), t["colors"], cam,
                                             torch.tensor(K[v], dtype=torch.float32), W, H,
                                             return_meta=True)
        index = _visible_surface(t["means"], meta["means2d"], meta["visible"], depth, alpha,
                                 cam, 0.01).numpy()
        xy = meta["means2d"].detach().numpy()[index]
        target = maps["part"][v].astype(np.float32)[(xy[:, 1] // 4).astype(int),
                                                     (xy[:, 0] // 4).astype(int)]
        pred = decode_features(out["latents"][index], out["decoder"])["part"]
        ok = np.linalg.norm(target, axis=1) > 0
        cos = np.sum(pred[ok] * target[ok], 1) / (np.linalg.norm(pred[ok], axis=1)
                                                  * np.linalg.norm(target[ok], axis=1) + 1e-9)
        total, count = total + float(cos.sum()), count + int(ok.sum())
    assert count > 50
    return total / count


def test_point_distillation_aligns_each_gaussians_own_feature(scene):
    """The query reads each Gaussian's own decoded feature; the point loss makes it agree
    with the teacher at the Gaussian's projected centre far better than the rendered loss
    alone, at the same colour quality."""
    rgb, cfw, K, _, points, colors = scene
    maps = _feature_maps(rgb)
    scores, psnrs = {}, {}
    for weight in (0.0, 1.0):
        params = SplatParams(iterations=120, densify_until=0, weight_features=1.0, latent_dim=4,
                             decoder_hidden=16, lr_decoder=1e-2, lr_latents=2e-2, n_threads=1,
                             weight_point=weight)
        out = train_gaussians(rgb, cfw, K, points, colors, maps, params)
        scores[weight], psnrs[weight] = _own_feature_cosine(out, rgb, cfw, K, maps), out["psnr_heldout"]
    assert scores[1.0] > scores[0.0] + 0.05, scores
    assert psnrs[1.0] > 28.0, psnrs


def test_visible_surface_keeps_the_front_gaussian_of_a_pixel():
    """Two opaque Gaussians on the optical axis, 1 m and 2 m away, and one off screen: only
    the front one is on the visible surface."""
    import torch

    from stages.splatting.rasterize import rasterize
    from stages.splatting.train import _visible_surface

    means = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [5.0, 0.0, 1.0]])
    quats = torch.tensor([[1.0, 0, 0, 0]] * 3)
    scales = torch.full((3, 3), 0.05)
    K = torch.tensor([[40.0, 0, 16], [0, 40.0, 12], [0, 0, 1]])
    cam = torch.eye(4)
    _img, depth, alpha, meta = rasterize(means, quats, scales, torch.full((3,), 0.99),
                                         torch.ones(3, 3), cam, K, 32, 24, return_meta=True)
    index = _visible_surface(means, meta["means2d"], meta["visible"], depth, alpha, cam, 0.2)
    assert index.tolist() == [0]
