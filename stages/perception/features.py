"""Per-view feature maps: the HSE recipe and the GraspSplats baseline on the same encoder.

HSE (ours): alpha select; object-level embeddings from the whole image's maps averaged inside
each object mask; part-level embeddings from context-padded crops (gamma) pooled with the
part mask and projected onto the part mask only; zero outside all masks of a level (the
background constraint). With the part cover (select.py) the object-level sub-segments are
drawn on the part level too, beneath the finer part-level masks.
Baseline (GraspSplats recipe): every sub-segment is a part (no select); plain box crops
(no padding, no mask) pasted back into the whole box; pixels outside all boxes/masks keep the
whole-image per-cell embedding (no background zeroing).

The heavy step is computing region descriptors (backbone passes); `assemble_*` then only
applies the head and paints, so sweeps and several heads reuse the descriptors.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

from stages.perception.context import GEOMETRY_DIM, region_geometry
from stages.perception.crops import crop_resize, pad_box
from stages.perception.encoder import BuiltinEncoder, backbone_maps, descriptors
from stages.perception.select import Candidate, label_image, select_levels


@dataclass
class ViewFeatures:
    """Feature maps of one view at the reduced resolution h = H/stride, w = W/stride.

    object_features, part_features: float32 [h,w,D], unit where a mask covers, else 0
    (baseline: never 0). dense_features float32 [h,w,C]. object_masks, part_masks: int16
    [H,W] label images (baseline: part boxes). n_objects, n_parts: counts.
    """

    object_features: np.ndarray
    part_features: np.ndarray
    dense_features: np.ndarray
    object_masks: np.ndarray
    part_masks: np.ndarray
    n_objects: int
    n_parts: int


def cell_labels(labels: np.ndarray, stride: int, min_cover: float = 0.25) -> np.ndarray:
    """Label image int [H,W] -> [H/stride, W/stride]: the label covering most of each cell
    (0 where no label covers min_cover of it). Small masks keep the cells they mostly fill."""
    H, W = labels.shape
    h, w = H // stride, W // stride
    blocks = labels[:h * stride, :w * stride].reshape(h, stride, w, stride)
    best = np.zeros((h, w), labels.dtype)
    best_cover = np.full((h, w), min_cover - 1e-9)
    for k in np.unique(labels):
        if k == 0:
            continue
        cover = (blocks == k).mean(axis=(1, 3))
        better = cover > best_cover
        best[better], best_cover[better] = k, cover[better]
    return best


def paint(cells: np.ndarray, embeddings: np.ndarray, fill: np.ndarray | None = None
          ) -> np.ndarray:
    """cells int [h,w] (0 = none, k = embeddings[k-1]) -> float32 [h,w,D]; fill [h,w,D] or 0."""
    D = embeddings.shape[1] if embeddings.ndim == 2 and embeddings.shape[1] else 384
    out = np.zeros(cells.shape + (D,), np.float32) if fill is None else fill.astype(np.float32).copy()
    for k in range(1, len(embeddings) + 1):
        out[cells == k] = embeddings[k - 1]
    return out


@dataclass
class ImageMaps:
    """Whole-image backbone maps of one view: dense [1,112,H/16,W/16], head [1,1280,H/32,W/32]."""

    dense: torch.Tensor
    head: torch.Tensor

    @classmethod
    def of(cls, rgb: np.ndarray) -> "ImageMaps":
        img = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255.0
        return cls(*backbone_maps(img))

    def dense_map(self, out_hw: tuple[int, int]) -> np.ndarray:
        """float32 [h,w,112] (bilinear): the dense DINO stand-in."""
        return F.interpolate(self.dense, size=out_hw, mode="bilinear", align_corners=False)[0] \
            .permute(1, 2, 0).numpy()


def whole_image_descriptors(maps: ImageMaps, cands: list[Candidate]) -> torch.Tensor:
    """[n,2672]: whole-image maps pooled in each candidate's mask (context: its box)."""
    if not cands:
        return torch.zeros(0, 2672)
    masks = torch.from_numpy(np.stack([c.mask for c in cands]).astype(np.float32))
    boxes = torch.tensor([c.box for c in cands], dtype=torch.float32)
    n = len(cands)
    return descriptors(maps.dense.expand(n, -1, -1, -1), maps.head.expand(n, -1, -1, -1), masks, boxes)


def crop_descriptors(rgb: np.ndarray, cands: list[Candidate], gamma: float, use_mask: bool,
                     crop_size: int) -> torch.Tensor:
    """[n,2672]: crops of each candidate's box padded by gamma, pooled with the mask
    (use_mask) or over the whole crop (a plain box crop)."""
    if not cands:
        return torch.zeros(0, 2672)
    H, W = rgb.shape[:2]
    imgs, masks = [], []
    for c in cands:
        img, msk = crop_resize(rgb, c.mask, pad_box(c.box, gamma, W, H), crop_size)
        imgs.append(img)
        masks.append(msk if use_mask else torch.ones_like(msk))
    dense, head = backbone_maps(torch.stack(imgs))
    return descriptors(dense, head, torch.stack(masks))


def cell_descriptors(maps: ImageMaps, shape: tuple[int, int]) -> torch.Tensor:
    """[gh*gw,2672]: each stride-32 cell of the whole image on its own (baseline fill)."""
    gh, gw = maps.head.shape[-2:]
    H, W = shape
    masks = torch.zeros(gh * gw, H, W)
    ys = np.linspace(0, H, gh + 1).astype(int)
    xs = np.linspace(0, W, gw + 1).astype(int)
    for i in range(gh):
        for j in range(gw):
            masks[i * gw + j, ys[i]:ys[i + 1], xs[j]:xs[j + 1]] = 1.0
    n = gh * gw
    return descriptors(maps.dense.expand(n, -1, -1, -1), maps.head.expand(n, -1, -1, -1), masks)


def object_context(cands: list[Candidate], idx: list[int], whole_desc: torch.Tensor
                   ) -> tuple[torch.Tensor, np.ndarray]:
    """What the head reads about the objects the candidates idx were cut from: their
    whole-image descriptors (rows of whole_desc, every candidate's) [n,2672] and each
    candidate's layout inside its object [n,7] (stages/perception/context.py)."""
    geometry = np.array([region_geometry(cands[i].mask, cands[cands[i].parent].mask) for i in idx],
                        np.float32).reshape(len(idx), GEOMETRY_DIM)
    return whole_desc[[cands[i].parent for i in idx]], geometry


def assemble_hse(encoder: BuiltinEncoder, cands: list[Candidate], obj_idx: list[int],
                 part_idx: list[int], whole_desc: torch.Tensor, part_desc: torch.Tensor,
                 shape: tuple[int, int], stride: int, dense: np.ndarray) -> ViewFeatures:
    """HSE maps from the whole-image descriptors of every candidate [n,2672] (objects, and
    the parts' object context) and the padded-crop descriptors of the part-level ones."""
    obj_labels = label_image(cands, obj_idx, shape, whole_on_top=True)
    part_labels = label_image(cands, part_idx, shape)
    part_emb = encoder.embed(part_desc, *object_context(cands, part_idx, whole_desc))
    obj_emb = encoder.embed(whole_desc[obj_idx], *object_context(cands, obj_idx, whole_desc))
    return ViewFeatures(
        object_features=paint(cell_labels(obj_labels, stride), obj_emb),
        part_features=paint(cell_labels(part_labels, stride), part_emb),
        dense_features=dense, object_masks=obj_labels, part_masks=part_labels,
        n_objects=len(obj_idx), n_parts=len(part_idx))


def assemble_baseline(encoder: BuiltinEncoder, cands: list[Candidate], whole_desc: torch.Tensor,
                      part_desc: torch.Tensor, fill_desc: torch.Tensor, grid_hw: tuple[int, int],
                      shape: tuple[int, int], stride: int, dense: np.ndarray) -> ViewFeatures:
    """Baseline maps: objects = whole-object candidates, parts = all sub-segments (boxes).
    whole_desc: every candidate's whole-image descriptor (as for assemble_hse)."""
    H, W = shape
    hw = (H // stride, W // stride)
    obj_idx = [i for i, c in enumerate(cands) if c.parent == i]
    part_idx = [i for i, c in enumerate(cands) if c.parent != i]
    grid = torch.from_numpy(encoder.embed(fill_desc).reshape(*grid_hw, -1)).permute(2, 0, 1)[None]
    fill = F.interpolate(grid, size=hw, mode="nearest")[0].permute(1, 2, 0).numpy()
    obj_labels = label_image(cands, obj_idx, shape)
    box_labels = np.zeros(shape, np.int16)
    for k in sorted(range(len(part_idx)), key=lambda k: -cands[part_idx[k]].area):
        x0, y0, x1, y1 = cands[part_idx[k]].box  # larger boxes first, smaller pasted on top
        box_labels[y0:y1, x0:x1] = k + 1
    return ViewFeatures(
        object_features=paint(cell_labels(obj_labels, stride),
                              encoder.embed(whole_desc[obj_idx],
                                            *object_context(cands, obj_idx, whole_desc)), fill),
        part_features=paint(cell_labels(box_labels, stride),
                            encoder.embed(part_desc, *object_context(cands, part_idx, whole_desc)),
                            fill),
        dense_features=dense, object_masks=obj_labels, part_masks=box_labels,
        n_objects=len(obj_idx), n_parts=len(part_idx))


def hse_view(encoder: BuiltinEncoder, rgb: np.ndarray, cands: list[Candidate], alpha: float,
             gamma: float, stride: int, levels: tuple[list[int], list[int]] | None = None,
             cover: bool = True) -> ViewFeatures:
    """The HSE feature maps of one view (see the module docstring).

    levels: (object indices, part indices) to use instead of the alpha select (oracle).
    cover: the part cover of select_levels (object-level sub-segments beneath the parts).
    """
    H, W = rgb.shape[:2]
    maps = ImageMaps.of(rgb)
    obj_idx, part_idx = levels if levels is not None else select_levels(cands, alpha, cover)
    part_desc = crop_descriptors(rgb, [cands[i] for i in part_idx], gamma, True, encoder.crop_size)
    return assemble_hse(encoder, cands, obj_idx, part_idx, whole_image_descriptors(maps, cands),
                        part_desc, (H, W), stride,
                        maps.dense_map((H // stride, W // stride)))


def baseline_view(encoder: BuiltinEncoder, rgb: np.ndarray, cands: list[Candidate],
                  stride: int) -> ViewFeatures:
    """The GraspSplats-recipe feature maps of one view (see the module docstring)."""
    H, W = rgb.shape[:2]
    maps = ImageMaps.of(rgb)
    parts = [c for i, c in enumerate(cands) if c.parent != i]
    return assemble_baseline(
        encoder, cands, whole_image_descriptors(maps, cands),
        crop_descriptors(rgb, parts, 0.0, False, encoder.crop_size),
        cell_descriptors(maps, (H, W)), tuple(maps.head.shape[-2:]), (H, W), stride,
        maps.dense_map((H // stride, W // stride)))
