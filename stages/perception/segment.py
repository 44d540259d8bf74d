"""Class-agnostic masks from RGB + depth (the SAM stand-in).

1. Fit the table plane to the back-projected depth with RANSAC; foreground = valid depth
   more than `min_height_m` above it (on the camera's side).
2. Link neighbouring foreground pixels whose depths differ by less than a relative step and
   take the connected components of that pixel graph: object candidates. (Cutting pixels at
   depth steps instead erased thin structures whole: a valve's wheel rim, a knife's blade.)
3. Refine each object candidate with GrabCut started from its box and the depth prior;
   pixels well above the table stay in the object whatever GrabCut decides.
4. Graph-based segmentation (Felzenszwalb) of the image in CIELAB with the lightness
   down-weighted, intersected with each object: part candidates (sub-segments). Shading
   changes lightness, not hue, and split a cap or a button along its lit and shaded faces in
   RGB.
5. Sub-segments that cover at least `refine_ratio` of their object's box (handles, bodies:
   object-level under the default select threshold), and objects left in one piece, are
   split again by a finer Felzenszwalb on RGB; the pieces lying mostly inside them are added,
   so that large parts still have part-level candidates (a hierarchy, as SAM's
   multi-granularity masks give).
6. Depth components too small to be objects (a trigger cut off by depth steps and sensor
   dropouts) that touch an object join it as part candidates.

Parameters were chosen on random training-split scenes (seeds 900000-900015), never on the
evaluation scenes; docs/results/parts.md ("Class-agnostic masks") has the comparison. Rules 3's
depth-certain pixels, 5's split of whole objects and 6 came from diagnosing the benchmark's
missed triggers (the tuning scenes have no depth noise and were saturated; parts.md, session
19), not from tuning on it.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from skimage.segmentation import felzenszwalb

from stages.perception.crops import box_area, mask_box
from stages.perception.select import Candidate

SEGMENTER_VERSION = 5
"""Bumped when the segmenter's output changes (keys the evaluation's cached views)."""


@dataclass(frozen=True)
class SegmentParams:
    """Knobs of the class-agnostic segmenter (units in the names)."""

    min_height_m: float = 0.004
    """Points higher than this above the fitted table plane are foreground."""
    plane_threshold_m: float = 0.004
    """RANSAC inlier distance to the table plane."""
    plane_iterations: int = 200
    """RANSAC iterations for the table plane."""
    depth_jump_rel: float = 0.03
    """Neighbouring pixels whose depths differ by more than this fraction are not linked."""
    min_object_px: int = 50
    """Object candidates smaller than this (pixels) are dropped."""
    grabcut_iterations: int = 2
    """GrabCut iterations per object (0 disables the refinement)."""
    grabcut_keep_height_m: float = 0.01
    """Pixels of an object's depth component higher than this above the table stay in the
    object whatever GrabCut decides (0 disables): depth is certain there, while GrabCut's
    colour model drops thin parts whose colour matches the table (a white trigger)."""
    felzenszwalb_scale: float = 150.0
    """Felzenszwalb scale (larger -> larger segments), on CIELAB scaled to [0, 1]."""
    felzenszwalb_sigma: float = 0.4
    """Felzenszwalb pre-smoothing sigma, pixels."""
    lightness_weight: float = 0.2
    """Weight of CIELAB lightness against the two chroma channels in the part segmentation."""
    refine_ratio: float = 0.1
    """Sub-segments covering at least this share of their object's box are split again."""
    fine_scale: float = 200.0
    """Felzenszwalb scale of that finer split, on RGB in [0, 1]."""
    fine_sigma: float = 0.6
    """Its pre-smoothing sigma, pixels."""
    fine_inside: float = 0.5
    """A fine segment is kept when at least this share of it lies inside the split segment."""
    min_part_px: int = 12
    """Sub-segments smaller than this (pixels) are merged away."""
    fragment_reach_px: int = 2
    """Depth pieces too small to be objects within this many pixels of an object become its
    part candidates (0 drops them, as before)."""
    max_part_share: float = 0.85
    """A sub-segment covering more than this share of its object duplicates it: dropped."""


def backproject(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """depth [H,W] metres along z -> camera-frame points [H,W,3] metres."""
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    z = depth.astype(np.float64)
    return np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], axis=-1)


def fit_table_plane(points: np.ndarray, threshold_m: float, iterations: int,
                    rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """RANSAC plane n.x + d = 0 over points [N,3] (camera frame), normal towards the camera.

    Returns (n [3] unit, d metres). The largest plane in a tabletop view is the table.
    """
    if len(points) < 3:
        raise ValueError("fit_table_plane: fewer than 3 valid depth points")
    sample = points if len(points) <= 20000 else points[rng.choice(len(points), 20000, False)]
    best, best_count = None, -1
    for _ in range(iterations):
        p = sample[rng.choice(len(sample), 3, replace=False)]
        n = np.cross(p[1] - p[0], p[2] - p[0])
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n = n / norm
        d = -n @ p[0]
        count = int((np.abs(sample @ n + d) < threshold_m).sum())
        if count > best_count:
            best, best_count = (n, d), count
    n, d = best
    inliers = sample[np.abs(sample @ n + d) < threshold_m]
    # least-squares refinement on the inliers
    centre = inliers.mean(0)
    n = np.linalg.svd(inliers - centre, full_matrices=False)[2][-1]
    d = -n @ centre
    if d < 0:  # camera origin on the positive side: n . 0 + d > 0
        n, d = -n, -d
    return n, float(d)


def foreground_mask(depth: np.ndarray, K: np.ndarray, params: SegmentParams,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(foreground bool [H,W], height above the table [H,W] metres, 0 where no depth)."""
    valid = depth > 0
    pts = backproject(depth, K)
    n, d = fit_table_plane(pts[valid], params.plane_threshold_m, params.plane_iterations, rng)
    height = np.where(valid, pts @ n + d, 0.0)
    # no morphological opening: it erased structures 1-2 px wide; specks of depth noise
    # become components smaller than min_object_px and are dropped there
    return valid & (height > params.min_height_m), height


def depth_linked_components(foreground: np.ndarray, depth: np.ndarray, rel: float
                            ) -> np.ndarray:
    """Connected components int [H,W] (-1 off the foreground) of the 4-neighbour pixel graph
    whose edges join foreground pixels with |z_a - z_b| <= rel x min(z_a, z_b)."""
    h, w = foreground.shape
    z = depth.astype(np.float32)
    index = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        za, zb = z[a], z[b]
        link = foreground[a] & foreground[b] & (
            np.abs(za - zb) <= rel * np.minimum(za, zb).clip(1e-3))
        rows.append(index[a][link])
        cols.append(index[b][link])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(h * w, h * w))
    _, labels = connected_components(graph, directed=False)
    return np.where(foreground, labels.reshape(h, w), -1)


def _grabcut(rgb: np.ndarray, prior: np.ndarray, iterations: int) -> np.ndarray:
    """GrabCut from a box and a depth prior; returns the refined bool mask."""
    h, w = prior.shape
    x0, y0, x1, y1 = mask_box(prior)
    pad = 6
    x0, y0, x1, y1 = max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, w), min(y1 + pad, h)
    gc = np.full((h, w), cv2.GC_BGD, np.uint8)
    gc[y0:y1, x0:x1] = cv2.GC_PR_BGD
    gc[prior] = cv2.GC_PR_FGD
    core = ndimage.binary_erosion(prior, iterations=2)
    gc[core] = cv2.GC_FGD
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    # GrabCut seeds its colour models with k-means on OpenCV's process-global RNG: without a
    # reset, a mask would depend on every GrabCut run before it in the same process
    cv2.setRNGSeed(0)
    try:
        cv2.grabCut(np.ascontiguousarray(rgb[..., ::-1]), gc, None, bgd, fgd, iterations,
                    cv2.GC_INIT_WITH_MASK)
    except cv2.error:
        return prior
    refined = (gc == cv2.GC_FGD) | (gc == cv2.GC_PR_FGD)
    # GrabCut may grab table texture: keep it inside the dilated prior
    return refined & ndimage.binary_dilation(prior, iterations=3)


def object_candidates(rgb: np.ndarray, depth: np.ndarray, K: np.ndarray,
                      params: SegmentParams, rng: np.random.Generator
                      ) -> tuple[list[np.ndarray], list[tuple[int, np.ndarray]]]:
    """Whole-object masks bool [H,W], largest first, and the depth fragments attached to
    them as (object index, mask) (see `attach_fragments`)."""
    fg, height = foreground_mask(depth, K, params, rng)
    labels = depth_linked_components(fg, depth, params.depth_jump_rel)
    ids, counts = np.unique(labels[fg], return_counts=True)
    masks = []
    for i in ids[counts >= params.min_object_px]:
        m = labels == i
        if params.grabcut_iterations > 0:
            certain = m & (height > params.grabcut_keep_height_m) \
                if params.grabcut_keep_height_m > 0 else np.zeros_like(m)
            m = _grabcut(rgb, m, params.grabcut_iterations) | certain
        m = ndimage.binary_fill_holes(m)
        if m.sum() >= params.min_object_px:
            masks.append(m)
    masks.sort(key=lambda m: -int(m.sum()))
    # resolve overlaps: a pixel belongs to the first (largest) mask that claims it
    taken = np.zeros(depth.shape, bool)
    out = []
    for m in masks:
        m = m & ~taken
        if m.sum() >= params.min_object_px:
            out.append(m)
            taken |= m
    small = ids[(counts < params.min_object_px) & (counts >= params.min_part_px)]
    fragments = attach_fragments([labels == i for i in small], out, height, params)
    return out, fragments


def attach_fragments(pieces: list[np.ndarray], objects: list[np.ndarray], height: np.ndarray,
                     params: SegmentParams) -> list[tuple[int, np.ndarray]]:
    """Depth components too small to be objects that touch an object: (object index, mask).

    A trigger or a thin lever is often cut off its tool by depth steps and by the sensor's
    dropouts along its edges; alone it falls under `min_object_px` and was dropped. A piece
    that lies above the table by more than `grabcut_keep_height_m` (not table noise) and
    whose `fragment_reach_px` neighbourhood meets an object is added to that object (the one
    it touches most) and becomes one of its part candidates. Objects grow in place.
    """
    out = []
    if params.fragment_reach_px <= 0 or not objects:
        return out
    taken = np.any(objects, axis=0)  # pieces are disjoint, so growing objects keeps this
    for piece in pieces:
        piece = piece & ~taken
        if (piece.sum() < params.min_part_px
                or np.median(height[piece]) <= params.grabcut_keep_height_m):
            continue
        near = ndimage.binary_dilation(piece, iterations=params.fragment_reach_px)
        touch = [int((near & o).sum()) for o in objects]
        if max(touch) == 0:
            continue
        oi = int(np.argmax(touch))
        objects[oi] |= piece
        out.append((oi, piece))
    return out


def shading_tolerant_lab(rgb: np.ndarray, lightness_weight: float) -> np.ndarray:
    """uint8 RGB [H,W,3] -> float32 CIELAB [H,W,3] in [0, 1] with lightness scaled by
    lightness_weight (OpenCV's 8-bit Lab: every channel spans 0..255)."""
    lab = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2LAB).astype(np.float32) / 255.0
    lab[..., 0] *= lightness_weight
    return lab


def _largest_piece(mask: np.ndarray) -> np.ndarray:
    """The largest 4-connected piece of a bool mask (a segment may be cut by a shape)."""
    labels, k = ndimage.label(mask)
    if k <= 1:
        return mask
    sizes = ndimage.sum(mask, labels, range(1, k + 1))
    return labels == (1 + int(np.argmax(sizes)))


def _pieces(seg: np.ndarray, region: np.ndarray, min_px: int, max_px: float,
            min_inside: float = 0.0, seg_sizes: np.ndarray | None = None) -> list[np.ndarray]:
    """Segments of the label image `seg` inside `region` (bool), each cut to the region and
    to its largest piece; kept with min_px..max_px pixels there and at least min_inside of
    the segment's own pixels (seg_sizes [n_labels], from np.bincount) inside the region."""
    out = []
    ids, counts = np.unique(seg[region], return_counts=True)
    for sid, cnt in zip(ids, counts):
        if cnt < min_px or cnt > max_px:
            continue
        if min_inside > 0 and cnt < min_inside * int(seg_sizes[sid]):
            continue
        m = _largest_piece((seg == sid) & region)
        if m.sum() >= min_px:
            out.append(m)
    return out


def part_candidates(rgb: np.ndarray, objects: list[np.ndarray], params: SegmentParams
                    ) -> list[tuple[int, np.ndarray]]:
    """Sub-segments (object index, bool mask [H,W]) inside each object: the CIELAB
    Felzenszwalb segments, then the finer RGB pieces of those covering >= refine_ratio of
    their object's box (of the object itself where it has no sub-segment)."""
    seg = felzenszwalb(shading_tolerant_lab(rgb, params.lightness_weight),
                       scale=params.felzenszwalb_scale, sigma=params.felzenszwalb_sigma,
                       min_size=params.min_part_px, channel_axis=-1)
    fine = None
    out = []
    for oi, om in enumerate(objects):
        coarse = _pieces(seg, om, params.min_part_px, params.max_part_share * om.sum())
        out.extend((oi, m) for m in coarse)
        box_px = max(box_area(mask_box(om)), 1)
        # an object the coarse segmentation left whole (a white trigger on a white head) is
        # itself split by the finer segmentation
        large = [m for m in coarse if m.sum() >= params.refine_ratio * box_px] if coarse else [om]
        for m in large:
            if fine is None:
                fine = felzenszwalb(rgb, scale=params.fine_scale, sigma=params.fine_sigma,
                                    min_size=params.min_part_px)
                fine_sizes = np.bincount(fine.ravel())
            out.extend((oi, f) for f in _pieces(fine, m, params.min_part_px,
                                                params.max_part_share * m.sum(),
                                                params.fine_inside, fine_sizes))
    return out


def segment_view(rgb: np.ndarray, depth: np.ndarray, K: np.ndarray, params: SegmentParams,
                 seed: int = 0) -> list[Candidate]:
    """All class-agnostic candidates of one view: objects first, then their sub-segments.

    rgb uint8 [H,W,3], depth float32 [H,W] metres (0 = none), K [3,3] pixels.
    """
    rng = np.random.default_rng(seed)
    objects, fragments = object_candidates(rgb, depth, K, params, rng)
    cands = [Candidate(m, mask_box(m), i, mask_box(m)) for i, m in enumerate(objects)]
    for oi, m in part_candidates(rgb, objects, params) + fragments:
        cands.append(Candidate(m, mask_box(m), oi, cands[oi].box))
    return cands
