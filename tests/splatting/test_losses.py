"""The training losses' fast forms equal their plain definitions."""
import pytest
import torch
import torch.nn.functional as F

from stages.splatting import train
from stages.splatting.metrics import ssim, ssim_target_moments
from stages.splatting.params import SplatParams


def _plain_feature_loss(latent_img, alpha, maps, v, decoder, p):
    """The docstring of train._feature_loss, written out with the decoded features."""
    total = torch.zeros(())
    covered_cells = cell_gate = None
    for name, m in maps.items():
        h, w = m.shape[1:3]
        pooled = F.adaptive_avg_pool2d(latent_img.permute(2, 0, 1)[None], (h, w))
        pooled = pooled[0].permute(1, 2, 0).reshape(h * w, -1)
        pred = decoder(pooled[:, :16])[name]
        target = m[v].float().reshape(h * w, -1)
        mask = target.norm(dim=1) > 0
        if pooled.shape[1] == 17 and name in train.GATED_HEADS:
            cell_alpha = F.adaptive_avg_pool2d(alpha[None, None], (h, w)).reshape(-1)
            cell_gate = (pooled[:, 16] / (cell_alpha + 1e-3)).clamp(max=1.0)
            pred = pred * cell_gate[:, None]
            covered_cells = mask if covered_cells is None else covered_cells | mask
        loss = (1 - F.cosine_similarity(pred[mask], target[mask], dim=1)).mean()
        if p.weight_background > 0 and (~mask).any():
            norm = pred.norm(dim=1)
            loss = loss + p.weight_background * (norm[~mask].square().mean()
                                                 + (norm[mask] - target[mask].norm(dim=1)).square().mean())
        total = total + train._head_weight(name, p) * loss
    if covered_cells is not None:
        total = total + p.weight_gate * F.binary_cross_entropy(cell_gate.clamp(1e-6, 1 - 1e-6),
                                                               covered_cells.float())
    return total


@pytest.mark.parametrize("gated", [False, True])
def test_feature_loss_equals_the_decoded_features_loss(gated):
    torch.manual_seed(0)
    p = SplatParams()
    decoder = train._Decoder(16, 64, {"object": 384, "part": 384, "dense": 32})
    maps = {}
    for name, d in (("object", 384), ("part", 384), ("dense", 32)):
        target = F.normalize(torch.randn(2, 12, 16, d), dim=-1)
        if name != "dense":                 # the background: no target on a third of the view
            target[:, :4] = 0
        maps[name] = target.half()
    channels = [torch.randn(48, 64, 16)]
    if gated:                               # a composited gate never exceeds the alpha
        channels.append(torch.rand(48, 64, 1) * 0.5)
    latent = torch.cat(channels, -1).requires_grad_(True)
    alpha = (0.5 + 0.5 * torch.rand(48, 64)).requires_grad_(True)
    plain = _plain_feature_loss(latent, alpha, maps, 1, decoder, p)
    grad_plain = torch.autograd.grad(plain, (latent, alpha), allow_unused=True)
    fast = train._feature_loss(latent, alpha, train._FeatureTargets(maps), 1, decoder, p)
    grad_fast = torch.autograd.grad(fast, (latent, alpha), allow_unused=True)
    assert torch.allclose(fast, plain, rtol=1e-5)
    for g_fast, g_plain in zip(grad_fast, grad_plain):
        if g_plain is None:                 # no gate: the alpha plays no part
            assert g_fast is None
            continue
        assert torch.allclose(g_fast, g_plain, rtol=1e-4, atol=1e-6 * g_plain.abs().max() + 1e-12)


def test_pool_to_is_the_adaptive_average_pool():
    image = torch.randn(30, 40, 5)
    for h, w in ((10, 8), (7, 9)):          # divisible (reshape-mean) and not (adaptive)
        expected = F.adaptive_avg_pool2d(image.permute(2, 0, 1)[None], (h, w))[0]
        assert torch.allclose(train._pool_to(image, h, w),
                              expected.permute(1, 2, 0).reshape(h * w, 5), atol=1e-6)


def test_ssim_with_cached_target_moments_is_unchanged():
    torch.manual_seed(1)
    pred, target = torch.rand(40, 50, 3), torch.rand(40, 50, 3)
    assert torch.allclose(ssim(pred, target, target_moments=ssim_target_moments(target)),
                          ssim(pred, target))
    assert float(ssim(target, target)) > 0.999
