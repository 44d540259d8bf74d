"""Fused training losses: ``l1_loss``, F.l1_loss (mean reduction) in one numba pass.

torch's single-threaded CPU L1 makes several passes over the image (sub, abs, mean; then sgn,
mul, div in the backward): at 320x240x19 that was ~7 ms of a ~30 ms training step. Here the
forward reads prediction and target once, sums |pred - target| and, where a gradient will be
needed, writes sign(pred - target) / N in the same pass, so the backward only scales it.

The value does not depend on the thread count: each row (first axis after flattening to
[rows, row_len]) is summed by one thread, and the row sums are added in order.
"""
from __future__ import annotations

import numba as nb
import numpy as np
import torch
import torch.nn.functional as F

from . import kernels  # noqa: F401  first: it picks numba's vector width before any @njit

# No 'nnan'/'ninf': a NaN in the prediction must reach the loss and its gradient, as in torch;
# no 'contract' (kernels.FASTMATH: cached and freshly compiled code would differ).
_FAST = {"reassoc", "arcp", "nsz"}


@nb.njit(parallel=True, fastmath=_FAST, cache=True)
def _l1_rows(pred, target, scale, want_grad, row_sums, out_grad):
    """pred, target, out_grad [R, M] (same float dtype); row_sums [R] float64 (filled);
    out_grad[r, m] = sign(pred - target) x scale (0 where equal, NaN where either is NaN),
    written only if want_grad."""
    zero = scale * 0
    for r in nb.prange(pred.shape[0]):
        acc = zero
        if want_grad:
            for m in range(pred.shape[1]):
                d = pred[r, m] - target[r, m]
                acc += abs(d)
                out_grad[r, m] = scale if d > zero else (-scale if d < zero else d * zero)
        else:
            for m in range(pred.shape[1]):
                acc += abs(pred[r, m] - target[r, m])
        row_sums[r] = acc


@nb.njit(cache=True)
def _ordered_sum(values):
    total = 0.0
    for v in values:
        total += v
    return total


class _L1(torch.autograd.Function):
    @staticmethod
    def forward(ctx, pred, target):
        n = pred.numel()
        p = pred.detach().contiguous().reshape(pred.shape[0] if pred.ndim > 1 else 1, -1).numpy()
        t = target.detach().contiguous().reshape(p.shape).numpy()
        want_grad = any(ctx.needs_input_grad)
        grad_unit = np.empty(p.shape if want_grad else (1, 1), p.dtype)
        row_sums = np.empty(p.shape[0], np.float64)
        _l1_rows(p, t, p.dtype.type(1.0 / n), want_grad, row_sums, grad_unit)
        if want_grad:
            ctx.grad_unit = torch.from_numpy(grad_unit).reshape(pred.shape)
        return torch.tensor(_ordered_sum(row_sums) / n, dtype=pred.dtype)

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_out):
        # grad_out = 1 (a bare loss.backward()) needs no pass over the image at all
        g = ctx.grad_unit if bool(grad_out == 1) else ctx.grad_unit * grad_out
        return (g if ctx.needs_input_grad[0] else None,
                -g if ctx.needs_input_grad[1] else None)


def l1_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """mean |pred - target| over all elements, differentiable in both; equals
    ``F.l1_loss(pred, target)`` (float rounding aside; subgradient 0 at ties, as torch).

    pred, target: same shape, same dtype (float32/float64), CPU. Anything else (broadcasting,
    other dtypes or devices, empty tensors) goes to F.l1_loss itself.
    """
    if (pred.shape != target.shape or pred.dtype != target.dtype or pred.device.type != "cpu"
            or target.device.type != "cpu" or pred.dtype not in (torch.float32, torch.float64)
            or pred.numel() == 0):
        return F.l1_loss(pred, target)
    return _L1.apply(pred, target)
