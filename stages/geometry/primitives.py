"""Primitive fits on point sets: PCA axes, normals, RANSAC planes and cylinders.

All points are [N, 3] float arrays in metres; axes are unit [3] vectors whose sign is
arbitrary unless a function says otherwise (callers orient them by a rule).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree


def unit(v: np.ndarray) -> np.ndarray:
    """v [3] scaled to unit length (raises on a zero vector)."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise ValueError("cannot normalise a zero vector")
    return v / n


@dataclass(frozen=True)
class Pca:
    """Principal axes of a point set.

    centroid: [3] m.  axes: [3, 3], row i is the i-th axis, by decreasing variance.
    variances: [3] m^2, decreasing.
    """

    centroid: np.ndarray
    axes: np.ndarray
    variances: np.ndarray


def pca(points: np.ndarray) -> Pca:
    """PCA of points [N, 3] (N >= 1)."""
    points = np.asarray(points, dtype=np.float64)
    centroid = points.mean(axis=0)
    cov = np.cov((points - centroid).T) if len(points) > 1 else np.zeros((3, 3))
    variances, vectors = np.linalg.eigh(cov)
    order = np.argsort(variances)[::-1]
    return Pca(centroid=centroid, axes=vectors[:, order].T, variances=variances[order])


def estimate_normals(points: np.ndarray, k: int = 16) -> np.ndarray:
    """Unoriented unit normals [N, 3]: the least-variance axis of each point's k neighbours."""
    points = np.asarray(points, dtype=np.float64)
    k = int(min(k, len(points)))
    _, nn = cKDTree(points).query(points, k=k)
    nbh = points[nn]                                         # [N, k, 3]
    centred = nbh - nbh.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred)
    _, vectors = np.linalg.eigh(cov)                         # ascending eigenvalues
    return vectors[:, :, 0]


@dataclass(frozen=True)
class Plane:
    """A plane n . x = d (n unit, sign arbitrary) and its inlier indices [M]."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray


def fit_plane_ransac(points: np.ndarray, threshold_m: float = 0.003, iterations: int = 200,
                     seed: int = 0) -> Plane:
    """RANSAC plane with a least-squares refit on the inliers; points [N >= 3, 3]."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3:
        raise ValueError(f"a plane needs 3 points, got {len(points)}")
    rng = np.random.default_rng(seed)
    best = np.zeros(0, dtype=np.int64)
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-12:
            continue
        n = n / np.linalg.norm(n)
        inliers = np.flatnonzero(np.abs((points - a) @ n) < threshold_m)
        if len(inliers) > len(best):
            best = inliers
    if len(best) < 3:
        best = np.arange(len(points))
    fit = pca(points[best])
    normal = fit.axes[2]
    return Plane(normal=normal, offset=float(normal @ fit.centroid), inliers=best)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder: unit axis [3] (sign arbitrary), a point on the axis [3] m, radius m, inliers."""

    axis: np.ndarray
    point: np.ndarray
    radius_m: float
    inliers: np.ndarray

    def radial(self, p: np.ndarray) -> np.ndarray:
        """Vector [3] from the axis to p, orthogonal to the axis."""
        d = np.asarray(p, dtype=np.float64) - self.point
        return d - (d @ self.axis) * self.axis


def _axis_from_normals(normals: np.ndarray) -> np.ndarray:
    """The direction most orthogonal to all normals [M, 3] (a cylinder's axis)."""
    _, vectors = np.linalg.eigh(normals.T @ normals)
    return vectors[:, 0]


def _circle_centre(points_2d: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares (Kasa) circle through points [M, 2]: centre [2], radius."""
    a = np.column_stack([2 * points_2d, np.ones(len(points_2d))])
    b = (points_2d ** 2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    centre = sol[:2]
    return centre, float(np.sqrt(max(sol[2] + centre @ centre, 0.0)))


def _cylinder_given_axis(points: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, float]:
    """Axis point [3] and radius of the best circle of points projected along axis."""
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    u = unit(np.cross(axis, helper))
    v = np.cross(axis, u)
    flat = np.column_stack([points @ u, points @ v])
    centre, radius = _circle_centre(flat)
    mean_along = float((points @ axis).mean())
    return centre[0] * u + centre[1] * v + mean_along * axis, radius


def fit_cylinder_ransac(points: np.ndarray, normals: np.ndarray | None = None,
                        threshold_m: float = 0.003, iterations: int = 150,
                        seed: int = 0) -> Cylinder:
    """RANSAC cylinder from point pairs with normals (axis = n1 x n2), refined on inliers.

    points [N >= 6, 3] m; normals [N, 3] unoriented (estimated by k-NN PCA when None).
    Inliers lie within threshold_m of the cylinder surface. The refit takes the axis as the
    direction most orthogonal to the inliers' normals and the circle by least squares.
    """
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 6:
        raise ValueError(f"a cylinder needs 6 points, got {len(points)}")
    normals = estimate_normals(points) if normals is None else np.asarray(normals, float)
    rng = np.random.default_rng(seed)
    extent = float(np.linalg.norm(points.max(0) - points.min(0)))
    best_inliers, best = np.zeros(0, dtype=np.int64), None
    for _ in range(iterations):
        i, j = rng.choice(len(points), 2, replace=False)
        axis = np.cross(normals[i], normals[j])
        if np.linalg.norm(axis) < 0.2:                        # near-parallel normals
            continue
        axis = axis / np.linalg.norm(axis)
        # Two lines p + t n in the plane orthogonal to the axis meet at the centre.
        helper = np.eye(3)[np.argmin(np.abs(axis))]
        u = unit(np.cross(axis, helper))
        v = np.cross(axis, u)
        pi, pj = np.array([points[i] @ u, points[i] @ v]), np.array([points[j] @ u, points[j] @ v])
        ni, nj = np.array([normals[i] @ u, normals[i] @ v]), np.array([normals[j] @ u, normals[j] @ v])
        mat = np.column_stack([ni, -nj])
        if abs(np.linalg.det(mat)) < 1e-9:
            continue
        ti, _ = np.linalg.solve(mat, pj - pi)
        centre2 = pi + ti * ni
        radius = float(np.linalg.norm(pi - centre2))
        if radius > extent or radius < 1e-4:
            continue
        point = centre2[0] * u + centre2[1] * v
        d = points - point
        dist_axis = np.linalg.norm(d - np.outer(d @ axis, axis), axis=1)
        inliers = np.flatnonzero(np.abs(dist_axis - radius) < threshold_m)
        if len(inliers) > len(best_inliers):
            best_inliers, best = inliers, axis
    if best is None or len(best_inliers) < 6:
        best_inliers = np.arange(len(points))
        best = pca(points).axes[0]
    axis = _axis_from_normals(normals[best_inliers])
    if axis @ best < 0:
        axis = -axis
    point, radius = _cylinder_given_axis(points[best_inliers], axis)
    return Cylinder(axis=axis, point=point, radius_m=radius, inliers=best_inliers)


def fit_line_ransac(points: np.ndarray, threshold_m: float = 0.01, iterations: int = 150,
                    seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RANSAC line through points [N >= 2, 3]: (unit direction [3], point [3], inliers [M])."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 2:
        raise ValueError(f"a line needs 2 points, got {len(points)}")
    rng = np.random.default_rng(seed)
    best = np.zeros(0, dtype=np.int64)
    for _ in range(iterations):
        a, b = points[rng.choice(len(points), 2, replace=False)]
        if np.linalg.norm(b - a) < 1e-9:
            continue
        direction = (b - a) / np.linalg.norm(b - a)
        d = points - a
        dist = np.linalg.norm(d - np.outer(d @ direction, direction), axis=1)
        inliers = np.flatnonzero(dist < threshold_m)
        if len(inliers) > len(best):
            best = inliers
    fit = pca(points[best] if len(best) >= 2 else points)
    return fit.axes[0], fit.centroid, best


def convex_hull_depths(hull_points: np.ndarray, queries: np.ndarray) -> np.ndarray | None:
    """Depth (m) of each query point [M, 3] inside the convex hull of hull_points [N, 3]:
    the distance to the nearest face plane, positive inside, negative outside. None when
    the hull is degenerate (flat or too few points)."""
    try:
        hull = ConvexHull(np.asarray(hull_points, dtype=np.float64))
    except QhullError:
        return None
    queries = np.asarray(queries, dtype=np.float64)
    return -(queries @ hull.equations[:, :3].T + hull.equations[:, 3]).max(axis=1)
