"""Density clustering of relevant Gaussians and the choice of the most confident cluster."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

ClusterScore = Literal["sum", "mean", "max"]


@dataclass(frozen=True)
class Cluster:
    """One DBSCAN cluster of a point subset.

    index:      [M] int64 indices into the points that were clustered.
    confidence: the cluster's score (sum, mean or max of its relevance).
    centroid:   [3] metres, mean of its points.
    """

    index: np.ndarray
    confidence: float
    centroid: np.ndarray


def dbscan_labels(points: np.ndarray, eps_m: float, min_points: int) -> np.ndarray:
    """DBSCAN labels [N] int64 (-1 = noise) of points [N, 3] in metres.

    Core points have at least min_points points (themselves included) within eps_m; clusters
    are the connected components of core points closer than eps_m; a border point joins the
    cluster of its nearest core point (deterministic, where scikit-learn's choice depends on
    visiting order). Same clusters as ``dbscan_labels_reference`` otherwise, several times
    faster: pairs from one KD-tree query, components from scipy's csgraph.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    tree = cKDTree(points)
    pairs = tree.query_pairs(eps_m, output_type="ndarray")
    core = np.bincount(pairs.ravel(), minlength=n) + 1 >= min_points
    labels = np.full(n, -1, dtype=np.int64)
    if not core.any():
        return labels
    cc = pairs[core[pairs[:, 0]] & core[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(cc), dtype=np.int8), (cc[:, 0], cc[:, 1])), shape=(n, n))
    _, component = connected_components(graph, directed=False)
    _, labels[core] = np.unique(component[core], return_inverse=True)
    border = np.flatnonzero(~core)
    if len(border):
        core_index = np.flatnonzero(core)
        dist, nearest = cKDTree(points[core_index]).query(points[border], distance_upper_bound=eps_m)
        near = np.isfinite(dist)
        labels[border[near]] = labels[core_index[nearest[near]]]
    return labels


def dbscan_labels_reference(points: np.ndarray, eps_m: float, min_points: int) -> np.ndarray:
    """scikit-learn's DBSCAN, the reference twin of dbscan_labels (same signature)."""
    from sklearn.cluster import DBSCAN  # the twin only: keep sklearn off the query's import path

    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    return DBSCAN(eps=eps_m, min_samples=min_points, algorithm="kd_tree").fit_predict(points)


def clusters_by_confidence(points: np.ndarray, scores: np.ndarray, eps_m: float,
                           min_points: int, score: ClusterScore = "sum",
                           rank_scores: np.ndarray | None = None) -> list[Cluster]:
    """All DBSCAN clusters of points [N, 3] with relevance scores [N], most confident first.

    ``score`` says how a cluster's confidence is computed from its members' relevance: "sum"
    favours large confident regions (robust to a few stray Gaussians), "mean" the purest.
    rank_scores: [N] scores the confidence is computed from instead of ``scores`` (a
    stricter relevance that ranks the clusters without changing their extent), or None.
    """
    labels = dbscan_labels(points, eps_m, min_points)
    reduce = {"sum": np.sum, "mean": np.mean, "max": np.max}[score]
    ranked = scores if rank_scores is None else rank_scores
    out = []
    for label in np.unique(labels[labels >= 0]):
        index = np.flatnonzero(labels == label)
        out.append(Cluster(index=index, confidence=float(reduce(ranked[index])),
                           centroid=points[index].mean(axis=0)))
    return sorted(out, key=lambda c: (-c.confidence, -len(c.index)))


def snap_to_nearest(point: np.ndarray, candidates: np.ndarray) -> tuple[np.ndarray, int]:
    """The candidate [3] nearest to point [3] among candidates [M, 3], and its index."""
    dist, index = cKDTree(candidates).query(point)
    return candidates[index].copy(), int(index)
