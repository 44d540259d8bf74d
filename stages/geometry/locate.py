"""Hierarchical part localisation: tool first (object features), then its part (part features).

    tool relevance >= object_threshold -> DBSCAN -> most confident cluster = the tool
    part relevance inside the tool, min-max normalised -> >= part_threshold -> DBSCAN
    -> most confident cluster = the part; p1 = its centroid snapped to the part's nearest
    Gaussian on the part's outer surface (within p1_surface_m of the part's convex hull)
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Union

import numpy as np

from stages.geometry.clustering import ClusterScore, clusters_by_confidence, snap_to_nearest
from stages.geometry.primitives import convex_hull_depths
from stages.geometry.relevance import (cosines, minmax_normalise, relevance,
                                       relevance_of_cosines)


@dataclass(frozen=True)
class LocateParams:
    """Thresholds of the hierarchical query (published BLaDA/GraspSplats values except the
    temperature and part_min_points; see stages/query.py QueryParams).

    temperature: softmax temperature on cosine similarities against the canonical negatives.
    object_threshold: tool relevance a Gaussian needs to count as the tool, in [0, 1].
    part_threshold: min-max normalised part relevance inside the tool (delta), in [0, 1].
    object_eps_m / object_min_points: DBSCAN radius (metres) and core count for the tool.
    part_eps_m / part_min_points: DBSCAN radius (metres) and core count for the part.
    part_min_points_fallback: core count of a second try when the first finds no part
        cluster (a small part seen in few views has few Gaussians); 0 or >= part_min_points:
        none.
    min_opacity: Gaussians less opaque than this (sigmoid of the logit) are ignored (floaters).
    cluster_score: how a cluster's confidence is computed from its members' relevance.
    verify_top_k: with the other tools' names given, the chosen tool cluster's Gaussians vote
        (each for the name of highest cosine); the query's tool must be among the k most voted
        names, else the tool counts as absent (NotLocated). 0 turns the check off.
    part_neighbours: each tool Gaussian's part-level cosines are averaged over its this many
        nearest tool Gaussians (itself included) before the relevance; 1 turns it off.
    part_temperature: softmax temperature of the part level (0: ``temperature``).
    part_peak_fraction: > 0: p1 is the relevance peak (the weighted centroid of this fraction
        of the tool's Gaussians with the highest part relevance, snapped to one of them) and
        the part cluster the one holding it; 0: p1 is the top cluster's centroid (published).
    p1_surface_m: the centroid snaps to the nearest of the part cluster's Gaussians lying within
        this distance (metres) of the cluster's convex hull, i.e. on its outer surface: a
        field has Gaussians inside a solid part too, and the nearest Gaussian to a bottle
        body's centroid is often one of them (1.4 cm deep). 0: the nearest Gaussian of all.
    max_alternatives: how many of the other part clusters are returned (Located.alternatives).
    """

    temperature: float = 0.5
    object_threshold: float = 0.65
    part_threshold: float = 0.7
    object_eps_m: float = 0.015
    object_min_points: int = 10
    part_eps_m: float = 0.02
    part_min_points: int = 8
    part_min_points_fallback: int = 0
    min_opacity: float = 0.1
    cluster_score: ClusterScore = "sum"
    verify_top_k: int = 2
    part_neighbours: int = 1
    part_temperature: float = 0.0
    part_peak_fraction: float = 0.0
    p1_surface_m: float = 0.003
    max_alternatives: int = 4


def surface_index(points: np.ndarray, surface_m: float) -> np.ndarray:
    """Indices of the points [M, 3] within surface_m (m) of their own convex hull: the outer
    shell of a cluster. All of them when the hull is degenerate (flat, < 5 points) or
    surface_m <= 0."""
    points = np.asarray(points, dtype=np.float64)
    everything = np.arange(len(points))
    if surface_m <= 0 or len(points) < 5:
        return everything
    depth = convex_hull_depths(points, points)
    return everything if depth is None else np.flatnonzero(depth <= surface_m)


def neighbourhood_mean(points: np.ndarray, values: np.ndarray, k: int) -> np.ndarray:
    """values [M, C] averaged over each point's k nearest points (itself included; points
    [M, 3] m). A Gaussian's decoded feature rests on the few pixels it covers and is noisy;
    its neighbours on the same surface see the same part from other pixels and views."""
    k = min(int(k), len(points))
    if k <= 1:
        return values
    from scipy.spatial import cKDTree

    _, neighbours = cKDTree(points).query(points, k=k)
    return values[neighbours].mean(axis=1)


class NotLocated(ValueError):
    """The tool or its part has no cluster. ``level`` is "object" or "part"; ``best_score``
    the best relevance seen at that level."""

    def __init__(self, level: str, best_score: float, message: str):
        super().__init__(message)
        self.level, self.best_score = level, best_score


@dataclass(frozen=True)
class Located:
    """Result of the hierarchical query (indices into the N Gaussians given).

    p1: [3] metres, the functional keypoint (the part Gaussian nearest the part's centroid).
    p1_index: index of that Gaussian.
    object_index: [M] int64, the tool's Gaussians (its most confident cluster).
    part_index: [K] int64, the part's Gaussians (most confident cluster inside the tool).
    object_relevance: [N] float32 tool relevance of every Gaussian.
    part_relevance: [N] float32 normalised part relevance (0 outside the tool).
    object_confidence / part_confidence: the chosen clusters' scores.
    object_clusters / part_clusters: how many clusters each level found.
    alternatives: the other part clusters inside the tool, most confident first, each as
    (p1 [3], its Gaussian's index, the cluster's indices [K_i], confidence), p1 chosen as for
    the chosen cluster (at most max_alternatives of them).
    """

    p1: np.ndarray
    p1_index: int
    object_index: np.ndarray
    part_index: np.ndarray
    object_relevance: np.ndarray
    part_relevance: np.ndarray
    object_confidence: float
    part_confidence: float
    object_clusters: int
    part_clusters: int
    alternatives: list = dataclasses.field(default_factory=list)


def opaque_mask(opacity_logits: np.ndarray | None, n: int, min_opacity: float) -> np.ndarray:
    """[N] bool: Gaussians at least min_opacity opaque (all when logits are None)."""
    if opacity_logits is None:
        return np.ones(n, dtype=bool)
    return 1.0 / (1.0 + np.exp(-np.asarray(opacity_logits, dtype=np.float64))) >= min_opacity


PartFeatures = Union[np.ndarray, Callable[[np.ndarray], np.ndarray]]


def locate_part(means: np.ndarray, object_features: np.ndarray, part_features: PartFeatures,
                tool_embedding: np.ndarray, part_embedding: np.ndarray,
                negative_embeddings: np.ndarray, opacity_logits: np.ndarray | None = None,
                params: LocateParams = LocateParams(),
                valid: np.ndarray | None = None,
                other_tool_embeddings: np.ndarray | None = None,
                sibling_part_embeddings: np.ndarray | None = None) -> Located:
    """Locate the functional part of a tool among N Gaussians.

    means: [N, 3] m; object_features: [N, D] decoded features; part_features: [N, D], or a
    function of Gaussian indices [M] -> [M, D] so that only the tool's Gaussians are decoded;
    tool_embedding / part_embedding: [D] text embeddings of the tool name and of g_a;
    negative_embeddings: [K, D] canonical negatives; opacity_logits: [N] or None;
    valid: [N] bool, Gaussians that may belong to a tool (e.g. above the table), or None.
    other_tool_embeddings: [T, D] names of the other tools the vocabulary knows, or None. The
    tool's clusters are still cut by the relevance against the canonical negatives, but
    ranked by the relevance against those negatives and these names together: a region that
    scores high for any query (its features merely unlike "object", "stuff", ...) no longer
    wins over the one that prefers this tool's name to every other tool's.
    sibling_part_embeddings: [S, D] names of the tool's other parts, or None: negatives of
    the part level next to the canonical ones, so a Gaussian nearer another part's name
    than g_a's scores below 0.5.
    Raises NotLocated when a level has no cluster.
    """
    means = np.asarray(means, dtype=np.float64)
    n = len(means)
    p = params
    keep = opaque_mask(opacity_logits, n, p.min_opacity)
    if valid is not None:
        keep &= np.asarray(valid, dtype=bool)
    obj_rel = relevance(object_features, tool_embedding, negative_embeddings, p.temperature)
    obj_rel = np.where(keep, obj_rel, 0.0).astype(np.float32)
    candidates = np.flatnonzero(obj_rel >= p.object_threshold)
    best_obj = float(obj_rel.max()) if n else 0.0
    rank = None
    if other_tool_embeddings is not None and len(other_tool_embeddings) and len(candidates):
        rank = relevance(object_features[candidates], tool_embedding,
                         np.vstack([negative_embeddings, other_tool_embeddings]), p.temperature)
    clusters = clusters_by_confidence(means[candidates], obj_rel[candidates], p.object_eps_m,
                                      p.object_min_points, p.cluster_score, rank_scores=rank)
    if not clusters:
        raise NotLocated("object", best_obj,
                         f"no tool cluster: best tool relevance {best_obj:.3f} with "
                         f"{len(candidates)} Gaussians >= {p.object_threshold}")
    object_index = np.sort(candidates[clusters[0].index])
    if p.verify_top_k > 0 and other_tool_embeddings is not None and len(other_tool_embeddings):
        _verify_tool(object_features, object_index, tool_embedding, other_tool_embeddings,
                     p.verify_top_k, best_obj)

    tool_part_features = (part_features(object_index) if callable(part_features)
                          else part_features[object_index])
    part_texts = [np.asarray(part_embedding)[None, :], negative_embeddings]
    if sibling_part_embeddings is not None and len(sibling_part_embeddings):
        part_texts.append(np.asarray(sibling_part_embeddings))
    part_cos = cosines(tool_part_features, np.vstack(part_texts))
    part_raw = relevance_of_cosines(
        neighbourhood_mean(means[object_index], part_cos, p.part_neighbours),
        p.part_temperature or p.temperature)
    part_norm = minmax_normalise(part_raw)
    part_rel = np.zeros(n, dtype=np.float32)
    part_rel[object_index] = part_norm
    inside = np.flatnonzero(part_norm >= p.part_threshold)
    core_counts = [p.part_min_points]
    if 0 < p.part_min_points_fallback < p.part_min_points:
        core_counts.append(p.part_min_points_fallback)
    for min_points in core_counts:
        part_clusters = clusters_by_confidence(means[object_index[inside]], part_norm[inside],
                                               p.part_eps_m, min_points, p.cluster_score)
        if part_clusters:
            break
    if not part_clusters:
        raise NotLocated("part", float(part_raw.max()) if len(part_raw) else 0.0,
                         f"no part cluster inside the tool ({len(object_index)} Gaussians, "
                         f"{len(inside)} above {p.part_threshold} after normalisation, "
                         f"none with {core_counts[-1]} of them within {p.part_eps_m} m; "
                         f"best raw part relevance {float(part_raw.max()):.3f})")
    chosen = part_clusters[0]
    if p.part_peak_fraction > 0:
        # p1 at the relevance peak: the top fraction's weighted centroid, snapped to one of them
        top = np.argsort(-part_norm, kind="stable")[:max(3, int(p.part_peak_fraction
                                                                * len(part_norm)))]
        weights = part_norm[top] + 1e-12
        peak = (means[object_index[top]] * weights[:, None]).sum(0) / weights.sum()
        p1, k = snap_to_nearest(peak, means[object_index[top]])
        p1_index = int(object_index[top[k]])
        holding = [c for c in part_clusters if p1_index in set(object_index[inside[c.index]])]
        chosen = holding[0] if holding else chosen
        part_index = np.sort(object_index[inside[chosen.index]])
    else:
        p1, p1_index, part_index = _cluster_keypoint(means, object_index[inside[chosen.index]],
                                                     chosen.centroid, p.p1_surface_m)
    alternatives = [(*_cluster_keypoint(means, object_index[inside[c.index]], c.centroid,
                                        p.p1_surface_m), c.confidence)
                    for c in part_clusters if c is not chosen][:p.max_alternatives]
    return Located(p1=p1, p1_index=p1_index, object_index=object_index,
                   part_index=part_index, object_relevance=obj_rel, part_relevance=part_rel,
                   object_confidence=clusters[0].confidence,
                   part_confidence=chosen.confidence,
                   object_clusters=len(clusters), part_clusters=len(part_clusters),
                   alternatives=alternatives)


def _cluster_keypoint(means: np.ndarray, index: np.ndarray, centroid: np.ndarray,
                      surface_m: float) -> tuple[np.ndarray, int, np.ndarray]:
    """p1 of a part cluster (Gaussian indices [K]): the centroid of a curved part lies inside
    it, so p1 is the cluster's Gaussian nearest the centroid on its outer surface. Returns
    (p1 [3], its index, the sorted indices)."""
    part_index = np.sort(index)
    shell = part_index[surface_index(means[part_index], surface_m)]
    p1, k = snap_to_nearest(centroid, means[shell])
    return p1, int(shell[k]), part_index


def tool_votes(object_features: np.ndarray, index: np.ndarray, names_embeddings: np.ndarray
               ) -> np.ndarray:
    """Share of the Gaussians `index` [M] whose feature is closest (cosine) to each of the
    name embeddings [T, D]: [T] floats summing to 1."""
    cos = cosines(object_features[index], names_embeddings)
    votes = np.bincount(np.argmax(cos, axis=1), minlength=len(names_embeddings))
    return votes / max(1, len(index))


def _verify_tool(object_features, object_index, tool_embedding, other_tool_embeddings, top_k,
                 best_score) -> None:
    """Raise NotLocated unless the tool's name is among the top_k names its cluster votes for."""
    names = np.vstack([tool_embedding[None, :], other_tool_embeddings])
    share = tool_votes(object_features, object_index, names)
    rank = int(np.sum(share > share[0]))
    if rank >= top_k:
        raise NotLocated("object", best_score,
                         f"the best tool cluster ({len(object_index)} Gaussians) is another "
                         f"tool: {share[0]:.0%} of its Gaussians are closest to the query's name, "
                         f"{rank} other names get more (the query needs a place among the "
                         f"{top_k} most voted)")


SUPPORT_FACTOR = 10
"""A name is supported by at least SUPPORT_FACTOR x object_min_points Gaussians."""


def supported_tools(means: np.ndarray, object_features: np.ndarray, names: list[str],
                    name_embeddings: np.ndarray, negative_embeddings: np.ndarray,
                    opacity_logits: np.ndarray | None = None,
                    params: LocateParams = LocateParams(),
                    valid: np.ndarray | None = None) -> list[tuple[str, int]]:
    """Tool names the scene's features support, with how many Gaussians, most first.

    Every opaque (and valid) Gaussian votes for the name its feature is nearest to (cosine);
    the vote counts when its relevance to that name against the canonical negatives reaches
    object_threshold. A name is supported with at least SUPPORT_FACTOR x object_min_points
    votes. (The relevance alone supports nearly every name somewhere: it only compares a
    name with the canonical negatives.) names: [T]; name_embeddings: [T, D].
    """
    keep = opaque_mask(opacity_logits, len(means), params.min_opacity)
    if valid is not None:
        keep &= np.asarray(valid, dtype=bool)
    index = np.flatnonzero(keep)
    if not len(index) or not len(names):
        return []
    features = object_features[index]
    cos = cosines(features, np.asarray(name_embeddings))
    nearest = np.argmax(cos, axis=1)
    margin = cos.max(axis=1) - cosines(features, np.asarray(negative_embeddings)).max(axis=1)
    relevant = 1.0 / (1.0 + np.exp(-margin / params.temperature)) >= params.object_threshold
    votes = np.bincount(nearest[relevant], minlength=len(names))
    enough = SUPPORT_FACTOR * params.object_min_points
    return [(names[i], int(votes[i])) for i in np.argsort(-votes, kind="stable")
            if votes[i] >= enough]
