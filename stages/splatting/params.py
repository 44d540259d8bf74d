"""Config of the splat stage (kept free of torch so the CLI starts fast)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class SplatParams:
    """Training settings of the feature Gaussian field (config section ``splat``)."""

    iterations: int = 1300
    """Optimisation steps, one training view each (1300: the drill field's held-out PSNR is
    within 0.1 dB of 1500 iterations', docs/results/splat.md)."""
    n_threads: int = 2
    """CPU threads for torch and numba (one is sometimes faster on a loaded machine)."""
    seed: int = 0
    """Seed of every random choice (view order, initial latents, splits): fixed seed, same field."""
    backend: Literal["auto", "numba", "reference", "gsplat"] = "auto"
    """Renderer: auto = gsplat on CUDA when installed, else the numba CPU rasteriser."""
    downscale: int = 1
    """Integer factor by which images are area-averaged before training (1 = full size)."""
    heldout_every: int = 8
    """Views with index % heldout_every == 0 are held out for evaluation (0 = none)."""
    latent_dim: int = 16
    """Dimension d of the per-Gaussian latent feature."""
    decoder_hidden: int = 64
    """Hidden width of the decoder MLP (latent -> hidden -> one head per feature map)."""
    weight_features: float = 0.1
    """Weight of the whole latent distillation loss relative to the colour loss."""
    weight_object: float = 1.0
    """Weight of the object-level feature head (L_obj)."""
    weight_part: float = 1.0
    """Weight of the part-level feature head (L_part)."""
    weight_background: float = 0.5
    """Background constraint of the distilled features: weight of the squared decoded norm
    where a head's teacher map is zero (and of (norm - 1)^2 where it is a unit vector),
    relative to that head's cosine loss; 0 = cosine on covered pixels only."""
    background_penalty: Literal["squared_norm", "norm"] = "squared_norm"
    """Penalty of the decoded feature where the teacher is zero: its squared norm, or its
    norm (whose pull does not fade near zero)."""
    feature_gate: bool = True
    """Give every Gaussian a feature gate sigmoid(g_i) in [0, 1], composited like its latent,
    that scales the decoded object and part features: the table and empty space can then
    carry features that are really zero, as the teacher's are outside every mask, rather than
    a small decoded norm whose relevance is still high (docs/results/splat.md, session 13)."""
    weight_gate: float = 0.5
    """Weight of the gate's binary cross-entropy against the teacher's coverage (cells with an
    object or part feature), relative to a head's cosine loss."""
    weight_point: float = 0.5
    """Weight of the point distillation, relative to a head's cosine loss on the rendered map:
    each sampled Gaussian on the visible surface of a view decodes its own latent, and the
    cosine to the teacher's feature at its projected centre is added. The query reads the
    Gaussians' own features, which the rendered loss constrains only as blends (benchmark
    LSR of "ours" 14/22 at 0, 17/22 at 0.5, docs/results/lsr.md, session 17). 0 = off."""
    point_heads: Literal["all", "object"] = "all"
    """Heads the point distillation trains: every head, or the object head only (the one the
    query's first level reads for every Gaussian of the scene)."""
    point_samples: int = 4096
    """Visible-surface Gaussians sampled per view for the point distillation."""
    point_depth_tol_m: float = 0.01
    """A Gaussian counts as on the visible surface where its camera depth is within this of
    the rendered expected depth at its centre pixel (m)."""
    lambda_dense: float = 0.5
    """Weight lambda of the dense backbone (DINO-like) feature head (L_dense)."""
    lambda_dssim: float = 0.2
    """Share of D-SSIM in the colour loss (3DGS: 0.2)."""
    background: float = 0.0
    """Grey level (0..1) composited behind the Gaussians."""
    lr_means: float = 1.6e-4
    """Initial learning rate of the means, times the scene extent (m); decays 100x."""
    lr_log_scales: float = 5e-3
    """Learning rate of the log scales."""
    lr_quats: float = 1e-3
    """Learning rate of the quaternions."""
    lr_opacity: float = 5e-2
    """Learning rate of the opacity logits."""
    lr_colors: float = 1e-2
    """Learning rate of the colour logits (colour = sigmoid(logit))."""
    lr_latents: float = 5e-3
    """Learning rate of the latents."""
    lr_feature_gate: float = 5e-2
    """Learning rate of the feature-gate logits (as fast as the opacities': a gate must reach
    the saturated ends, about +-7, within the run)."""
    lr_decoder: float = 1e-3
    """Learning rate of the decoder MLP."""
    init_opacity: float = 0.1
    """Opacity of every initial Gaussian."""
    depth_init_points: int = 20000
    """Points back-projected from the depth maps (if given) and added to the SfM points."""
    depth_init_foreground: float = 0.5
    """Share of the depth points drawn from pixels of the masks stage's object-level masks
    (predicted, class-agnostic), the rest uniformly; 0 = uniform over all depth pixels."""
    densify_from: int = 100
    """First iteration of densification."""
    densify_until: int = 1000
    """Densification stops after this iteration."""
    densify_every: int = 100
    """Iterations between densify/prune rounds."""
    grad_threshold: float = 2e-4
    """Mean view-space (NDC) positional gradient above which a Gaussian is cloned or split."""
    percent_dense: float = 0.01
    """Gaussians larger than this fraction of the scene extent are split, smaller ones cloned."""
    prune_opacity: float = 0.005
    """Gaussians below this opacity are pruned."""
    max_gaussians: int = 30000
    """Densification never grows the field beyond this many Gaussians."""
    ply_sh_rest: Literal[0, 45] = 45
    """Zero f_rest_* properties in the exported PLY: 45 (degree-3 layout, SIBR-compatible) or 0."""

    def __post_init__(self):
        for name in ("iterations", "n_threads", "downscale", "latent_dim", "decoder_hidden",
                     "densify_every", "max_gaussians"):
            if getattr(self, name) < 1:
                raise ValueError(f"splat.{name} = {getattr(self, name)} must be >= 1")
        if not 0.0 <= self.depth_init_foreground <= 1.0:
            raise ValueError(f"splat.depth_init_foreground = {self.depth_init_foreground} "
                             "must be in [0, 1]")
        if not 0.0 <= self.lambda_dssim <= 1.0:
            raise ValueError(f"splat.lambda_dssim = {self.lambda_dssim} must be in [0, 1]")
