"""The splat stage: a feature Gaussian field trained on the capture, SfM cameras and HSE maps.

Heavy code lives in stages/splatting/ (renderer, training, PLY). This module picks the
registered views, hands images, cameras, SfM points, depth and the masks stage's feature maps
to ``train_gaussians``, and packs Gaussians, decoder weights, the training curve, the held-out
metrics, a standard 3DGS PLY and a picture of the held-out views.
"""
from __future__ import annotations

import io

import numpy as np

from pipeline.api import Artifact, Output, StageInputError, stage
from stages.splatting.params import SplatParams

FEATURE_MAPS = {"object": "object_features", "part": "part_features", "dense": "dense_features"}


def _registered_views(sfm: Artifact, n_views: int) -> np.ndarray:
    registered = np.asarray(sfm.arrays["registered"], bool) if "registered" in sfm.arrays \
        else np.ones(n_views, bool)
    if registered.shape[0] != n_views:
        raise StageInputError(f"splat: sfm has {registered.shape[0]} views, capture {n_views}; "
                              "rerun sfm on this capture")
    if registered.sum() < 2:
        raise StageInputError(f"splat: only {int(registered.sum())} of {n_views} views are "
                              "registered; fix the capture or sfm settings (need >= 2)")
    return np.flatnonzero(registered)


def _pca_colors(features: np.ndarray) -> np.ndarray:
    """[P, D] features -> [P, 3] uint8 via their first three principal components."""
    x = features - features.mean(0)
    _, _, vt = np.linalg.svd(x[:: max(1, x.shape[0] // 4000)], full_matrices=False)
    y = x @ vt[:3].T
    lo, hi = np.percentile(y, 2, axis=0), np.percentile(y, 98, axis=0)
    return (np.clip((y - lo) / np.maximum(hi - lo, 1e-9), 0, 1) * 255).astype(np.uint8)


def heldout_picture(gt: np.ndarray, render: np.ndarray, latent: np.ndarray,
                    decoder: dict[str, np.ndarray], head: str = "part") -> bytes:
    """PNG bytes: one row per held-out view with ground truth | render | decoded ``head``
    feature map (PCA to RGB, shared basis). gt, render uint8 [Vh, H, W, 3]; latent [Vh, H, W, d]."""
    from PIL import Image

    from stages.splatting.train import decode_features

    vh, h, w = gt.shape[:3]
    decoded = decode_features(latent.reshape(-1, latent.shape[-1]), decoder)
    head = head if head in decoded else sorted(decoded)[0] if decoded else None
    third = (_pca_colors(decoded[head]).reshape(vh, h, w, 3) if head
             else np.zeros_like(gt))
    rows = [np.concatenate([gt[i], render[i], third[i]], axis=1) for i in range(vh)]
    buf = io.BytesIO()
    Image.fromarray(np.concatenate(rows, axis=0)).save(buf, format="PNG")
    return buf.getvalue()


@stage(inputs=("capture", "sfm", "masks"), params=SplatParams, outputs=("arrays", "record", "files"))
def splat(capture: Artifact, sfm: Artifact, masks: Artifact, params: SplatParams) -> Output:
    """Train the feature Gaussian field of a scene (see CONTRACTS.md, splat)."""
    # torch and numba load only when the stage really runs: a cached run stays fast
    from stages.splatting.ply import write_ply
    from stages.splatting.train import train_gaussians

    rgb = np.asarray(capture.arrays["rgb"])
    views = _registered_views(sfm, rgb.shape[0])
    depth = None
    if capture.record.get("has_depth", "depth" in capture.arrays) and "depth" in capture.arrays:
        depth = np.asarray(capture.arrays["depth"])[views]
    points = np.asarray(sfm.arrays["points"], np.float64)
    if points.shape[0] < 2 and depth is None:
        raise StageInputError(f"splat: sfm gave {points.shape[0]} points and the capture has no "
                              "depth; nothing to initialise the Gaussians from")
    foreground = None
    if depth is not None and "object_masks" in masks.arrays:
        foreground = np.asarray(masks.arrays["object_masks"])[views] > 0
    feature_maps = {name: np.asarray(masks.arrays[key])[views]
                    for name, key in FEATURE_MAPS.items() if key in masks.arrays}
    try:
        out = train_gaussians(rgb[views], np.asarray(sfm.arrays["cam_from_world"])[views],
                              np.asarray(sfm.arrays["K"])[views], points,
                              np.asarray(sfm.arrays["colors"], np.uint8), feature_maps or None,
                              params, depth=depth, foreground=foreground)
    except ValueError as err:
        raise StageInputError(f"splat: {err}") from err
    arrays = {k: out[k] for k in ("means", "log_scales", "quats", "opacity_logits", "colors", "latents")}
    arrays.update({f"decoder/{k}": v for k, v in out["decoder"].items()})
    arrays["curve"] = out["curve"].astype(np.float32)
    arrays["heldout_views"] = views[out["heldout_views"]]
    arrays["heldout_rgb"] = out["heldout_rgb"]
    files = {"splat.ply": write_ply(out["means"], out["log_scales"], out["quats"],
                                    out["opacity_logits"], out["colors"], out["latents"],
                                    n_rest=params.ply_sh_rest)}
    shown = slice(0, 3)
    if len(out["heldout_views"]):
        scale = params.downscale
        gt = rgb[views[out["heldout_views"]][shown]]
        if scale > 1:
            gt = gt[:, ::scale, ::scale][:, :out["heldout_rgb"].shape[1], :out["heldout_rgb"].shape[2]]
        files["heldout.png"] = heldout_picture(gt, out["heldout_rgb"][shown],
                                               out["heldout_latent"][shown], out["decoder"])
    record = {
        "psnr_heldout": out["psnr_heldout"], "ssim_heldout": out["ssim_heldout"],
        "psnr_per_view": out["psnr_per_view"], "n_gaussians": out["n_gaussians"],
        "iterations": out["iterations"], "seconds": round(out["seconds"], 2),
        "backend": out["backend"], "curve_columns": out["curve_columns"],
        "train_views": int(len(views) - len(out["heldout_views"])),
        "heldout_views": [int(v) for v in views[out["heldout_views"]]],
        "feature_heads": sorted(feature_maps), "latent_dim": params.latent_dim,
    }
    return Output(arrays=arrays, record=record, files=files)
