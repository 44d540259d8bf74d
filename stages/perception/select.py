"""The Select module: split candidate masks into object-level and part-level sets.

Rule (documented in docs/results/parts.md): every candidate mask m belongs to an object
candidate O (the whole-object mask it was cut from; an object candidate belongs to itself)
with box B(O). Its ratio is r(m) = |m| / |B(O)|, the share of the object's box the mask
covers. A candidate is part-level when r(m) < alpha and object-level otherwise: whole objects
fill a large share of their own box, functional parts (trigger, switch, button, cap) a
small one. Larger alpha sends larger sub-segments (handles, bodies) to the part level.

Part cover (`cover=True`, the default of the masks stage): the object-level sub-segments are
also drawn on the part level, beneath the part-level ones (smaller masks on top), so every
object pixel that some sub-segment holds has a part-level feature from its finest segment.
Without it a handle or a valve wheel (r >= alpha) had part-level features only where its
finer pieces happened to be cut out, and zero elsewhere: its part relevance was blank over
40-100 % of its pixels in the benchmark views (docs/results/parts.md, "Part cover").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stages.perception.crops import box_area


@dataclass(frozen=True)
class Candidate:
    """One class-agnostic mask.

    mask:   bool [H,W]
    box:    tight box (x0, y0, x1, y1) of the mask, pixels
    parent: index of the object candidate it belongs to (itself for an object candidate)
    parent_box: box of that object candidate
    """

    mask: np.ndarray
    box: tuple[int, int, int, int]
    parent: int
    parent_box: tuple[int, int, int, int]

    @property
    def area(self) -> int:
        return int(self.mask.sum())

    @property
    def ratio(self) -> float:
        """|mask| / |parent box|."""
        return self.area / max(box_area(self.parent_box), 1)


def select_levels(candidates: list[Candidate], alpha: float, cover: bool = False
                  ) -> tuple[list[int], list[int]]:
    """Indices of object-level and part-level candidates: part iff ratio < alpha.

    cover: the part level also lists the object-level sub-segments (parent is another
    candidate), after the part-level ones; they then belong to both levels.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"select_levels: alpha must be in (0, 1), got {alpha}")
    objects = [i for i, c in enumerate(candidates) if c.ratio >= alpha]
    parts = [i for i, c in enumerate(candidates) if c.ratio < alpha]
    if cover:
        parts += [i for i in objects if candidates[i].parent != i]
    return objects, parts


def label_image(candidates: list[Candidate], indices: list[int], shape: tuple[int, int],
                whole_on_top: bool = False) -> np.ndarray:
    """Label image int16 [H,W]: 0 = none, k + 1 = candidates[indices[k]].

    Larger masks are painted first so that a smaller mask inside a larger one stays visible;
    with whole_on_top (the object level) whole-object candidates are painted last, so a large
    sub-segment never hides the object it belongs to.
    """
    labels = np.zeros(shape, np.int16)

    def order(k: int) -> tuple:
        c = candidates[indices[k]]
        return (whole_on_top and c.parent == indices[k], -c.area)

    for k in sorted(range(len(indices)), key=order):
        labels[candidates[indices[k]].mask] = k + 1
    return labels
