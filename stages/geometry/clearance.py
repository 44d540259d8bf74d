"""Keep the hand template out of the tool: penetration estimates from the tool's Gaussians.

The template's p2 (little-finger point) and p3 (palm heel) come from fixed edge lengths, so on
a tapered or bulging part they can land inside the tool (a standing spray bottle's little-
finger point ~1 cm deep). ``clear_template`` turns the template about p1's local x axis (the
normal of the template's plane, so p1 stays and the triangle keeps its shape) by the smallest
angle that brings both points out, and above the table: a hold from behind an upright drill's
raked grip approaches from below and put the palm heel at the table top.

The local convex hull fills concavities: the crook between a spray bottle's trigger and its
body counts as solid to it, 1-2 cm deep, where the little finger belongs. So a point the hull
puts inside counts only if it is also enclosed: the rays from it meet the tool (pass near one
of its points) or the table, all but a stray few that slip between sparse Gaussians.
"""
from __future__ import annotations

import numpy as np
from stages.geometry.keypoints import HandTemplate, template_keypoints
from stages.geometry.primitives import convex_hull_depths


def local_hull_depth(points: np.ndarray, query: np.ndarray, radius_m: float = 0.05,
                     min_points: int = 20) -> float:
    """Depth (m) of query [3] inside the convex hull of the tool points [N, 3] within
    radius_m of it, 0 outside or where fewer than min_points are near. Local, so an L-shaped
    tool's crook does not count as solid the way its global hull would."""
    points = np.asarray(points, dtype=np.float64)
    query = np.asarray(query, dtype=np.float64)
    near = points[np.linalg.norm(points - query, axis=1) < radius_m]
    if len(near) < min_points:
        return 0.0
    depth = convex_hull_depths(near, query[None, :])   # None: flat neighbourhood, no solid
    return 0.0 if depth is None else max(0.0, float(depth[0]))


def sphere_directions(n: int) -> np.ndarray:
    """n nearly uniform unit vectors [n, 3] (a Fibonacci lattice on the sphere)."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = np.pi * (1.0 + 5.0 ** 0.5) * i
    return np.column_stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar),
                            np.cos(polar)])


def enclosed(points: np.ndarray, query: np.ndarray, tube_m: float = 0.006,
             directions: int = 128, open_fraction: float = 0.0) -> bool:
    """Whether the rays from query [3] meet the tool, i.e. pass within tube_m of one of its
    points [N, 3] (m), or run down into the table (table frame: the tool stands on z = 0, and
    no Gaussians lie under it): all but at most open_fraction of them. 0: every ray. A
    concavity is open over a cone of directions (the crook under a spray bottle's head: 23-32 %
    of 128); a point inside a tool sees a stray ray slip between its Gaussians (0-0.8 %)."""
    rays = sphere_directions(directions)
    offsets = np.asarray(points, dtype=np.float64) - np.asarray(query, dtype=np.float64)
    along = offsets @ rays.T                                            # [N, D]
    across_sq = (offsets ** 2).sum(axis=1)[:, None] - along ** 2
    met = ((along > 0) & (across_sq < tube_m ** 2)).any(axis=0) | (rays[:, 2] < 0)
    return bool(1.0 - met.mean() <= open_fraction)


def tool_depth(points: np.ndarray, query: np.ndarray, radius_m: float = 0.05,
               enclosure_depth_m: float | None = 0.005, tube_m: float = 0.006,
               open_fraction: float = 0.0) -> float:
    """Depth (m) of query [3] inside the tool points [N, 3]: local_hull_depth, except that a
    point deeper than enclosure_depth_m in that hull which is not `enclosed` (more than
    open_fraction of the rays leave without meeting the tool) lies in a concavity the hull
    fills and counts as outside (0). Shallower points keep the hull's depth (with any-ray
    enclosure, open_fraction 0, rays graze out between sparse Gaussians next to the surface).
    enclosure_depth_m None: the hull alone."""
    depth = local_hull_depth(points, query, radius_m)
    if enclosure_depth_m is not None and depth > enclosure_depth_m \
            and not enclosed(points, query, tube_m, open_fraction=open_fraction):
        return 0.0
    return depth


def _about_x(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def clear_template(p1: np.ndarray, rot: np.ndarray, template: HandTemplate,
                   tool_points: np.ndarray, max_tilt_deg: float = 15.0, step_deg: float = 5.0,
                   clearance_m: float = 0.002, radius_m: float = 0.05,
                   table_clearance_m: float = 0.0, enclosure_depth_m: float | None = None,
                   tube_m: float = 0.006, open_fraction: float = 0.0) -> dict:
    """The frame turned about its own x axis through p1 by the smallest multiple of step_deg
    (up to max_tilt_deg, either sign) whose p2 and p3 lie at most clearance_m inside the tool
    (`tool_depth` with enclosure_depth_m, tube_m and open_fraction; None: the local hull alone)
    and at least table_clearance_m above the table top (z = 0 of the table frame); when no
    turn meets both, the smallest that meets the first; unturned when none does or when
    max_tilt_deg is 0.

    p1 [3] m; rot [3, 3] columns x y z; tool_points [N, 3] m. Returns {"rot", "p2", "p3",
    "tilt_deg", "depth_m" (deepest of p2, p3 inside the tool after), "depth_before_m",
    "table_short_m" (how far the lower of p2, p3 lies below table_clearance_m after)}.
    """
    p1 = np.asarray(p1, dtype=np.float64)
    rot = np.asarray(rot, dtype=np.float64)

    def placed(angle_deg: float):
        turned = rot @ _about_x(np.radians(angle_deg))
        p2, p3 = template_keypoints(p1, turned, template)
        depth = max(tool_depth(tool_points, p, radius_m, enclosure_depth_m, tube_m,
                               open_fraction) for p in (p2, p3))
        short = max(0.0, table_clearance_m - min(p2[2], p3[2]))
        return turned, p2, p3, depth, short

    def result(angle, turned, p2, p3, depth, short, before):
        return {"rot": turned, "p2": p2, "p3": p3, "tilt_deg": float(angle), "depth_m": depth,
                "depth_before_m": before, "table_short_m": short}

    turned, p2, p3, before, short = placed(0.0)
    out = result(0.0, turned, p2, p3, before, short, before)
    if (before <= clearance_m and short <= 0.0) or max_tilt_deg <= 0 or step_deg <= 0:
        return out
    tried = [(0.0, turned, p2, p3, before, short)]
    for k in range(1, int(max_tilt_deg // step_deg) + 1):
        for angle in (k * step_deg, -k * step_deg):
            tried.append((angle, *placed(angle)))
            if tried[-1][4] <= clearance_m and tried[-1][5] <= 0.0:      # both constraints
                return result(*tried[-1], before)
    # else the tool's alone (a low hold on a raked grip cannot lift the little finger off the
    # table within the turn allowed), unturned when the template already clears the tool
    for angle, turned, p2, p3, depth, short in tried:
        if depth <= clearance_m:
            return result(angle, turned, p2, p3, depth, short, before)
    return out
