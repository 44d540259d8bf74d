"""The one render entry point: ``rasterize`` (numba tile rasteriser, dense reference or gsplat).

    image, depth, alpha = rasterize(means, quats, scales, opacities, features,
                                    cam_from_world, K, width, height, backend="numba")

The numba backend projects, bins and composites in numba and differentiates through two
torch.autograd.Functions (projection, compositing) whose backwards are hand-written kernels. The same call
maps onto ``gsplat.rasterization(colors=features, sh_degree=None, render_mode="RGB+D")`` on a
CUDA machine with gsplat installed (``backend="gsplat"``, or ``"auto"``).
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
import torch

from . import kernels
from .projection import EPS2D, NEAR
from .projection_kernels import ProjectFast
from .reference import rasterize_reference

Backend = Literal["auto", "numba", "reference", "gsplat"]


def gsplat_available() -> bool:
    """True where the gsplat backend can run: CUDA present and gsplat importable."""
    if not torch.cuda.is_available():
        return False
    try:
        import gsplat  # noqa: F401
    except ImportError:
        return False
    return True


def resolve_backend(backend: Backend) -> str:
    """``auto`` -> gsplat where available, else numba; other names pass through."""
    if backend == "auto":
        return "gsplat" if gsplat_available() else "numba"
    return backend


class _Composite(torch.autograd.Function):
    """Tile compositing of projected Gaussians; forward and backward are numba kernels.

    Image [H, W, C] and depth [H, W] are separate outputs (the kernels treat the depth as one
    more channel internally), so autograd never builds zero-filled gradients of slices.
    """

    @staticmethod
    def forward(ctx, means2d, conics, opac, features, depths, half, tile_offsets, pair_gauss,
                width, height, tiles_x):
        np_args = [t.detach().contiguous().numpy() for t in (means2d, conics, opac)]
        dtype = np_args[0].dtype
        feats = np.concatenate([features.detach().numpy(), depths.detach().numpy()[:, None]], 1)
        np_args += [feats, half.numpy()]
        consts = kernels.kernel_constants(dtype)
        n_ch = features.shape[1]
        # every pixel belongs to a tile, so the kernel overwrites all of these
        img = np.empty((height, width, n_ch), dtype)
        depth = np.empty((height, width), dtype)
        trans = np.empty((height, width), dtype)
        last = np.empty((height, width), np.int64)
        steps = np.empty(tile_offsets.shape[0] - 1, np.int64)
        kernels.composite_forward(*np_args, tile_offsets, pair_gauss, width, height, tiles_x,
                                  consts, img, depth, trans, last, steps)
        ctx.np_args, ctx.consts = np_args, consts
        ctx.tiles = (tile_offsets, pair_gauss, width, height, tiles_x)
        ctx.trans, ctx.last = trans, last
        steps_t = torch.from_numpy(steps)
        ctx.mark_non_differentiable(steps_t)
        return torch.from_numpy(img), torch.from_numpy(depth), torch.from_numpy(1.0 - trans), steps_t

    @staticmethod
    def backward(ctx, grad_img, grad_depth, grad_alpha, _grad_steps):
        tile_offsets, pair_gauss, width, height, tiles_x = ctx.tiles
        means2d, conics, opac, feats, half = ctx.np_args
        n_ch = feats.shape[1]  # features + depth
        dtype = means2d.dtype

        def cotangent(grad, shape):
            return np.zeros(shape, dtype) if grad is None else grad.contiguous().numpy()

        rows = np.empty((pair_gauss.shape[0], kernels.N_GRAD_GEOM + n_ch), dtype)
        kernels.composite_backward(means2d, conics, opac, feats, half, tile_offsets, pair_gauss, width,
                                   height, tiles_x, ctx.consts, ctx.trans, ctx.last,
                                   cotangent(grad_img, (height, width, n_ch - 1)),
                                   cotangent(grad_depth, (height, width)),
                                   cotangent(grad_alpha, (height, width)), rows)
        per_gauss = np.zeros((means2d.shape[0], rows.shape[1]), dtype)
        kernels.sum_rows(rows, pair_gauss, per_gauss)
        per_gauss = torch.from_numpy(per_gauss)
        return (per_gauss[:, 0:2], per_gauss[:, 2:5], per_gauss[:, 5], per_gauss[:, 6:-1],
                per_gauss[:, -1], None, None, None, None, None, None)


def _rasterize_numba(means, quats, scales, opacities, features, cam_from_world, K, width, height):
    tiles_x, tiles_y = math.ceil(width / kernels.TILE), math.ceil(height / kernels.TILE)
    means2d, conics, depths, half, lo, hi = ProjectFast.apply(
        means, quats, scales, opacities, cam_from_world, K, width, height, tiles_x, tiles_y)
    lo_np, hi_np = lo.numpy(), hi.numpy()
    depth_bits = depths.detach().numpy().view(np.uint32 if depths.dtype == torch.float32 else np.uint64)
    order = kernels.front_to_back(depth_bits.astype(np.uint64), hi_np[:, 0] >= 0)
    tile_offsets, pair_gauss = kernels.bin_tiles(lo_np, hi_np, order, tiles_x, tiles_y)
    # Culled Gaussians (behind the camera, degenerate, off-screen) are in no tile list, so their
    # opacity is never read and gets no gradient: no need to mask it.
    image, depth, alpha, steps = _Composite.apply(means2d, conics, opacities, features, depths,
                                                  half, tile_offsets, pair_gauss, width, height,
                                                  tiles_x)
    meta = {"means2d": means2d, "visible": torch.from_numpy(hi_np[:, 0] >= 0),
            "n_pairs": int(pair_gauss.shape[0]),
            "pixel_pairs": int(steps.sum()) * kernels.TILE * kernels.TILE}
    return image, depth, alpha, meta


def _rasterize_gsplat(means, quats, scales, opacities, features, cam_from_world, K, width, height):
    import gsplat

    colors, alphas, info = gsplat.rasterization(
        means, quats, scales, opacities, features, viewmats=cam_from_world[None], Ks=K[None],
        width=width, height=height, sh_degree=None, render_mode="RGB+D", eps2d=EPS2D,
        near_plane=NEAR)
    meta = {"means2d": info["means2d"], "visible": (info["radii"] > 0).reshape(means.shape[0], -1).any(-1),
            "n_pairs": int(info.get("isect_ids", torch.empty(0)).numel()), "pixel_pairs": 0}
    return colors[0, ..., :-1], colors[0, ..., -1], alphas[0, ..., 0], meta


def rasterize(means: torch.Tensor, quats: torch.Tensor, scales: torch.Tensor,
              opacities: torch.Tensor, features: torch.Tensor, cam_from_world: torch.Tensor,
              K: torch.Tensor, width: int, height: int, backend: Backend = "numba",
              return_meta: bool = False):
    """Render N Gaussians carrying C features into one pinhole view.

    means [N, 3] m (world), quats [N, 4] wxyz (any norm), scales [N, 3] m, opacities [N] in
    [0, 1], features [N, C] (e.g. RGB in 0..1 and a latent), cam_from_world [4, 4] (OpenCV),
    K [3, 3] pixels, width/height pixels. float32 or float64 (all the same dtype, CPU tensors
    for numba/reference). Returns image [H, W, C], accumulated depth [H, W] (m; expected depth
    is depth / alpha) and alpha [H, W]; with ``return_meta`` also a dict with ``means2d``
    (the tensor whose .grad drives densification, after retain_grad), ``visible`` [N] bool,
    ``n_pairs`` (tile-Gaussian pairs) and ``pixel_pairs`` (pixel-Gaussian pairs evaluated).
    Differentiable w.r.t. means, quats, scales, opacities and features.
    """
    name = resolve_backend(backend)
    if means.ndim != 2 or means.shape[1] != 3 or features.shape[0] != means.shape[0]:
        raise ValueError(f"rasterize: means must be [N, 3] and features [N, C]; got "
                         f"{tuple(means.shape)} and {tuple(features.shape)}")
    if name == "reference":
        image, depth, alpha = rasterize_reference(means, quats, scales, opacities, features,
                                                  cam_from_world, K, width, height)
        meta = {"means2d": None, "visible": None, "n_pairs": 0,
                "pixel_pairs": width * height * means.shape[0]}
    elif name == "numba":
        image, depth, alpha, meta = _rasterize_numba(means, quats, scales, opacities, features,
                                                     cam_from_world, K, width, height)
    elif name == "gsplat":
        image, depth, alpha, meta = _rasterize_gsplat(means, quats, scales, opacities, features,
                                                      cam_from_world, K, width, height)
    else:
        raise ValueError(f"rasterize: unknown backend {backend!r}; use auto, numba, reference or gsplat")
    if return_meta:
        return image, depth, alpha, meta
    return image, depth, alpha
