"""The masks stage: class-agnostic object/part masks and language-aligned feature maps (HSE).

Heavy code lives in stages/perception/. Backends: `builtin` (default, offline: segmenter +
EfficientNet-Lite0 + the committed head into MiniLM space), `onnx` (real CLIP / SAM / YOLO /
DINOv2 exported to ONNX, paths in the config), `oracle` (ablation: ground-truth masks).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from tqdm import tqdm

from pipeline.api import Artifact, Output, StageInputError, stage

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class MasksParams:
    """Config section `masks`."""

    backend: Literal["builtin", "onnx", "oracle"] = "builtin"
    """Perception backend; `oracle` (ground-truth masks) is an ablation for synthetic scenes."""
    features: Literal["hse", "baseline"] = "hse"
    """Feature recipe of the builtin backend: `hse` (alpha select, context-padded mask-pooled
    part crops, background zero) or `baseline`, the GraspSplats recipe on the same encoder
    (plain box crops pasted into the box, no select, no padding, no background zeroing): the
    "without HSE" ablation of the LSR table."""
    alpha: float = 0.1
    """Select threshold: a mask covering less than alpha of its object's box is part-level.
    With part_cover on, every sub-segment reaches the part level whatever alpha is; alpha then
    only decides which sub-segments are object-level too (drawn beneath their whole object
    there), so the maps barely depend on it (docs/results/parts.md, "Part cover")."""
    part_cover: bool = True
    """Draw the object-level sub-segments on the part level too, beneath the part-level masks
    (stages/perception/select.py), so large parts (handles, a valve wheel) have part-level
    features over their whole extent. False: the part level holds only masks with r < alpha."""
    gamma: float = 0.4
    """Context padding of part crops: the box grows to (1 + gamma) x its width and height."""
    feature_stride: int = 4
    """Feature maps are H/stride x W/stride (4 -> 80 x 60 at 320 x 240)."""
    head_path: str = "data/perception/head.pt"
    """Builtin head weights (relative to the repository or absolute)."""
    head_key: str = "c5eac2aeab367c0f"
    """Expected training key of the head (data/perception/head.json); empty = accept any."""
    grabcut_iterations: int = 2
    """GrabCut refinement iterations per object mask (0 = off)."""
    onnx_clip_image: str = ""
    """ONNX CLIP image encoder: image [B,3,S,S] (CLIP-normalised) -> embedding [B,D]."""
    onnx_clip_text: str = ""
    """ONNX CLIP text encoder: input_ids int64 [B,L] -> embedding [B,D]."""
    onnx_clip_tokenizer: str = ""
    """Hugging Face tokenizer.json of that text encoder."""
    onnx_sam_encoder: str = ""
    """ONNX SAM / MobileSAM image encoder: image [1,3,1024,1024] -> image_embeddings."""
    onnx_sam_decoder: str = ""
    """ONNX SAM decoder with the official export interface (point_coords, point_labels, ...)."""
    onnx_yolo: str = ""
    """ONNX YOLO detector (ultralytics export): images [1,3,S,S] -> [1,4+C,N]."""
    onnx_dino: str = ""
    """ONNX DINOv2: pixel_values [1,3,H,W] (multiples of 14) -> last_hidden_state [1,1+N,C]."""
    n_threads: int = 2
    """Torch / onnxruntime intra-op threads."""
    seed: int = 0
    """Seed of the RANSAC table-plane fit."""


def _resolve(path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else REPO / p


def load_builtin_encoder(params: MasksParams):
    """The builtin encoder with the committed head; checks head_key when given."""
    from stages.perception.encoder import BuiltinEncoder, load_head

    path = _resolve(params.head_path)
    if not path.exists():
        raise StageInputError(f"masks: head weights {path} not found; train them with "
                              "`python -m stages.perception.training` or set masks.head_path")
    head, blob = load_head(path)
    if params.head_key and blob.get("key") != params.head_key:
        raise StageInputError(f"masks: head {path} has key {blob.get('key')!r}, config expects "
                              f"masks.head_key={params.head_key!r}; retrain or update the key")
    return BuiltinEncoder(head, crop_size=int(blob["recipe"]["crop_size"])), blob.get("key", "")


def text_encoder_of(params: MasksParams) -> dict:
    """The record of the text encoder matching this config's features (query stage reads it)."""
    from stages.perception.text_side import text_encoder_record

    if params.backend == "onnx":
        return text_encoder_record("onnx", _resolve(params.onnx_clip_text) if params.onnx_clip_text
                                   else "", _resolve(params.onnx_clip_tokenizer)
                                   if params.onnx_clip_tokenizer else "")
    return text_encoder_record(params.backend)


def encode_query(texts: list[str], params: MasksParams | None = None) -> np.ndarray:
    """Text side of the active backend: texts -> float32 [n, D] unit rows (D = 384 builtin)."""
    from stages.perception.text_side import open_text_encoder

    params = params or MasksParams()
    try:
        return open_text_encoder(text_encoder_of(params), params.n_threads)(texts)
    except ValueError as exc:
        raise StageInputError(f"masks: {exc}") from None


@stage(inputs=("capture",), params=MasksParams)
def masks(capture: Artifact, params: MasksParams) -> Output:
    """Per-view object/part masks and feature maps (docs/CONTRACTS.md, masks)."""
    import torch

    from stages.perception.features import baseline_view, hse_view
    from stages.perception.segment import SegmentParams, segment_view

    torch.set_num_threads(max(params.n_threads, 1))
    t0 = time.perf_counter()
    rgb = np.asarray(capture.arrays["rgb"])
    V, H, W = rgb.shape[:3]
    if H % params.feature_stride or W % params.feature_stride:
        raise StageInputError(f"masks: image {W}x{H} is not divisible by masks.feature_stride="
                              f"{params.feature_stride}; choose a divisor")
    if params.backend == "oracle":
        if not capture.record.get("synthetic") or "part_id" not in capture.arrays:
            raise StageInputError("masks: backend 'oracle' needs a synthetic capture with "
                                  "object_id/part_id; use masks.backend=builtin")
    elif params.backend == "builtin" and "depth" not in capture.arrays:
        raise StageInputError("masks: the builtin backend needs depth; capture has none")

    key = ""
    if params.backend == "onnx":
        from stages.perception.onnx_backend import OnnxModels

        models = OnnxModels.from_params(params)
    else:
        encoder, key = load_builtin_encoder(params)
    seg = SegmentParams(grabcut_iterations=params.grabcut_iterations)
    views = []
    for v in tqdm(range(V), desc="masks", file=sys.stderr, disable=None):
        if params.backend == "onnx":
            views.append(models.view_features(rgb[v], params.alpha, params.gamma,
                                              params.feature_stride, params.part_cover))
            continue
        if params.backend == "oracle":
            from stages.perception.oracle import oracle_candidates

            cands, oi, pi = oracle_candidates(np.asarray(capture.arrays["object_id"][v]),
                                              np.asarray(capture.arrays["part_id"][v]))
            views.append(hse_view(encoder, rgb[v], cands, params.alpha, params.gamma,
                                  params.feature_stride, levels=(oi, pi)))
            continue
        cands = segment_view(rgb[v], np.asarray(capture.arrays["depth"][v]),
                             np.asarray(capture.arrays["K"][v]), seg, seed=params.seed + v)
        if params.features == "baseline":
            views.append(baseline_view(encoder, rgb[v], cands, params.feature_stride))
            continue
        views.append(hse_view(encoder, rgb[v], cands, params.alpha, params.gamma,
                              params.feature_stride, cover=params.part_cover))
    arrays = {
        "object_features": np.stack([f.object_features for f in views]).astype(np.float16),
        "part_features": np.stack([f.part_features for f in views]).astype(np.float16),
        "dense_features": np.stack([f.dense_features for f in views]).astype(np.float16),
        "object_masks": np.stack([f.object_masks for f in views]).astype(np.int16),
        "part_masks": np.stack([f.part_masks for f in views]).astype(np.int16),
    }
    record = {
        "backend": params.backend, "features": params.features, "alpha": params.alpha,
        "gamma": params.gamma, "part_cover": params.part_cover,
        "feature_stride": params.feature_stride, "head_key": key,
        "feature_dim": int(arrays["part_features"].shape[-1]),
        "text_encoder": text_encoder_of(params),
        "objects_per_view": [f.n_objects for f in views],
        "parts_per_view": [f.n_parts for f in views],
        "seconds": round(time.perf_counter() - t0, 2),
    }
    return Output(arrays=arrays, record=record)
