"""The fused L1 loss equals F.l1_loss: value and gradients, float32 and float64, ties included."""
import pytest
import torch
import torch.nn.functional as F

from stages.splatting.losses import l1_loss


def _pair(shape, dtype, seed):
    g = torch.Generator().manual_seed(seed)
    pred = torch.rand(shape, generator=g, dtype=dtype)
    target = torch.rand(shape, generator=g, dtype=dtype)
    flat = target.view(-1)
    flat[::7] = pred.view(-1)[::7]  # ties: the subgradient there is 0, as in torch
    return pred, target


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("shape", [(24, 32, 19), (37, 5), (101,)])
def test_value_and_gradients_equal_torch(dtype, shape):
    pred, target = _pair(shape, dtype, seed=3)
    out = {}
    for name, fn in (("fused", l1_loss), ("torch", F.l1_loss)):
        p, t = pred.clone().requires_grad_(True), target.clone().requires_grad_(True)
        loss = fn(p, t)
        (0.8 * loss).backward()  # a scaled cotangent, as in the training loss
        out[name] = (loss.detach(), p.grad, t.grad)
    rtol = 1e-6 if dtype == torch.float32 else 1e-12
    assert out["fused"][0].dtype == dtype
    assert torch.allclose(out["fused"][0], out["torch"][0], rtol=rtol, atol=0)
    for got, want in zip(out["fused"][1:], out["torch"][1:]):
        assert torch.equal(got, want)
    assert (out["fused"][1].view(-1)[::7] == 0).all()


def test_unit_cotangent_and_no_grad_paths():
    pred, target = _pair((16, 16, 4), torch.float32, seed=5)
    p = pred.clone().requires_grad_(True)
    l1_loss(p, target).backward()
    p_ref = pred.clone().requires_grad_(True)
    F.l1_loss(p_ref, target).backward()
    assert torch.equal(p.grad, p_ref.grad)
    with torch.no_grad():
        assert torch.allclose(l1_loss(pred, target), F.l1_loss(pred, target), rtol=1e-6)


def test_nan_reaches_the_loss_and_the_gradient():
    pred, target = _pair((8, 8), torch.float32, seed=6)
    pred[2, 3] = float("nan")
    p = pred.clone().requires_grad_(True)
    loss = l1_loss(p, target)
    loss.backward()
    assert torch.isnan(loss)
    assert torch.isnan(p.grad[2, 3]) and torch.isfinite(p.grad[0, 0])


def test_value_is_independent_of_the_thread_count():
    import numba

    pred, target = _pair((64, 40, 19), torch.float32, seed=7)
    values = []
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            values.append(l1_loss(pred, target).item())
    finally:
        numba.set_num_threads(before)
    assert len(set(values)) == 1


def test_other_inputs_go_to_torch():
    pred = torch.rand(4, 3, dtype=torch.float64)
    target = torch.rand(3, dtype=torch.float64)  # broadcasting: torch's own path
    with pytest.warns(UserWarning):
        assert torch.allclose(l1_loss(pred, target), F.l1_loss(pred, target))


def test_importing_the_losses_first_keeps_512_bit_vectors():
    # kernels.py asks numba for 512-bit vectors on AVX-512 hosts; that works only before the
    # first @njit of the process, which must not be the losses module's own.
    import subprocess
    import sys

    code = ("import stages.splatting.losses\n"
            "import llvmlite.binding as llvm\n"
            "from numba.core import registry\n"
            "f = registry.cpu_target.target_context.codegen()._tm_features\n"
            "avx512 = llvm.get_host_cpu_features().get('avx512f', False)\n"
            "print(int(not avx512 or '-prefer-256-bit' in f))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "1"
