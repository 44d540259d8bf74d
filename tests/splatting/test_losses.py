"""The training losses' fast forms equal their plain definitions."""
import torch
import torch.nn.functional as F

from stages.splatting import train
from stages.splatting.metrics import ssim, ssim_target_moments
from stages.splatting.params import SplatParams


def _plain_feature_loss(latent_img, maps, v, decoder, p):
    """The docstring of train._feature_loss, written out with the decoded features."""
    total = torch.zeros(())
    for name, m in maps.items():
        h, w = m.shape[1:3]
        pooled = F.adaptive_avg_pool2d(latent_img.permute(2, 0, 1)[None], (h, w))
        pred = decoder(pooled[0].permute(1, 2, 0).reshape(h * w, -1))[name]
        target = m[v].float().reshape(h * w, -1)
        mask = target.norm(dim=1) > 0
        loss = (1 - F.cosine_similarity(pred[mask], target[mask], dim=1)).mean()
        if p.weight_background > 0 and (~mask).any():
            norm = pred.norm(dim=1)
            loss = loss + p.weight_background * (norm[~mask].square().mean()
                                                 + (norm[mask] - target[mask].norm(dim=1)).square().mean())
        total = total + train._head_weight(name, p) * loss
    return total


def test_feature_loss_equals_the_decoded_features_loss():
    torch.manual_seed(0)
    p = SplatParams()
    decoder = train._Decoder(16, 64, {"object": 384, "part": 384, "dense": 32})
    maps = {}
    for name, d in (("object", 384), ("part", 384), ("dense", 32)):
        target = F.normalize(torch.randn(2, 12, 16, d), dim=-1)
        if name != "dense":                 # the background: no target on a third of the view
            target[:, :4] = 0
        maps[name] = target.half()
    latent = torch.randn(48, 64, 16, requires_grad=True)
    plain = _plain_feature_loss(latent, maps, 1, decoder, p)
    (grad_plain,) = torch.autograd.grad(plain, latent)
    fast = train._feature_loss(latent, train._FeatureTargets(maps), 1, decoder, p)
    (grad_fast,) = torch.autograd.grad(fast, latent)
    assert torch.allclose(fast, plain, rtol=1e-5)
    assert torch.allclose(grad_fast, grad_plain, rtol=1e-4, atol=1e-6 * grad_plain.abs().max())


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
