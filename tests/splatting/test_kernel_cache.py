"""Kernels loaded from numba's disk cache compute what freshly compiled ones compute.

With LLVM's fp contraction allowed, the in-process code and the cached object code fused
multiply-adds differently, and a process that loaded the cache trained another field
(stages/splatting/kernels.py). Two processes share an empty cache directory: the first
compiles and writes it, the second loads it; their renders and gradients must agree bit for bit.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

RENDER = r"""
import hashlib, json
import torch
from stages.splatting import kernels
from stages.splatting.rasterize import rasterize
from tests.splatting.synthetic import pinhole, random_gaussians

torch.set_num_threads(1)
leaves = [t.float().requires_grad_(True) for t in random_gaussians(600, 19, 3)]
K, cam = pinhole(64, 48, 70.0, dtype=torch.float32), torch.eye(4, dtype=torch.float32)
image, depth, alpha = rasterize(*leaves, cam, K, 64, 48, backend="numba")
g = torch.Generator().manual_seed(0)
sum((t * torch.randn(t.shape, generator=g)).sum() for t in (image, depth, alpha)).backward()
out = [image, depth, alpha] + [t.grad for t in leaves]
print(json.dumps({
    "hashes": [hashlib.sha256(t.detach().numpy().tobytes()).hexdigest() for t in out],
    "cache_hits": sum(kernels.composite_forward.stats.cache_hits.values())}))
"""


def _render(cache_dir: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), OMP_NUM_THREADS="1",
               PYTHONPATH=str(REPO))
    done = subprocess.run([sys.executable, "-c", RENDER], cwd=REPO, env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_cached_kernels_render_what_fresh_ones_do(tmp_path):
    compiled = _render(tmp_path)
    loaded = _render(tmp_path)
    assert compiled["cache_hits"] == 0 and loaded["cache_hits"] == 1
    assert loaded["hashes"] == compiled["hashes"]
