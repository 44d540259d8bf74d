"""The builtin region encoder: frozen EfficientNet-Lite0 features of a region, pooled with
its mask, mapped into the MiniLM text space by a small trained head.

A region descriptor [2672] is the concatenation of
  - the head map (1280 channels, stride 32) averaged with the region mask as weights,
  - the head map averaged over the region's box (context),
  - the stride-16 dense map (112 channels) averaged with the mask as weights.
The same descriptor is computed on a context-padded crop (parts, and the baseline's plain
box crops with an all-ones mask) or on the whole image's maps (object level).

A head trained with ``parent_context`` / ``geometry`` also reads its object's descriptor
and its layout inside that object (stages/perception/context.py).
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from stages.language.text_encoder import encode_texts
from stages.perception.backbone import DENSE_CHANNELS, POOLED_CHANNELS, load_backbone
from stages.perception.context import GEOMETRY_DIM, SELF_GEOMETRY, head_rows

DESCRIPTOR_DIM = 2 * POOLED_CHANNELS + DENSE_CHANNELS
EMBED_DIM = 384


class Head(nn.Module):
    """LayerNorm -> Linear(hidden) -> GELU -> Linear(384), output L2-normalised.

    Input: the region descriptor, then (parent_context) its object's descriptor, then
    (geometry) its layout in the object (stages/perception/context.py)."""

    def __init__(self, hidden: int = 512, out_dim: int = EMBED_DIM, dropout: float = 0.1,
                 parent_context: bool = False, geometry: bool = False):
        super().__init__()
        self.parent_context, self.geometry = bool(parent_context), bool(geometry)
        in_dim = head_input_dim({"parent_context": parent_context, "geometry": geometry})
        self.net = nn.Sequential(nn.LayerNorm(in_dim), nn.Linear(in_dim, hidden), nn.GELU(),
                                 nn.Dropout(dropout), nn.Linear(hidden, out_dim))

    def forward(self, desc: torch.Tensor) -> torch.Tensor:
        return F.normalize(self.net(desc), dim=-1)


def _weighted_mean(fmap: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    """fmap [B,C,h,w], weights [B,h,w] >= 0 -> [B,C]; plain mean where the weights vanish."""
    s = weights.sum(dim=(1, 2), keepdim=True)
    w = torch.where(s > 1e-6, weights / s.clamp_min(1e-6),
                    torch.full_like(weights, 1.0 / weights[0].numel()))
    return torch.einsum("bchw,bhw->bc", fmap, w)


def descriptors(dense: torch.Tensor, head: torch.Tensor, masks: torch.Tensor,
                boxes: torch.Tensor | None = None) -> torch.Tensor:
    """Region descriptors [B, 2672] from backbone maps.

    dense [B,112,h16,w16], head [B,1280,h32,w32]: maps of the image each region is read from
    (repeat a whole-image map for several regions). masks [B,H,W] float in [0,1] at the
    image's resolution. boxes [B,4] (x0,y0,x1,y1) pixels for the context term; None = whole map.
    """
    m16 = F.adaptive_avg_pool2d(masks[:, None], dense.shape[-2:])[:, 0]
    m32 = F.adaptive_avg_pool2d(masks[:, None], head.shape[-2:])[:, 0]
    if boxes is None:
        ctx = head.mean(dim=(2, 3))
    else:
        H, W = masks.shape[-2:]
        box_mask = torch.zeros_like(masks)
        for i, (x0, y0, x1, y1) in enumerate(boxes.tolist()):
            box_mask[i, int(y0):int(y1), int(x0):int(x1)] = 1.0
        b32 = F.adaptive_avg_pool2d(box_mask[:, None], head.shape[-2:])[:, 0]
        ctx = _weighted_mean(head, b32)
    return torch.cat([_weighted_mean(head, m32), ctx, _weighted_mean(dense, m16)], dim=1)


@torch.no_grad()
def backbone_maps(rgb01: torch.Tensor, batch: int = 32) -> tuple[torch.Tensor, torch.Tensor]:
    """rgb01 [B,3,H,W] -> (dense [B,112,H/16,W/16], head [B,1280,H/32,W/32]), batched."""
    model = load_backbone()
    dense, head = [], []
    for i in range(0, len(rgb01), batch):
        d, h = model.features(rgb01[i:i + batch])
        dense.append(d)
        head.append(h)
    return torch.cat(dense), torch.cat(head)


class BuiltinEncoder:
    """Image side (regions -> 384-d) and text side (MiniLM) of the builtin backend."""

    def __init__(self, head: Head, crop_size: int = 128):
        self.head = head.eval()
        self.crop_size = crop_size

    @torch.no_grad()
    def embed(self, desc: torch.Tensor, parent_desc: torch.Tensor | None = None,
              geometry: np.ndarray | None = None) -> np.ndarray:
        """Descriptors [B,2672] -> unit embeddings float32 [B,384].

        parent_desc [B,2672] (whole-image descriptors of each region's object) and geometry
        [B,7] (context.region_geometry) are read only by a head trained with them; None =
        each region is its own object (its own descriptor, context.SELF_GEOMETRY).
        """
        if len(desc) == 0:
            return np.zeros((0, EMBED_DIM), np.float32)
        if parent_desc is None:
            parent_desc = desc
        if geometry is None:
            geometry = np.repeat(SELF_GEOMETRY[None], len(desc), 0)
        rows = head_rows(desc, parent_desc, torch.as_tensor(geometry), self.head.parent_context,
                         self.head.geometry)
        return self.head(rows).numpy().astype(np.float32)

    def encode_text(self, texts: list[str]) -> np.ndarray:
        """Texts -> float32 [n,384] unit rows in the same space."""
        return encode_texts(texts)


def head_input_dim(recipe: dict) -> int:
    """The head's input width for a training recipe's parent_context / geometry flags."""
    return (DESCRIPTOR_DIM * (2 if recipe.get("parent_context") else 1)
            + (GEOMETRY_DIM if recipe.get("geometry") else 0))


def load_head(path) -> tuple[Head, dict]:
    """Load the committed head weights (a torch state dict saved with its recipe)."""
    blob = torch.load(path, map_location="cpu", weights_only=False)
    recipe = blob["recipe"]
    head = Head(hidden=int(recipe["hidden"]), parent_context=bool(recipe.get("parent_context")),
                geometry=bool(recipe.get("geometry")))
    head.load_state_dict(blob["state_dict"])
    head.eval()
    return head, blob
