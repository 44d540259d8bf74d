"""The numba projection (values, footprints, hand-written gradients) against projection.project."""
import math

import numpy as np
import torch

from stages.splatting import kernels
from stages.splatting.projection import footprint, project
from stages.splatting.projection_kernels import ProjectFast

from .synthetic import look_at, pinhole, random_gaussians

WIDTH, HEIGHT = 64, 48


def _scene(seed: int):
    means, quats, scales, opac, _ = random_gaussians(300, 1, seed)
    # Spread them so some lie behind the camera, some far outside the frustum (clamped
    # Jacobian) and some are faint enough to be culled by the footprint.
    g = torch.Generator().manual_seed(seed)
    means = means + torch.randn(means.shape, generator=g, dtype=means.dtype) * torch.tensor(
        [2.0, 2.0, 1.5], dtype=means.dtype)
    opac = opac * torch.where(torch.rand(opac.shape, generator=g, dtype=opac.dtype) < 0.1, 1e-3, 1.0)
    quats = quats * 3.0  # not unit: the normalisation is part of the gradient
    cfw = torch.from_numpy(look_at(np.array([0.4, -0.3, -0.5]), np.array([0.0, 0.1, 3.0]),
                                   up=(0.0, -1.0, 0.0)))
    K = pinhole(WIDTH, HEIGHT, 1.1 * WIDTH)
    return means, quats, scales, opac, cfw, K


def _rel_err(a, b):
    return float((a - b).norm() / b.norm().clamp(min=1e-300))


def test_values_and_footprints_match_torch_projection():
    means, quats, scales, opac, cfw, K = _scene(0)
    tiles_x, tiles_y = math.ceil(WIDTH / kernels.TILE), math.ceil(HEIGHT / kernels.TILE)
    ref = project(means, quats, scales, cfw, K, WIDTH, HEIGHT)
    m2, con, dep, half, lo, hi = ProjectFast.apply(means, quats, scales, opac, cfw, K, WIDTH,
                                                   HEIGHT, tiles_x, tiles_y)
    valid = ref.valid
    assert 0 < int(valid.sum()) < means.shape[0], "the scene must have culled and kept Gaussians"
    ref_half = footprint(ref, opac, WIDTH, HEIGHT)
    kept = ref_half[:, 0] >= 0
    assert 0 < int(kept.sum()) < int(valid.sum()), "some valid Gaussians must be culled off-screen/faint"
    np.testing.assert_array_equal((half[:, 0] >= 0).numpy(), kept.numpy())
    for name, fast, slow in (("means2d", m2, ref.means2d), ("conics", con, ref.conics),
                             ("depths", dep, ref.depths), ("half", half, ref_half)):
        fast, slow = fast[valid], slow[valid]
        assert _rel_err(fast, slow.detach()) < 1e-12, name
    # tile ranges as the torch formula gives them
    lo_ref = torch.clamp(torch.floor((ref.means2d - ref_half) / kernels.TILE), min=0)
    hi_ref = torch.clamp(torch.floor((ref.means2d + ref_half) / kernels.TILE), min=0)
    limit = torch.tensor([tiles_x - 1, tiles_y - 1], dtype=lo_ref.dtype)
    np.testing.assert_array_equal(lo[kept].numpy(), torch.minimum(lo_ref, limit)[kept].detach().numpy())
    np.testing.assert_array_equal(hi[kept].numpy(), torch.minimum(hi_ref, limit)[kept].detach().numpy())
    assert (hi[~kept] == -1).all()


def test_gradients_match_torch_autograd():
    means, quats, scales, opac, cfw, K = _scene(1)
    tiles_x, tiles_y = math.ceil(WIDTH / kernels.TILE), math.ceil(HEIGHT / kernels.TILE)
    g = torch.Generator().manual_seed(5)
    grads = {}
    for name in ("torch", "numba"):
        leaves = [t.clone().requires_grad_(True) for t in (means, quats, scales)]
        if name == "torch":
            proj = project(*leaves, cfw, K, WIDTH, HEIGHT)
            outs, valid = (proj.means2d, proj.conics, proj.depths), proj.valid
            cot = [torch.randn(t.shape, generator=g, dtype=t.dtype) for t in outs]
            # the rasteriser never sends gradient to culled (invalid) Gaussians
            cot = [c * valid.reshape(-1, *([1] * (c.ndim - 1))) for c in cot]
        else:
            outs = ProjectFast.apply(*leaves, opac, cfw, K, WIDTH, HEIGHT, tiles_x, tiles_y)[:3]
        sum((o * c).sum() for o, c in zip(outs, cot)).backward()
        grads[name] = [t.grad for t in leaves]
    for name, fast, ref in zip(("d_means", "d_quats", "d_scales"), grads["numba"], grads["torch"]):
        assert float(ref.abs().max()) > 0, name
        assert _rel_err(fast, ref) < 1e-6, name
        np.testing.assert_allclose(fast.numpy(), ref.numpy(), rtol=1e-6,
                                   atol=1e-9 * float(ref.abs().max()), err_msg=name)


def test_float32_runs_in_float32():
    means, quats, scales, opac, cfw, K = (t.float() for t in _scene(2))
    outs = ProjectFast.apply(means.requires_grad_(True), quats, scales, opac, cfw, K, WIDTH, HEIGHT,
                             4, 3)
    assert all(o.dtype == torch.float32 for o in outs[:4])
    outs[0].sum().backward()
    assert means.grad.dtype == torch.float32 and torch.isfinite(means.grad).all()


def test_front_to_back_is_a_stable_argsort_of_the_kept():
    rng = np.random.default_rng(0)
    for dtype, uint in ((np.float32, np.uint32), (np.float64, np.uint64)):
        depths = (rng.random(5000) * 3 + 0.02).astype(dtype)
        depths[rng.random(5000) < 0.2] = depths[0]  # many ties: order among them is by index
        depths[:3] = [1e-2, 2.0 ** -8, 250.0]  # digits in every radix pass
        kept = rng.random(5000) < 0.9
        order = kernels.front_to_back(depths.view(uint).astype(np.uint64), kept)
        ref = torch.argsort(torch.from_numpy(depths), stable=True).numpy()
        np.testing.assert_array_equal(order, ref[kept[ref]])
