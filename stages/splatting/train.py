"""Fit a feature Gaussian field to posed RGB views (and distil 2D feature maps into its latent).

Each Gaussian carries a colour and a latent f_i (dim d); one render composites both. The loss
is the 3DGS colour loss (1 - l) L1 + l D-SSIM plus ``weight_features`` times the latent
distillation loss L_obj + L_part + lambda L_dense: the rendered latent map, area-pooled to the
feature maps' resolution, goes through a shallow decoder MLP (d -> hidden -> one linear head
per feature map) and each head is scored by 1 - cosine on pixels where its target is non-zero
(the masks stage zeroes the background). With ``feature_gate`` each Gaussian also carries a
gate sigmoid(g_i), composited as one more channel, that scales the decoded object and part
features, so that background pixels can decode to features that are really zero. Every
``heldout_every``-th view is held out for PSNR/SSIM. Densification and pruning follow 3DGS
(view-space gradient statistics).
"""
from __future__ import annotations

import math
import sys
import time

import numba
import numpy as np
import torch
import torch.nn.functional as F
from scipy.spatial import cKDTree
from tqdm import tqdm

from .losses import l1_loss
from .metrics import psnr, ssim, ssim_target_moments
from .params import SplatParams
from .rasterize import rasterize, resolve_backend

CURVE_COLUMNS = ("iteration", "loss", "l1", "psnr", "feature_loss", "n_gaussians", "seconds")
GAUSSIAN_KEYS = ("means", "log_scales", "quats", "opacity_logits", "color_logits", "latents")
GATE_KEY = "gate_logits"
GATED_HEADS = ("object", "part")
"""Heads scaled by the feature gate: the language heads, whose teacher maps are zero outside
every mask (the dense head covers every pixel)."""


def _scene_extent(cam_from_world: np.ndarray) -> float:
    centres = np.stack([-c[:3, :3].T @ c[:3, 3] for c in cam_from_world])
    return float(1.1 * np.max(np.linalg.norm(centres - centres.mean(0), axis=1)) + 1e-6)


def _backproject_depth(rgb, depth, cam_from_world, K, views, n_points, rng,
                       foreground=None, foreground_share=0.0):
    """Sample up to n_points coloured world points [P, 3], [P, 3] uint8 from depth maps.

    foreground: bool [V, H, W] (pixels of predicted objects) or None; foreground_share of each
    view's points is drawn from those pixels, the rest from all pixels with depth. Objects
    cover a few percent of a tabletop view, so uniform sampling leaves thin parts (a drill's
    handle and trigger) with a handful of Gaussians that densification rarely grows.
    """
    pts, cols = [], []
    per_view = max(1, n_points // max(1, len(views)))
    for v in views:
        valid = depth[v] > 0
        ys, xs = np.nonzero(valid)
        if len(ys) == 0:
            continue
        pick = rng.choice(len(ys), size=min(per_view, len(ys)), replace=False)
        if foreground is not None and foreground_share > 0:
            fy, fx = np.nonzero(valid & foreground[v])
            n_fg = min(int(round(per_view * foreground_share)), len(fy))
            if n_fg:
                fg_pick = rng.choice(len(fy), size=n_fg, replace=False)
                ys = np.concatenate([fy[fg_pick], ys[pick[:per_view - n_fg]]])
                xs = np.concatenate([fx[fg_pick], xs[pick[:per_view - n_fg]]])
                pick = slice(None)
        ys, xs = ys[pick], xs[pick]
        z = depth[v][ys, xs].astype(np.float64)
        uv1 = np.stack([xs + 0.5, ys + 0.5, np.ones_like(z)], axis=1)
        p_cam = (np.linalg.inv(K[v]) @ uv1.T).T * z[:, None]
        world_from_cam = np.linalg.inv(cam_from_world[v])
        pts.append(p_cam @ world_from_cam[:3, :3].T + world_from_cam[:3, 3])
        cols.append(rgb[v][ys, xs])
    if not pts:
        return np.zeros((0, 3)), np.zeros((0, 3), np.uint8)
    return np.concatenate(pts), np.concatenate(cols)


def _init_gaussians(points: np.ndarray, colors: np.ndarray, params: SplatParams,
                    gen: torch.Generator) -> dict[str, torch.Tensor]:
    n = points.shape[0]
    tree = cKDTree(points)
    k = min(4, n)
    dist, _ = tree.query(points, k=k)
    mean_dist = dist[:, 1:].mean(1) if k > 1 else np.full(n, 0.01)
    scale = np.clip(mean_dist, 1e-4, None)
    col = np.clip(colors.astype(np.float64) / 255.0, 0.02, 0.98)
    p = params
    gate = {GATE_KEY: torch.zeros(n)} if p.feature_gate else {}
    return {
        **gate,
        "means": torch.tensor(points, dtype=torch.float32),
        "log_scales": torch.tensor(np.log(scale), dtype=torch.float32)[:, None].repeat(1, 3),
        "quats": torch.tensor([[1.0, 0.0, 0.0, 0.0]]).repeat(n, 1),
        "opacity_logits": torch.full((n,), math.log(p.init_opacity / (1 - p.init_opacity))),
        "color_logits": torch.tensor(np.log(col / (1 - col)), dtype=torch.float32),
        "latents": 0.1 * torch.randn((n, p.latent_dim), generator=gen),
    }


class _Decoder(torch.nn.Module):
    """latent [P, d] -> ReLU hidden -> one linear head per feature map name."""

    def __init__(self, latent_dim: int, hidden: int, heads: dict[str, int]):
        super().__init__()
        self.hidden = torch.nn.Linear(latent_dim, hidden)
        self.heads = torch.nn.ModuleDict({k: torch.nn.Linear(hidden, d) for k, d in heads.items()})

    def forward(self, latent: torch.Tensor) -> dict[str, torch.Tensor]:
        h = torch.relu(self.hidden(latent))
        return {k: head(h) for k, head in self.heads.items()}

    def weights(self) -> dict[str, np.ndarray]:
        return {k: v.detach().cpu().numpy().astype(np.float32) for k, v in self.state_dict().items()}


def split_gate(latents, latent_dim: int):
    """(latents [N, d], gate [N] or None) from exported latents [N, d] or [N, d + 1]: a
    field trained with ``feature_gate`` exports its gates sigmoid(g_i) as the last latent
    column, so that a render of the latents composites them like the rest."""
    if latents.shape[-1] == latent_dim + 1:
        return latents[..., :latent_dim], latents[..., latent_dim]
    if latents.shape[-1] != latent_dim:
        raise ValueError(f"latents have {latents.shape[-1]} columns; the decoder takes "
                         f"{latent_dim} (or {latent_dim + 1} with a feature gate)")
    return latents, None


def decode_features(latents: np.ndarray, decoder_weights: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Decode latents [N, d] (or [N, d + 1] with the feature gate last) with trained decoder
    weights into {head name: [N, D]} (float32); the gate scales the GATED_HEADS.

    decoder_weights: as returned by ``train_gaussians`` (keys ``hidden.weight``,
    ``hidden.bias``, ``heads.<name>.weight``, ``heads.<name>.bias``). Outputs are not
    normalised; compare them by cosine (the gate leaves directions alone).
    """
    lat, gate = split_gate(np.asarray(latents, np.float32),
                           decoder_weights["hidden.weight"].shape[1])
    h = np.maximum(lat @ decoder_weights["hidden.weight"].T + decoder_weights["hidden.bias"], 0)
    names = sorted({k.split(".")[1] for k in decoder_weights if k.startswith("heads.")})
    out = {n: h @ decoder_weights[f"heads.{n}.weight"].T + decoder_weights[f"heads.{n}.bias"]
           for n in names}
    if gate is not None:
        for n in set(GATED_HEADS) & set(out):
            out[n] = out[n] * gate[:, None]
    return out


def _head_weight(name: str, p: SplatParams) -> float:
    return {"object": p.weight_object, "part": p.weight_part, "dense": p.lambda_dense}.get(name, 1.0)


def _replace_rows(opt: torch.optim.Optimizer, gauss: dict[str, torch.Tensor], keep: torch.Tensor,
                  extra: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """New leaf tensors cat(p[keep], extra) for every Gaussian parameter, carrying Adam moments
    (zero for the new rows)."""
    new = {}
    for group in opt.param_groups:
        name = group["name"]
        if name not in gauss:
            continue
        old = group["params"][0]
        tensor = torch.cat([old.detach()[keep], extra[name]]).requires_grad_(True)
        state = opt.state.pop(old, None)
        if state:
            for key in ("exp_avg", "exp_avg_sq"):
                state[key] = torch.cat([state[key][keep], torch.zeros_like(extra[name])])
            opt.state[tensor] = state
        group["params"][0] = tensor
        new[name] = tensor
    return new


def _densify_and_prune(opt, gauss, grad_mean, extent, p: SplatParams, gen):
    with torch.no_grad():
        n = gauss["means"].shape[0]
        scales = torch.exp(gauss["log_scales"])
        big = scales.max(1).values > p.percent_dense * extent
        chosen = grad_mean >= p.grad_threshold
        room = max(0, p.max_gaussians - n)
        if int(chosen.sum()) > room:  # keep the strongest gradients within the budget
            idx = torch.argsort(grad_mean, descending=True, stable=True)[:room]
            chosen = torch.zeros_like(chosen)
            chosen[idx] = True
        clone, split = chosen & ~big, chosen & big
        extra = {k: v.detach()[clone] for k, v in gauss.items()}
        if split.any():
            from .projection import quat_to_rotmat
            s = scales[split].repeat(2, 1)
            offs = torch.randn(s.shape, generator=gen).to(s.device) * s
            rot = quat_to_rotmat(gauss["quats"].detach()[split]).repeat(2, 1, 1)
            pieces = {k: v.detach()[split].repeat(2, *([1] * (v.ndim - 1))) for k, v in gauss.items()}
            pieces["means"] = pieces["means"] + (rot @ offs[:, :, None])[:, :, 0]
            pieces["log_scales"] = pieces["log_scales"] - math.log(1.6)
            extra = {k: torch.cat([extra[k], pieces[k]]) for k in extra}
        opac = torch.sigmoid(gauss["opacity_logits"].detach())
        keep = ~split & (opac >= p.prune_opacity) & (scales.max(1).values <= 0.1 * extent)
        return _replace_rows(opt, gauss, keep, extra)


def train_gaussians(rgb: np.ndarray, cam_from_world: np.ndarray, K: np.ndarray,
                    init_points: np.ndarray, init_colors: np.ndarray,
                    feature_maps: dict[str, np.ndarray] | None, params: SplatParams,
                    depth: np.ndarray | None = None,
                    foreground: np.ndarray | None = None) -> dict:
    """Train a feature Gaussian field.

    rgb uint8 [V, H, W, 3]; cam_from_world [V, 4, 4] (OpenCV, world = table frame, m); K
    [V, 3, 3] pixels; init_points [P, 3] m and init_colors uint8 [P, 3] (SfM); feature_maps
    {name: [V, h, w, D]} (any float dtype; zero vectors = no target) or None; depth [V, H, W] m
    (0 = none) or None; foreground bool [V, H, W] (predicted object pixels, weighting the
    depth initialisation by params.depth_init_foreground) or None. Returns a dict:
    ``means`` [N, 3], ``log_scales`` [N, 3], ``quats`` [N, 4] wxyz (unit),
    ``opacity_logits`` [N], ``colors`` [N, 3] 0..1, ``latents`` [N, d] (float32 numpy;
    [N, d + 1] with the feature gate sigmoid(g_i) last, see split_gate), ``decoder`` {weight
    name: array}, ``curve`` [iterations, 7] (columns CURVE_COLUMNS), ``heldout_views`` [Vh],
    ``heldout_rgb`` uint8 [Vh, H, W, 3] renders, ``heldout_latent`` float32 [Vh, H, W, d (+ 1)],
    ``psnr_heldout``, ``ssim_heldout`` (NaN without held-out views), ``psnr_per_view``,
    ``n_gaussians``, ``iterations``, ``seconds``.
    """
    p = params
    t_start = time.perf_counter()
    n_views = rgb.shape[0]
    if cam_from_world.shape[0] != n_views or K.shape[0] != n_views:
        raise ValueError(f"train_gaussians: {n_views} images but {cam_from_world.shape[0]} poses "
                         f"and {K.shape[0]} intrinsics")
    if p.downscale > 1:
        f = p.downscale
        v_, h_, w_ = rgb.shape[0], rgb.shape[1] // f * f, rgb.shape[2] // f * f
        rgb = rgb[:, :h_, :w_].reshape(v_, h_ // f, f, w_ // f, f, 3).mean((2, 4)).round().astype(np.uint8)
        K = K.copy()
        K[:, :2] /= f
        depth = None if depth is None else depth[:, ::f, ::f][:, :h_ // f, :w_ // f]
        foreground = (None if foreground is None
                      else foreground[:, ::f, ::f][:, :h_ // f, :w_ // f])
    height, width = rgb.shape[1:3]
    heldout = [v for v in range(n_views) if p.heldout_every > 0 and v % p.heldout_every == 0
               and n_views > 1]
    train_views = [v for v in range(n_views) if v not in heldout]
    gen = torch.Generator().manual_seed(p.seed)
    rng = np.random.default_rng(p.seed)
    torch.manual_seed(p.seed)
    old_threads = (torch.get_num_threads(), numba.get_num_threads())
    torch.set_num_threads(max(1, p.n_threads))
    numba.set_num_threads(max(1, min(p.n_threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        points, colors = np.asarray(init_points, np.float64), np.asarray(init_colors, np.uint8)
        if depth is not None and p.depth_init_points > 0:
            dp, dc = _backproject_depth(rgb, depth, cam_from_world, K, train_views,
                                        p.depth_init_points, rng, foreground,
                                        p.depth_init_foreground)
            points, colors = np.concatenate([points, dp]), np.concatenate([colors, dc])
        if points.shape[0] < 2:
            raise ValueError("train_gaussians: need at least 2 initial points (SfM or depth)")
        # gsplat renders on CUDA: the whole optimisation then lives there.
        device = torch.device("cuda" if resolve_backend(p.backend) == "gsplat" else "cpu")
        gauss = {k: v.to(device).requires_grad_(True)
                 for k, v in _init_gaussians(points, colors, p, gen).items()}
        heads = {k: int(v.shape[-1]) for k, v in sorted((feature_maps or {}).items())}
        decoder = _Decoder(p.latent_dim, p.decoder_hidden, heads).to(device)
        extent = _scene_extent(cam_from_world)
        lrs = {"means": p.lr_means * extent, "log_scales": p.lr_log_scales, "quats": p.lr_quats,
               "opacity_logits": p.lr_opacity, "color_logits": p.lr_colors, "latents": p.lr_latents,
               GATE_KEY: p.lr_feature_gate}
        groups = [{"params": [gauss[k]], "lr": lrs[k], "name": k}
                  for k in GAUSSIAN_KEYS + (GATE_KEY,) if k in gauss]
        groups.append({"params": list(decoder.parameters()), "lr": p.lr_decoder, "name": "decoder"})
        opt = torch.optim.Adam(groups, eps=1e-15)
        result = _optimise(rgb, cam_from_world, K, feature_maps, p, gauss, decoder, opt, extent,
                           train_views, width, height, gen, rng)
        gauss, curve = result
        out = _export(gauss, decoder)
        out.update(_evaluate(rgb, cam_from_world, K, heldout, gauss, p, width, height))
        out.update(curve=curve, n_gaussians=int(gauss["means"].shape[0]), iterations=p.iterations,
                   seconds=time.perf_counter() - t_start, curve_columns=list(CURVE_COLUMNS))
        return out
    finally:
        torch.set_num_threads(old_threads[0])
        numba.set_num_threads(old_threads[1])


def _render(gauss, cfw, K, width, height, p: SplatParams, meta=False):
    channels = [torch.sigmoid(gauss["color_logits"]), gauss["latents"]]
    if GATE_KEY in gauss:
        channels.append(torch.sigmoid(gauss[GATE_KEY])[:, None])
    feats = torch.cat(channels, dim=1)
    return rasterize(gauss["means"], gauss["quats"], torch.exp(gauss["log_scales"]),
                     torch.sigmoid(gauss["opacity_logits"]), feats, cfw, K, width, height,
                     backend=p.backend, return_meta=meta)


def _optimise(rgb, cam_from_world, K, feature_maps, p, gauss, decoder, opt, extent, train_views,
              width, height, gen, rng):
    targets = _FeatureTargets({k: torch.from_numpy(np.asarray(v))
                               for k, v in (feature_maps or {}).items()})
    view_targets: dict[int, tuple] = {}
    device = gauss["means"].device
    cfw_t = torch.tensor(cam_from_world, dtype=torch.float32, device=device)
    K_t = torch.tensor(K, dtype=torch.float32, device=device)
    n = gauss["means"].shape[0]
    grad_sum, grad_count = torch.zeros(n, device=device), torch.zeros(n, device=device)
    ndc_from_px = torch.tensor([width / 2.0, height / 2.0], device=device)
    curve = np.zeros((p.iterations, len(CURVE_COLUMNS)))
    order: list[int] = []
    t0 = time.perf_counter()
    lr0 = p.lr_means * extent
    bar = tqdm(range(p.iterations), file=sys.stderr, disable=None, desc="splat", leave=False)
    for it in bar:
        if not order:
            order = list(rng.permutation(train_views))
        v = int(order.pop())
        for group in opt.param_groups:  # 3DGS: exponential decay of the means' step, 100x overall
            if group["name"] == "means":
                group["lr"] = lr0 * 0.01 ** (it / max(1, p.iterations - 1))
        image, depth, alpha, meta = _render(gauss, cfw_t[v], K_t[v], width, height, p, meta=True)
        means2d = meta["means2d"]
        if means2d is not None and means2d.requires_grad:
            means2d.retain_grad()
        if v not in view_targets:                  # constant per view: computed once
            gt = torch.from_numpy(rgb[v]).to(device).float() / 255.0
            view_targets[v] = (gt, ssim_target_moments(gt))
        gt, gt_moments = view_targets[v]
        pred = image[..., :3] + (1.0 - alpha)[..., None] * p.background
        l1 = l1_loss(pred, gt)
        d_ssim = 1 - ssim(pred, gt, target_moments=gt_moments)
        loss = (1 - p.lambda_dssim) * l1 + p.lambda_dssim * d_ssim
        feat_loss = torch.zeros((), device=device)
        if targets.maps:
            feat_loss = _feature_loss(image[..., 3:], alpha, targets, v, decoder, p)
            if p.weight_point > 0 and means2d is not None:
                feat_loss = feat_loss + p.weight_point * _point_loss(
                    gauss, means2d, meta["visible"], depth, alpha, cfw_t[v], targets, v,
                    decoder, p, gen)
            loss = loss + p.weight_features * feat_loss
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if means2d is not None and means2d.grad is not None:
            with torch.no_grad():
                g = means2d.grad.reshape(-1, 2) * ndc_from_px
                # an unseen Gaussian's screen gradient is zero: no masked writes needed
                grad_sum += g.norm(dim=1)
                grad_count += meta["visible"].reshape(-1).to(device)
        with torch.no_grad():
            gauss["quats"].data = F.normalize(gauss["quats"].data, dim=1)
        score = psnr(pred.detach(), gt)
        curve[it] = (it, loss.item(), l1.item(), score, feat_loss.item(), gauss["means"].shape[0],
                     time.perf_counter() - t0)
        if it % 10 == 0:
            bar.set_postfix(loss=f"{loss.item():.4f}", psnr=f"{score:.2f}", n=gauss["means"].shape[0])
        step = it + 1
        if p.densify_from <= step <= p.densify_until and step % p.densify_every == 0:
            gauss = _densify_and_prune(opt, gauss, grad_sum / grad_count.clamp(min=1), extent, p, gen)
            n = gauss["means"].shape[0]
            grad_sum, grad_count = torch.zeros(n, device=device), torch.zeros(n, device=device)
    bar.close()
    return gauss, curve


class _FeatureTargets:
    """The teacher's feature maps {head: [V, h, w, D]} with, per (head, view), the rows the
    loss needs (computed on first use): the mask of pixels with a target [h*w] bool, their
    targets [M, D] float32 and norms [M]. Views repeat every epoch; the maps do not change."""

    def __init__(self, maps: dict[str, torch.Tensor]):
        self.maps = maps
        self._rows: dict[tuple[str, int], tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = {}

    def shape(self, name: str) -> tuple[int, int]:
        return tuple(self.maps[name].shape[1:3])

    def rows(self, name: str, v: int, device) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        if (name, v) not in self._rows:
            target = self.maps[name][v].to(device).float()
            target = target.reshape(-1, target.shape[-1])
            norm = target.norm(dim=1)
            mask = norm > 0
            self._rows[(name, v)] = (mask, target[mask].contiguous(), norm[mask])
        return self._rows[(name, v)]


def _pool_to(image: torch.Tensor, h: int, w: int) -> torch.Tensor:
    """Area mean of image [H, W, C] down to [h * w, C] (rows in row-major pixel order): the
    adaptive average pool, as a reshape-mean when h and w divide the image (no transposes)."""
    height, width, c = image.shape
    if height % h == 0 and width % w == 0:
        return image.reshape(h, height // h, w, width // w, c).mean(dim=(1, 3)).reshape(h * w, c)
    pooled = F.adaptive_avg_pool2d(image.permute(2, 0, 1)[None], (h, w))[0]
    return pooled.permute(1, 2, 0).reshape(h * w, c)


def _feature_loss(latent_img, alpha, targets: _FeatureTargets, v, decoder,
                  p: SplatParams) -> torch.Tensor:
    """Sum over heads of weight x [(1 - cosine) on pixels whose target is non-zero, plus
    weight_background x (mean squared norm, or norm with ``background_penalty="norm"``, of
    the prediction where the target is zero + mean squared norm error where it is not)].

    The second term is the background constraint in 3D: the teacher maps are zero outside
    every mask of a level, and without it the decoder is free to give the table and the
    gaps between parts any feature (their relevance then rivals the parts'); the targets
    are unit vectors, so the decoded norm learns "this pixel belongs to a region" (the norm
    is matched on covered pixels too). Heads whose targets cover every pixel (dense) get the
    cosine term only.

    With the feature gate (one channel after the d latents) the GATED_HEADS' prediction is
    gate x pred: the norm terms see the gated norm, the cosine does not change, and
    weight_gate x the binary cross-entropy of the pooled gate against the cells any gated
    head covers is added once per view. The loss takes the gate of a cell as its composited
    gate over its alpha (the alpha-weighted mean of the g_i seen there): the composited gate
    itself would also be raised by making a cell more opaque, and the gate loss would then
    push on the geometry (held-out PSNR 28.3 -> 22.9 dB on the test scene of
    tests/splatting/test_train.py). Where the field is opaque, as on a tabletop, both agree.

    Each head is linear on the shared hidden layer h [P, H] (pred = h W^T + b, W [D, H]),
    so pred . t = h . (t W) + t . b and |pred|^2 = h^T (W^T W) h + 2 h . (W^T b) + b . b:
    the loss never forms pred [P, D] (D = 384 >> H = 64), the same values at a fraction of
    the cost (docs/results/splat.md, session 4).
    """
    total = torch.zeros((), device=latent_img.device)
    d = decoder.hidden.in_features
    pooled_cache: dict[tuple[int, int], tuple[torch.Tensor, torch.Tensor | None]] = {}
    coverage: dict[tuple[int, int], torch.Tensor] = {}
    for name in targets.maps:
        mask, target, target_norm = targets.rows(name, v, latent_img.device)
        if not len(target):
            continue
        h, w = targets.shape(name)
        if (h, w) not in pooled_cache:
            latent, gate_all = split_gate(_pool_to(latent_img, h, w), d)
            if gate_all is not None:
                cell_alpha = _pool_to(alpha[..., None], h, w)[:, 0]
                gate_all = (gate_all / (cell_alpha + 1e-3)).clamp(max=1.0)
            pooled_cache[(h, w)] = (torch.relu(decoder.hidden(latent)), gate_all)
        hidden, gate_all = pooled_cache[(h, w)]
        gated = gate_all is not None and name in GATED_HEADS
        if gated:
            coverage[(h, w)] = coverage[(h, w)] | mask if (h, w) in coverage else mask
        head = decoder.heads[name]
        weight, bias = head.weight, head.bias
        gram, weight_bias = weight.T @ weight, weight.T @ bias

        def squared_norm(rows: torch.Tensor) -> torch.Tensor:
            return (((rows @ gram) * rows).sum(1) + 2.0 * rows @ weight_bias
                     + bias @ bias).clamp(min=0.0)

        covered = hidden[mask]
        dot = (covered * (target @ weight)).sum(1) + target @ bias
        pred_norm = squared_norm(covered).clamp(min=1e-16).sqrt()
        cos = dot / (pred_norm * target_norm).clamp(min=1e-8)
        loss = (1 - cos).mean()
        if gated:
            pred_norm = pred_norm * gate_all[mask]
        if p.weight_background > 0 and not bool(mask.all()):
            background = squared_norm(hidden[~mask])
            if gated:
                background = background * gate_all[~mask].square()
            if p.background_penalty == "norm":  # a constant pull all the way to zero
                background = background.clamp(min=1e-12).sqrt()
            background = background.mean()
            loss = loss + p.weight_background * (background
                                                 + (pred_norm - target_norm).square().mean())
        total = total + _head_weight(name, p) * loss
    if p.weight_gate > 0:
        for (h, w), covered_cells in coverage.items():
            gate = pooled_cache[(h, w)][1].clamp(1e-6, 1 - 1e-6)
            total = total + p.weight_gate * F.binary_cross_entropy(gate, covered_cells.float())
    return total


def _visible_surface(means, means2d, visible, depth, alpha, cam_from_world,
                     tolerance_m: float) -> torch.Tensor:
    """Indices of the Gaussians whose centre projects into the image onto a pixel that is
    mostly covered (alpha > 0.5) and whose camera depth is within tolerance_m of the rendered
    expected depth there: the Gaussians a view sees, not those behind its surface."""
    height, width = alpha.shape
    with torch.no_grad():
        xy = means2d.detach().reshape(-1, 2)
        inside = visible.to(xy.device) & (xy[:, 0] >= 0) & (xy[:, 0] < width) \
            & (xy[:, 1] >= 0) & (xy[:, 1] < height)
        index = torch.nonzero(inside).reshape(-1)
        px = xy[index].long()
        a = alpha[px[:, 1], px[:, 0]]
        expected = depth[px[:, 1], px[:, 0]] / a.clamp(min=1e-6)
        z = means[index].detach() @ cam_from_world[2, :3] + cam_from_world[2, 3]
        on_surface = (a > 0.5) & ((z - expected).abs() < tolerance_m)
        return index[on_surface]


def _point_loss(gauss, means2d, visible, depth, alpha, cam_from_world, targets: _FeatureTargets,
                v: int, decoder, p: SplatParams, gen: torch.Generator) -> torch.Tensor:
    """Point distillation: sum over heads of weight x mean (1 - cosine) between a sampled
    visible-surface Gaussian's own decoded feature and the teacher's at its centre's cell
    (cells without a target are skipped; the gate, a positive scale, leaves cosines alone)."""
    total = torch.zeros((), device=alpha.device)
    index = _visible_surface(gauss["means"], means2d, visible, depth, alpha, cam_from_world,
                             p.point_depth_tol_m)
    if len(index) > p.point_samples:
        pick = torch.randperm(len(index), generator=gen)[:p.point_samples]
        index = index[pick.to(index.device)]
    if not len(index):
        return total
    height, width = alpha.shape
    xy = means2d.detach().reshape(-1, 2)[index]
    hidden = torch.relu(decoder.hidden(gauss["latents"][index]))
    for name, maps in targets.maps.items():
        if p.point_heads == "object" and name != "object":
            continue
        h, w = targets.shape(name)
        cy = (xy[:, 1] * (h / height)).long().clamp(0, h - 1)
        cx = (xy[:, 0] * (w / width)).long().clamp(0, w - 1)
        target = maps[v][cy.cpu(), cx.cpu()].to(alpha.device).float()
        norm = target.norm(dim=1)
        covered = norm > 0
        if not bool(covered.any()):
            continue
        pred = decoder.heads[name](hidden[covered])
        cos = (pred * target[covered]).sum(1) / (pred.norm(dim=1) * norm[covered]).clamp(min=1e-8)
        total = total + _head_weight(name, p) * (1 - cos).mean()
    return total


def _export(gauss, decoder) -> dict:
    with torch.no_grad():
        return {
            "means": gauss["means"].cpu().numpy().astype(np.float32),
            "log_scales": gauss["log_scales"].cpu().numpy().astype(np.float32),
            "quats": F.normalize(gauss["quats"], dim=1).cpu().numpy().astype(np.float32),
            "opacity_logits": gauss["opacity_logits"].cpu().numpy().astype(np.float32),
            "colors": torch.sigmoid(gauss["color_logits"]).cpu().numpy().astype(np.float32),
            "latents": torch.cat(
                [gauss["latents"]] + ([torch.sigmoid(gauss[GATE_KEY])[:, None]]
                                      if GATE_KEY in gauss else []), dim=1
            ).cpu().numpy().astype(np.float32),
            "decoder": decoder.weights(),
        }


def _evaluate(rgb, cam_from_world, K, heldout, gauss, p, width, height) -> dict:
    renders, latents, scores, ssims = [], [], [], []
    device = gauss["means"].device
    with torch.no_grad():
        for v in heldout:
            image, _d, alpha = _render(
                gauss, torch.tensor(cam_from_world[v], dtype=torch.float32, device=device),
                torch.tensor(K[v], dtype=torch.float32, device=device), width, height, p)
            pred = (image[..., :3] + (1.0 - alpha)[..., None] * p.background).clamp(0, 1).cpu()
            gt = torch.from_numpy(rgb[v]).float() / 255.0
            scores.append(psnr(pred, gt))
            ssims.append(float(ssim(pred, gt)))
            renders.append((pred.numpy() * 255).round().astype(np.uint8))
            latents.append(image[..., 3:].cpu().numpy().astype(np.float32))
    d = gauss["latents"].shape[1] + (GATE_KEY in gauss)
    return {"heldout_views": np.array(heldout, np.int64),
            "heldout_rgb": np.stack(renders) if renders else np.zeros((0, height, width, 3), np.uint8),
            "heldout_latent": np.stack(latents) if latents else np.zeros((0, height, width, d), np.float32),
            "psnr_heldout": float(np.mean(scores)) if scores else float("nan"),
            "ssim_heldout": float(np.mean(ssims)) if ssims else float("nan"),
            "psnr_per_view": [float(s) for s in scores],
            "backend": resolve_backend(p.backend)}
