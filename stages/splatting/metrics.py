"""Image metrics used as losses and for held-out evaluation: PSNR and SSIM (torch)."""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F


def psnr(pred: torch.Tensor, target: torch.Tensor) -> float:
    """Peak signal-to-noise ratio (dB) of images in 0..1 (any equal shapes); pred is clipped."""
    mse = torch.mean((pred.clamp(0, 1) - target) ** 2).item()
    return float("inf") if mse == 0 else -10.0 * math.log10(mse)


def _gauss_window(size: int, sigma: float, dtype: torch.dtype, device) -> torch.Tensor:
    x = torch.arange(size, dtype=dtype, device=device) - (size - 1) / 2
    g = torch.exp(-x * x / (2 * sigma * sigma))
    return g / g.sum()


def _blur(t: torch.Tensor, size: int, sigma: float) -> torch.Tensor:
    """Separable Gaussian blur of [1, C, H, W] per channel, zero padding (same size)."""
    c = t.shape[1]
    g = _gauss_window(size, sigma, t.dtype, t.device)
    along_x = g.reshape(1, 1, 1, size).expand(c, 1, 1, size)
    along_y = g.reshape(1, 1, size, 1).expand(c, 1, size, 1)
    t = F.conv2d(t, along_x, padding=(0, size // 2), groups=c)
    return F.conv2d(t, along_y, padding=(size // 2, 0), groups=c)


def ssim_target_moments(target: torch.Tensor, size: int = 11, sigma: float = 1.5
                        ) -> tuple[torch.Tensor, torch.Tensor]:
    """The target's local mean and mean square ([1, C, H, W] each) for ``ssim``: constant
    for a training view, so a trainer computes them once per view instead of every step."""
    y = target.permute(2, 0, 1)[None]
    moments = _blur(torch.cat([y, y * y], dim=1), size, sigma)
    return moments[:, :y.shape[1]], moments[:, y.shape[1]:]


def ssim(pred: torch.Tensor, target: torch.Tensor, size: int = 11, sigma: float = 1.5,
         target_moments: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
    """Mean SSIM of images [H, W, C] in 0..1 (Gaussian 11x11 window, sigma 1.5, zero padding as in
    the 3DGS training code). Differentiable; returns a scalar tensor. target_moments: the
    target's ``ssim_target_moments`` (same size and sigma) when already computed."""
    c = pred.shape[-1]
    x = pred.permute(2, 0, 1)[None]
    y = target.permute(2, 0, 1)[None]
    mu_y, yy = target_moments if target_moments is not None else ssim_target_moments(
        target, size, sigma)
    # the prediction's three moments in one grouped convolution
    moments = _blur(torch.cat([x, x * x, x * y], dim=1), size, sigma)
    mu_x, xx, xy = moments[:, :c], moments[:, c:2 * c], moments[:, 2 * c:]
    sxx = xx - mu_x * mu_x
    syy = yy - mu_y * mu_y
    sxy = xy - mu_x * mu_y
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    num = (2 * mu_x * mu_y + c1) * (2 * sxy + c2)
    den = (mu_x * mu_x + mu_y * mu_y + c1) * (sxx + syy + c2)
    return (num / den).mean()
