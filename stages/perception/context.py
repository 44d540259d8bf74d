"""What the head reads about a region besides its own descriptor: its object's context.

A part alone says little about which tool it belongs to (a black grip, a small button) and
which of the tool's parts it is. A head trained with ``parent_context`` also reads the
whole-image descriptor of the object-level mask the region was cut from; one trained with
``geometry`` reads the region's layout inside that object (``region_geometry``). Both come
from the class-agnostic masks, never from ground truth. An object is its own parent.
Measured gain: docs/results/parts.md ("Object context", session 6).
"""
from __future__ import annotations

import numpy as np
import torch

GEOMETRY_DIM = 7
GEOMETRY_SCALE = 10.0
"""Multiplier of the geometry columns: the head's LayerNorm spans all inputs, and unscaled
fractions would be drowned by 5344 descriptor channels of unit size."""


def region_geometry(mask: np.ndarray, parent_mask: np.ndarray) -> np.ndarray:
    """Layout of a region inside its object, float32 [7]: area share |m| / |parent|; mask
    centroid x, y and box width, height as fractions of the parent's box; log(box width /
    height); fill |m| / |box(m)|. mask, parent_mask: bool [H,W], non-empty."""
    ys, xs = np.nonzero(mask)
    pys, pxs = np.nonzero(parent_mask)
    if not len(xs) or not len(pxs):
        raise ValueError("region_geometry: empty mask")
    px0, py0 = pxs.min(), pys.min()
    pw, ph = pxs.max() + 1 - px0, pys.max() + 1 - py0
    w, h = xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min()
    return np.array([len(xs) / len(pxs), (xs.mean() - px0) / pw, (ys.mean() - py0) / ph,
                     w / pw, h / ph, np.log(w / h), len(xs) / (w * h)], np.float32)


SELF_GEOMETRY = np.array([1.0, 0.5, 0.5, 1.0, 1.0, 0.0, 1.0], np.float32)
"""region_geometry of a filled square that is its own object (the baseline's grid cells)."""


def head_rows(desc, parent_desc, geometry, parent_context: bool, use_geometry: bool):
    """Head input rows: [desc, parent_desc if parent_context, GEOMETRY_SCALE x geometry if
    use_geometry] (torch or numpy, float32). desc, parent_desc [B,2672]; geometry [B,7]."""
    blocks = [desc]
    if parent_context:
        blocks.append(parent_desc)
    if use_geometry:
        blocks.append(GEOMETRY_SCALE * geometry)
    if any(len(b) != len(desc) for b in blocks):
        raise ValueError(f"context: {[len(b) for b in blocks]} rows per block, they must agree")
    if isinstance(desc, np.ndarray):
        return np.concatenate([np.asarray(b, np.float32) for b in blocks], axis=1)
    return torch.cat([torch.as_tensor(b, dtype=torch.float32) for b in blocks], dim=1)
