"""Feature Gaussian splatting on the CPU: projection, tile rasteriser, training, PLY export.

Public entry points:
- ``rasterize`` (rasterize.py): one differentiable render of Gaussians carrying C features.
- ``train_gaussians`` / ``decode_features`` (train.py): fit a feature field to posed views.
- ``write_ply`` / ``read_ply`` (ply.py): the standard 3DGS PLY with latent extra properties.

Conventions follow gsplat: OpenCV ``cam_from_world`` (x right, y down, z forward), wxyz
quaternions, pixel centres at +0.5, alpha floor 1/255, alpha clamp 0.99, transmittance stop
1e-4, 0.3 px^2 low-pass dilation of the 2D covariance.
"""
import os as _os
from pathlib import Path as _Path

# Set before numba is imported: compiled kernels are cached under the repo's ignored .cache/
# (a cold compile takes about 18 s; cached and compiled kernels agree, see kernels.py).
# OMP_WAIT_POLICY only helps if set before torch is imported.
_os.environ.setdefault("NUMBA_CACHE_DIR", str(_Path(__file__).resolve().parents[2] / ".cache" / "numba"))
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# numba would first try TBB, whose installed version it rejects with a warning; OpenMP works.
_os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")

# numba fixes its CPU features at the first @njit of the process; importing the kernels now
# lets them choose (512-bit vectors on AVX-512 hosts) before any sibling module's @njit does.
from . import kernels as _kernels  # noqa: E402,F401
