"""Task-topology local frames: the eight (kappa, tau) rows of the paper's table.

Each row names a rule for the approach axis z and one for the in-plane axis y; y is then
projected orthogonal to z and x = y x z, so R = [x y z] is a right-handed rotation. Axes are
oriented by fixed rules so that the hand template's palm heel p3 = p1 - L13 z lands outside
the tool (z points from p1 into the tool) and results are deterministic:

| kappa, tau     | z                                   | y                                     |
|----------------|-------------------------------------|---------------------------------------|
| hold, rod      | gravity (-table z), p1 moved to the | rod axis (line fit of the part);      |
|                | part's top above it; radial if the  | upward if the rod stands; the table   |
|                | rod stands (axis < 45 deg from up)  | normal if within upright_rod_deg of it|
| hold, handle   | radial, from p1 to the handle axis; | handle axis (cylinder fit of the part;|
|                | a standing rod or handle first moves| standing: the line through the centres|
|                | p1 to its middle height, on its back| of slices across it)                  |
|                | (flat: the narrow end away from the |                                       |
|                | rest of the tool, or straight       |                                       |
|                | opposite a rest >= 2 cm off the     |                                       |
|                | axis; round: opposite the rest); a  |                                       |
|                | lying one: down from its top        |                                       |
| hold, knob     | surface normal at p1, inward        | tangential: major in-plane part axis  |
| hold, surface  | surface normal at p1, inward        | major in-plane axis of the part       |
| press, handle  | tool forward axis: upright tool: the| handle axis: major axis of the grip   |
|                | major horizontal axis; otherwise the| region around p1 orthogonal to z,     |
|                | principal axis of the tool best     | towards the region's centroid (head)  |
|                | aligned with p1 - grip centroid;    |                                       |
|                | signed along p1 - grip centroid;    |                                       |
|                | p1 then moves to the part's front   |                                       |
|                | face on the tool's mid-plane        |                                       |
| open, knob     | knob rotation axis, into the tool   | tangential                            |
|                | (of the cylinder, disc and tool long|                                       |
|                | axes, the one nearest the tool-to-  |                                       |
|                | knob direction)                     |                                       |
| click, surface | click normal = surface normal, in   | major in-plane axis of the tool       |
| click, rod     | click normal = radial of the body   | rod (body) axis                       |

Signs: "inward" means v . (c_obj - p1) >= 0 with c_obj the tool's centroid; when the tool is a
thin slab at p1 (|v . (c_obj - p1)| < slab_tolerance_m) inward means downward (from above).
Rod and handle axes point from the part's centroid towards the tool's centroid (towards the
head); the press handle axis from p1 towards the grip region's centroid (the trigger sits at
the top of the grip, under the barrel); the tangential and in-plane axes towards the tool's
centroid. docs/LSR.md states the matching ground-truth conventions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from stages.geometry.primitives import (fit_cylinder_ransac, fit_line_ransac,
                                        fit_plane_ransac, pca, unit)

Kappa = Literal["press", "click", "open", "hold"]
Tau = Literal["rod", "handle", "knob", "surface"]

FRAME_RULES: dict[tuple[str, str], tuple[str, str]] = {
    ("hold", "rod"): ("gravity", "rod_axis"),
    ("hold", "handle"): ("radial", "handle_axis"),
    ("hold", "knob"): ("surface_normal", "tangential"),
    ("hold", "surface"): ("surface_normal", "major_in_plane"),
    ("press", "handle"): ("forward_axis", "handle_axis_up"),
    ("open", "knob"): ("rotation_axis", "tangential"),
    ("click", "surface"): ("surface_normal", "major_in_plane_tool"),
    ("click", "rod"): ("radial_tool", "rod_axis_tool"),
}
"""(kappa, tau) -> (z rule, y rule); the module docstring describes each rule."""


@dataclass(frozen=True)
class FrameFitParams:
    """Tolerances of the primitive fits behind the frame rules.

    neighbourhood_m: radius around p1 of the tool points used for local fits (surface normal,
        press handle axis, forward-axis sign), metres.
    handle_neighbourhood_m: radius around p1 of the tool points whose major axis orthogonal
        to z is the handle axis of a press grasp (the grip below a trigger), metres.
    plane_threshold_m: RANSAC plane inlier distance, metres.
    cylinder_threshold_m: RANSAC cylinder inlier distance to the surface, metres.
    line_threshold_m: RANSAC line inlier distance for rod axes, metres.
    iterations: RANSAC iterations of every fit.
    slab_tolerance_m: below this offset of the tool centroid along a normal, the tool counts
        as a thin slab at p1 and "inward" means downward, metres.
    min_cylinder_inliers: inlier fraction below which a knob's rotation axis falls back to
        the part's least-variance axis (discs, wheels).
    max_fit_points: the tool and part point sets are subsampled to at most this many points
        (with the seed) before fitting, to bound the time.
    seed: RANSAC seed (fits are deterministic for a fixed seed).
    press_face_fraction: press of a handle: p1 moves to the centroid of this fraction of the
        part's points that lie furthest along z (the face the functional finger pulls back),
        shifted along x onto the plane through the tool's centroid (a trigger sits on its
        tool's plane of symmetry; the part's Gaussians lean to the side the views saw best);
        0: p1 as queried.
    hold_from_behind: hold of a standing part (rod or handle): p1 moves to the part's middle
        height and round to its back: a flat part (bottle, sprayer body, drill grip) is taken
        at the narrow end away from the rest of the tool (head, barrel), a round one opposite
        the rest, so the palm comes from behind as a hand holds a drill;
        False: radial at the queried p1 (any side, any height).
    upright_rod_deg: a rod held while it stands (hold x rod, its fitted axis within this many
        degrees of the table normal) takes the table normal as its axis: a body standing on its
        base stands along the normal, and the line fit of its Gaussians is noisier than that
        (the bottle's and the sprayer's: 8-13 deg off); 0: the fitted axis.
    top_percentile: a rod held from above (hold x lying rod): p1 moves along the rod to the
        middle of the part's extent and onto its ridge, to the height at this percentile of
        the ridge points within half the neighbourhood of it along the rod (_top_above);
        100: the highest point, which one stray Gaussian above the part decides (the umbrella
        scene's hammer: 1 cm above its handle's top).
    lying_handle_from_above: hold of a handle lying on the table (its fitted axis within
        LYING_HANDLE_DEG of horizontal): p1 moves to the middle of the part's extent and onto
        its top as for a lying rod, and z points straight down (orthogonal to the axis), so
        that the hand comes from above (the table scoop) whatever the handle's cross-section
        (the pliers' two grips: the radial at a grip leaned 40-90 deg off the vertical);
        False: radial at the queried p1, which from a handle's side sends the hand along the
        table top (the clutter's pliers: p3 1 cm under it).
    lying_hold_toward_centroid: the hold of a lying rod or handle takes the part at the point
        of its extent nearest the tool's centroid, lying_hold_end_margin_m (metres) inside
        its ends, where the tool's weight turns it least in the hand (a hammer's head, an
        umbrella's canopy); False: the middle of the part's extent.
    click_centre: click of a surface (a mouse button): p1 moves to the middle of the part's
        extent along the frame's x and y (5th-95th percentile) and onto the part's surface
        there (_surface_centre), where the finger presses a button; the snapped centroid
        follows the side the views saw best (the flashlight scene's mouse: 15 mm from the
        button's middle, and the click missed in 10 of 10 trials); False: p1 as queried.
    open_at_centre: open of a knob (a cap, a valve wheel): p1 moves onto the rotation axis
        through the part cluster's centroid, at the part's outer face (5th percentile along
        z): the middle of what turns, on its surface, where the open placement is calibrated
        (stages/hand/calibrate.py); the queried p1 is a surface Gaussian (the bottle scene's
        cap: 18.5 mm off the axis and 8.7 mm along it, and the twist missed in 10 of 10
        trials); False: p1 as queried.
    """

    neighbourhood_m: float = 0.04
    handle_neighbourhood_m: float = 0.06
    plane_threshold_m: float = 0.003
    cylinder_threshold_m: float = 0.003
    line_threshold_m: float = 0.01
    iterations: int = 150
    slab_tolerance_m: float = 0.005
    min_cylinder_inliers: float = 0.4
    max_fit_points: int = 4000
    seed: int = 0
    hold_from_behind: bool = True
    press_face_fraction: float = 0.35
    upright_rod_deg: float = 20.0
    top_percentile: float = 95.0
    lying_handle_from_above: bool = True
    lying_hold_toward_centroid: bool = True
    lying_hold_end_margin_m: float = 0.02
    click_centre: bool = True
    open_at_centre: bool = True


PRESS_MAX_SIDE_SHIFT_M = 0.015
"""The press rule moves p1 sideways (along x) onto the tool's mid-plane by at most this,
metres: a part's Gaussians lean to one side by less than a trigger's width (on the default
drill's field its face by 5 mm, its queried p1 by 11 mm); further off, x does not cross the
tool's plane of symmetry (a wrong frame) and the move would leave the part."""
BEHIND_PART_GAP_M = 0.01
"""Tool points farther than this from every part point are the rest of the tool, metres."""
BEHIND_MIN_REST = 20
"""Fewer rest points than this (the part is the whole tool) give no front."""
BEHIND_MIN_OFFSET_M = 0.02
"""A round standing part is taken opposite the rest of the tool when the rest's centroid sits
at least this far from the part's axis (horizontally), metres; below it the queried side is
kept. The upright drill's body sits 6-7 cm in front of its grip."""
BEHIND_FLAT_RATIO = 0.85
"""A standing part whose cross-section's narrowest / widest calliper width is at most this
is flat enough for its side to matter: the hand approaches along the major axis (palm at a
narrow end, thumb and fingers on the broad faces). The calibrated wrap grasp holds the
bleach-type bottle (0.67 on its field) from either narrow end (2 and 4 of 8 trials) and from
neither broad face (0 of 8). Benchmark fields: sprayer body 0.82, drill grip 0.50."""
BEHIND_FLAT_OFFSET_M = 0.005
"""A flat part is taken at the narrow end away from the rest of the tool when the rest's
centroid sits this far along the major axis, metres: the sprayer's head (8 mm on its field;
held from the front it held 0 of 8 trials, from behind 3 of 8), the drill's barrel (7 cm)."""
BEHIND_REST_COS = math.cos(math.radians(45.0))
"""A flat part's rest that sits BEHIND_MIN_OFFSET_M or more off its axis and within 45 deg of
its section's major axis gives the direction itself (the palm opposite it), not the major
axis."""
BEHIND_SHELL = (0.5, 1.5)
"""Radial band, in multiples of the median distance from the part axis, of the points the
hold-from-behind rule may move p1 to."""
BEHIND_CONE_DEG = 20.0
"""p1 goes to the point nearest the mean of the shell points within this angle of the most
behind one, degrees."""


@dataclass(frozen=True)
class LocalFrame:
    """A fitted local frame.

    world_from_local: [3, 3] rotation, columns x, y, z (world = table frame).
    z_rule, y_rule: the rule names of FRAME_RULES that produced it.
    p1: [3] metres, the keypoint the frame is anchored at: the given p1, except for a
        top-down (gravity) approach, where it is the rod's top at the middle of the part,
        the hold of a lying handle (the same), a hold from behind (the part's back) and a
        press (the part's front face, on the tool's mid-plane).
    notes: what each fit found (axis vectors, radii, inlier counts), for logs and pictures.
    """

    world_from_local: np.ndarray
    z_rule: str
    y_rule: str
    p1: np.ndarray
    notes: dict = field(default_factory=dict)


def _oriented(v: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """v flipped if needed so that v . toward >= 0."""
    return -v if v @ toward < 0 else v


def _inward(v: np.ndarray, p1: np.ndarray, c_obj: np.ndarray, up: np.ndarray,
            slab_tolerance_m: float) -> np.ndarray:
    ref = c_obj - p1
    if abs(v @ ref) < slab_tolerance_m:
        ref = -up
    return _oriented(v, ref)


def _deterministic_sign(v: np.ndarray) -> np.ndarray:
    """v with its largest-magnitude component positive (a sign for symmetric axes)."""
    return -v if v[np.argmax(np.abs(v))] < 0 else v


def _project_out(v: np.ndarray, z: np.ndarray) -> np.ndarray:
    return v - (v @ z) * z


def table_tangent(z: np.ndarray) -> np.ndarray:
    """The fixed unit tangent [3] orthogonal to unit z [3]: the table's x made orthogonal to z
    (its y where z lies within 26 deg of x). The y of a frame whose fit gives none (a round
    knob, a Gaussian's normal), and the one the open placement was calibrated with."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return unit(_project_out(ref, z))


def _in_plane_major(points: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, float]:
    """Major axis [3] of points projected orthogonal to z, and minor/major variance ratio."""
    flat = points - np.outer(points @ z, z)
    fit = pca(flat)
    ratio = float(fit.variances[1] / max(fit.variances[0], 1e-18))
    return unit(_project_out(fit.axes[0], z)), ratio


def _neighbourhood(points: np.ndarray, p1: np.ndarray, radius_m: float,
                   minimum: int = 10) -> np.ndarray:
    """Points within radius of p1 (at least the `minimum` nearest)."""
    tree = cKDTree(points)
    index = tree.query_ball_point(p1, radius_m)
    if len(index) < minimum:
        _, index = tree.query(p1, k=min(minimum, len(points)))
        index = np.atleast_1d(index)
    return points[np.asarray(index)]


LYING_HANDLE_DEG = 30.0
"""A handle whose axis is within this many degrees of horizontal lies on the table."""
STANDING_ROD_COS = math.cos(math.radians(45.0))
"""A rod whose axis is within 45 degrees of the table normal is standing: hold/rod then uses
the radial rule (z horizontal into the rod) instead of gravity, which would be parallel to y."""


def _rod_axis(points: np.ndarray, params: FrameFitParams) -> np.ndarray:
    """Axis [3] of a rod-like point set: RANSAC line whose band holds the cross-section."""
    spread = pca(points)
    # a line through two surface points must reach the far side of the rod: 3 sigma ~ 2.1 r
    band = max(params.line_threshold_m, 3.0 * math.sqrt(max(spread.variances[1], 0.0)))
    axis, _, _ = fit_line_ransac(points, band, params.iterations, params.seed)
    return axis


ELONGATED_RATIO = 2.0
"""A part whose major variance exceeds this multiple of the second is elongated: its axis is
the RANSAC line of the rod fit; otherwise a RANSAC cylinder gives the axis."""


def _handle_fit(points: np.ndarray, params: FrameFitParams, notes: dict,
                up: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """(axis [3], a point on the axis [3], radius m) of a handle-like point set. With ``up``
    given, an axis within 45 degrees of it (a standing grip) is refitted through the
    centroids of slices across it (_slice_axis)."""
    spread = pca(points)
    if spread.variances[0] > ELONGATED_RATIO * spread.variances[1]:
        axis, centre = _rod_axis(points, params), spread.centroid
        fit = "line"
    else:
        cyl = fit_cylinder_ransac(points, threshold_m=params.cylinder_threshold_m,
                                  iterations=params.iterations, seed=params.seed)
        notes.update(cylinder_inliers=len(cyl.inliers))
        if up is None or abs(cyl.axis @ up) <= STANDING_ROD_COS:
            notes.update(handle_fit="cylinder", radius_m=cyl.radius_m)
            return cyl.axis, cyl.point, cyl.radius_m
        axis, centre, fit = cyl.axis, cyl.point, "cylinder"
    if up is not None and abs(axis @ up) > STANDING_ROD_COS:
        sliced = _slice_axis(points, axis, up)
        if sliced is not None:
            (axis, centre), fit = sliced, fit + "+slices"
    radius = float(np.median(np.linalg.norm(
        (points - centre) - np.outer((points - centre) @ axis, axis), axis=1)))
    notes.update(handle_fit=fit, radius_m=radius)
    return axis, centre, radius


SLICES = 6
"""Slices across a standing grip (between the GRIP_FOOT_FRACTION and 95th percentiles along
its first axis, upward) whose centroids _slice_axis fits a line through."""
GRIP_FOOT_FRACTION = 0.25
"""The lowest quarter of a standing grip's points along its axis is left out of the slices:
there the grip runs into the tool's foot (the drill's battery) and the slice centres bend
towards it. On the drill's handle clusters (default and clutter scenes) the handle axis
came 17.0 and 18.5 deg off the ground truth with the lowest 5 % left out, 4.9 and 4.5 deg
with the lowest 25 % (docs/results/lsr.md)."""


def _slice_axis(points: np.ndarray, axis: np.ndarray, up: np.ndarray, min_points: int = 5
                ) -> tuple[np.ndarray, np.ndarray] | None:
    """(axis [3] signed like the given one, its centroid [3]) of the line through the
    centroids of SLICES slices across ``axis``, above the lowest GRIP_FOOT_FRACTION of the
    points along it; None with fewer than 3 slices of min_points.
    A grip's Gaussians are a flattened, unevenly seen shell: one line through all of them
    leans toward where the surface is densest (the default drill's grip: 8.5 deg off the
    mesh's axis; through the slice centres: 4.7 deg), the slices' centres follow its middle."""
    along = points @ (axis if axis @ up >= 0 else -axis)
    low = max(5.0, 100.0 * GRIP_FOOT_FRACTION)
    edges = np.linspace(*np.percentile(along, [low, 95]), SLICES + 1)
    members = [(along >= a) & (along < b) for a, b in zip(edges[:-1], edges[1:])]
    centres = [points[m].mean(axis=0) for m in members if m.sum() >= min_points]
    if len(centres) < 3:
        return None
    centres = np.asarray(centres)
    line = pca(centres).axes[0]
    return (line if line @ axis >= 0 else -line), centres.mean(axis=0)


def lying_hold_point(part_points: np.ndarray, object_points: np.ndarray, p1: np.ndarray,
                     axis: np.ndarray, params: FrameFitParams) -> np.ndarray:
    """p1 moved along a lying part's axis to where a hand from above takes it: the middle of
    the part's extent (5th-95th percentile), or, with lying_hold_toward_centroid, the point of
    that extent nearest the tool's centroid, at least lying_hold_end_margin_m inside its ends
    (the middle where the part is shorter than twice the margin)."""
    low, high = np.percentile(part_points @ axis, [5, 95])
    target = 0.5 * (low + high)
    inner_low = low + params.lying_hold_end_margin_m
    inner_high = high - params.lying_hold_end_margin_m
    if params.lying_hold_toward_centroid and inner_low <= inner_high:
        target = float(np.clip(object_points.mean(axis=0) @ axis, inner_low, inner_high))
    return p1 + (target - p1 @ axis) * axis


def _top_above(points: np.ndarray, p1: np.ndarray, up: np.ndarray, axis: np.ndarray,
               radius_m: float, percentile: float = 100.0) -> np.ndarray:
    """The top of a lying rod (``axis``) at p1's place along it (else p1): of the points
    within radius_m of p1 along the axis that lie on the rod's ridge (within a quarter of
    radius_m across it of their median crossing), the one nearest p1 moved onto the ridge at
    the height of their ``percentile`` (100: the highest). A lower percentile so stays on top
    of the rod instead of sliding down its flank, and p1 keeps its place along the rod (the
    point at the percentile itself lies anywhere within radius_m along it: 1.5 cm on the
    flashlight).

    A part of two bars side by side with a gap between them (the grips of a pair of pliers:
    no point within a quarter of radius_m of the middle of the crossing's 10th-90th
    percentile span) is taken in that middle, at that percentile of the heights of the points
    near p1: the hand then centres on the pair, not on whichever grip has more points."""
    d = points - p1
    across = np.cross(up, axis)
    across /= max(np.linalg.norm(across), 1e-12)
    near = np.abs(d @ axis) <= radius_m
    if not near.any():
        return p1
    offset = d @ across
    quarter = radius_m / 4
    low, high = np.percentile(offset[near], [10, 90])
    middle = 0.5 * float(low + high)
    gap = high - low > 2 * quarter and not np.any(near & (np.abs(offset - middle) <= quarter))
    ridge = middle if gap else float(np.median(offset[near]))
    candidates = points[near] if gap else points[near & (np.abs(offset - ridge) <= quarter)]
    if not len(candidates):
        return p1
    heights = candidates @ up
    order = np.argsort(heights, kind="stable")
    rank = int(round(float(np.clip(percentile, 0.0, 100.0)) / 100.0 * (len(order) - 1)))
    target = p1 + ridge * across
    target = target + (heights[order[rank]] - target @ up) * up
    if gap:
        return target
    return candidates[int(np.argmin(np.linalg.norm(candidates - target, axis=1)))].copy()


def _surface_centre(points: np.ndarray, p1: np.ndarray, x: np.ndarray, y: np.ndarray,
                    z: np.ndarray, radius_m: float) -> np.ndarray:
    """The point of a surface part [N, 3] at the middle of its extent along x and y (5th-95th
    percentile): of the points within radius_m of the line along z through that middle, the
    one nearest their median depth along z (a few Gaussians float above a thin part; the
    outermost would be one of them); p1 when none is near."""
    in_plane = np.column_stack([points @ x, points @ y])
    low, high = np.percentile(in_plane, [5, 95], axis=0)
    middle = 0.5 * (low + high)
    tube = points[np.linalg.norm(in_plane - middle, axis=1) <= radius_m]
    if not len(tube):
        return p1
    target = middle[0] * x + middle[1] * y + float(np.median(tube @ z)) * z
    return tube[int(np.argmin(np.linalg.norm(tube - target, axis=1)))].copy()


def _section_widths(points: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, float]:
    """(major direction [3], narrowest / widest width) of a cross-section: points [N, 3] taken
    orthogonal to the axis, widths between the 2nd and 98th percentiles along directions every
    5 degrees. Calliper widths, not variances: a round grip seen from the front and sides
    only (no points on its back) is as round as a whole one, where its variances are not."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = unit(ref - (ref @ axis) * axis)
    v = np.cross(axis, u)
    angles = np.radians(np.arange(0.0, 180.0, 5.0))
    directions = np.outer(np.cos(angles), u) + np.outer(np.sin(angles), v)
    lo, hi = np.percentile(points @ directions.T, [2, 98], axis=0)
    widths = hi - lo
    return directions[int(np.argmax(widths))], float(widths.min() / max(widths.max(), 1e-9))


def _behind_direction(part_points: np.ndarray, object_points: np.ndarray, p1: np.ndarray,
                      axis: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, str]:
    """(unit direction [3] orthogonal to the axis, from the axis towards the side the palm
    takes; the rule that chose it) for the hold of a standing part.

    The rest of the tool (its points farther than BEHIND_PART_GAP_M from every part point: a
    sprayer's head, a drill's barrel) is in front. A flat cross-section (BEHIND_FLAT_RATIO,
    _section_widths) is taken along its major axis at the narrow end away from the rest when
    the rest sits BEHIND_FLAT_OFFSET_M or more along that axis (straight opposite the rest
    when it sits BEHIND_MIN_OFFSET_M or more off the axis, within 45 deg of the major axis),
    else at the queried end. A
    round one is taken opposite the rest when it sits BEHIND_MIN_OFFSET_M or more off the
    axis, else on the queried side."""
    def across(v):
        return v - np.outer(v @ axis, axis) if v.ndim == 2 else v - (v @ axis) * axis

    queried = across(p1 - centre)
    gap, _ = cKDTree(part_points).query(object_points)
    rest = object_points[gap > BEHIND_PART_GAP_M]
    offset = across(rest.mean(axis=0) - centre) if len(rest) >= BEHIND_MIN_REST else np.zeros(3)
    major, ratio = _section_widths(across(part_points - centre), axis)
    if ratio <= BEHIND_FLAT_RATIO:
        along = float(offset @ major)
        if abs(along) >= BEHIND_FLAT_OFFSET_M:
            distance = float(np.linalg.norm(offset))
            if distance >= BEHIND_MIN_OFFSET_M and abs(along) >= distance * BEHIND_REST_COS:
                # a rest this far off is a better azimuth than the calliper major axis, which
                # a grip's foot or a partial shell turns (default drill: 2 vs 17 deg off the
                # forward axis; sprayer: 3 vs 20 deg); the whole tool's major axis across the
                # grip, where it points at the rest, better still: the rest's centroid leans
                # to the side its views saw best (drills: 4.5 vs 9 deg off the forward axis)
                forward = _oriented(pca(across(object_points - centre)).axes[0], offset)
                if forward @ offset >= distance * BEHIND_REST_COS:
                    return -forward, "flat_rest"
                return -unit(offset), "flat_rest"
            return (-major if along > 0 else major), "flat_rest"
        return (major if queried @ major >= 0 else -major), "flat_queried"
    if np.linalg.norm(offset) >= BEHIND_MIN_OFFSET_M:
        return -unit(offset), "round_rest"
    return unit(queried) if np.linalg.norm(queried) > 1e-6 else unit(major), "round_queried"


def _behind(part_points: np.ndarray, object_points: np.ndarray, p1: np.ndarray,
            axis: np.ndarray, centre: np.ndarray, up: np.ndarray,
            band_m: float) -> tuple[np.ndarray, str]:
    """(p1 [3], rule) for the hold of a standing part: a point of the part's surface at the
    middle of its height (where a wrap closes; the queried cluster often sits at one end, and
    the default drill's at the grip's foot put the palm heel under the table), on the side
    _behind_direction chooses. Of the part points within band_m of that height (along up)
    and within BEHIND_SHELL times their median distance of the axis (points inside the solid,
    or of a neighbouring part that leaked into the set, lie nearer or farther), the one
    nearest the mean of those within BEHIND_CONE_DEG of the direction nearest the chosen one,
    moved to the middle height. p1 when no point is near."""
    direction, rule = _behind_direction(part_points, object_points, p1, axis, centre)
    # the middle of the part's height (5th-95th percentile), not its centroid: the default
    # drill's grip Gaussians crowd its foot (median 3 cm up a 12 cm grip). Height, not the
    # position along a raked axis: from behind, a point at the axis' middle sits lower.
    low, high = np.percentile(part_points @ up, [5, 95])
    middle = 0.5 * (low + high)
    near = part_points[np.abs(part_points @ up - middle) <= band_m]
    if not len(near):
        return p1, rule
    radial = near - centre
    radial = radial - np.outer(radial @ axis, axis)
    dist = np.linalg.norm(radial, axis=1)
    # the shell around the median radius: Gaussians inside the solid grip point anywhere, and
    # ones far out are a neighbouring part's (the default drill: one at twice the median
    # radius, 1.1 cm off the grip, was the most "behind" of all)
    median = np.median(dist)
    keep = (dist >= BEHIND_SHELL[0] * median) & (dist <= BEHIND_SHELL[1] * median) & (dist > 1e-6)
    if not keep.any():
        return p1, rule
    near, radial, dist = near[keep], radial[keep], dist[keep]
    facing = (radial @ direction) / dist          # cos of the angle to the chosen side
    # not the single most-facing point (one stray Gaussian decides), but the point nearest
    # the mean of those within BEHIND_CONE_DEG of the best direction found (the chosen side
    # itself when it was seen)
    cone = facing >= np.cos(np.arccos(np.clip(facing.max(), -1, 1)) + np.radians(BEHIND_CONE_DEG))
    behind = near[cone]
    target = behind.mean(axis=0)
    target = target + (middle - target @ up) * up              # at the middle height
    return behind[int(np.argmin(np.linalg.norm(behind - target, axis=1)))].copy(), rule


def _press_face(part_points: np.ndarray, c_obj: np.ndarray, x: np.ndarray, z: np.ndarray,
                fraction: float) -> np.ndarray:
    """The press keypoint [3]: the centroid of the `fraction` of the part's points furthest
    along z, moved along x onto the plane through the tool's centroid c_obj."""
    along = part_points @ z
    front = part_points[along >= np.quantile(along, 1.0 - fraction)]
    face = front.mean(axis=0)
    side = float(np.clip((face - c_obj) @ x, -PRESS_MAX_SIDE_SHIFT_M, PRESS_MAX_SIDE_SHIFT_M))
    return face - x * side


def _subsample(points: np.ndarray, limit: int, seed: int) -> np.ndarray:
    if len(points) <= limit:
        return points
    index = np.sort(np.random.default_rng(seed).choice(len(points), limit, replace=False))
    return points[index]


def local_frame(kappa: str, tau: str, object_points: np.ndarray, part_points: np.ndarray,
                p1: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0]),
                params: FrameFitParams = FrameFitParams()) -> LocalFrame:
    """The local frame of one (kappa, tau) row fitted from the tool's Gaussians.

    kappa, tau:    task type and part topology (FRAME_RULES keys).
    object_points: [N, 3] metres, the tool's Gaussian centres (table frame).
    part_points:   [M, 3] metres, the functional part's Gaussian centres (subset of the tool).
    p1:            [3] metres, the functional keypoint on the part.
    up:            [3] table normal (gravity is -up).
    Raises ValueError for an unknown (kappa, tau) or too few points.
    """
    if (kappa, tau) not in FRAME_RULES:
        raise ValueError(f"no local-frame rule for (kappa={kappa!r}, tau={tau!r}); rules exist "
                         f"for {sorted(FRAME_RULES)}")
    object_points = np.asarray(object_points, dtype=np.float64)
    part_points = np.asarray(part_points, dtype=np.float64)
    if len(object_points) < 10 or len(part_points) < 6:
        raise ValueError(f"local frame needs >= 10 tool and >= 6 part points, got "
                         f"{len(object_points)} and {len(part_points)}")
    p1, up = np.asarray(p1, dtype=np.float64), unit(up)
    z_rule, y_rule = FRAME_RULES[(kappa, tau)]
    c_obj, c_part = object_points.mean(axis=0), part_points.mean(axis=0)
    # neighbourhoods from all points (cheap), fits on bounded subsets
    limit, seed = params.max_fit_points, params.seed
    local = _subsample(_neighbourhood(object_points, p1, params.neighbourhood_m), limit, seed)
    grip = _subsample(_neighbourhood(object_points, p1, params.handle_neighbourhood_m),
                      limit, seed)
    object_points = _subsample(object_points, limit, seed)
    part_points = _subsample(part_points, limit, seed)
    notes: dict = {}
    p = params
    part_handle_axis = None                     # the radial z rule's fit of the part, reused for y

    # ---- z: the approach axis ----
    if z_rule == "gravity":
        rod = _rod_axis(part_points, p)
        if kappa == "hold" and abs(rod @ up) > math.cos(math.radians(p.upright_rod_deg)):
            rod = up * np.sign(rod @ up)          # standing on its base: along the normal
            notes.update(upright_rod=True)
        if abs(rod @ up) > STANDING_ROD_COS:      # a standing rod: from the side, into its axis
            z_rule = "radial_standing"
            if kappa == "hold" and params.hold_from_behind:
                p1, notes["behind_rule"] = _behind(part_points, object_points, p1, rod, c_part,
                                                   up, params.neighbourhood_m / 2)
            radial = _project_out(p1 - c_part, rod)
            z = -unit(radial) if np.linalg.norm(radial) > 1e-4 else unit(_project_out(-up, rod))
        else:
            z = -up
            # a hand coming from above grasps the top of the rod at the middle of the part's
            # extent along it (5th-95th percentile; the queried p1, a centroid snapped to any
            # visible side, and the centroid itself lie up to 1.3 cm and 1 cm along the rod
            # from the mesh part's middle on the benchmark fields, the extent's middle within
            # 5 mm), at a high percentile of height, not the highest point (a stray Gaussian)
            p1 = lying_hold_point(part_points, object_points, p1, rod, params)
            p1 = _top_above(part_points, p1, up, rod, params.neighbourhood_m / 2,
                            params.top_percentile)
    elif z_rule in ("radial", "radial_tool"):
        source = part_points if z_rule == "radial" else local
        axis, centre, radius = _handle_fit(source, p, notes, up)
        if z_rule == "radial":
            part_handle_axis = axis
        if (kappa == "hold" and params.hold_from_behind and abs(axis @ up) > STANDING_ROD_COS):
            p1, notes["behind_rule"] = _behind(part_points, object_points, p1, axis, centre,
                                               up, params.neighbourhood_m / 2)
        lying = abs(axis @ up) < math.sin(math.radians(LYING_HANDLE_DEG))
        if kappa == "hold" and params.lying_handle_from_above and lying:
            p1 = lying_hold_point(part_points, object_points, p1, axis, params)
            p1 = _top_above(part_points, p1, up, axis, params.neighbourhood_m / 2,
                            params.top_percentile)
            notes.update(lying_handle=True)
        radial = _project_out(p1 - centre, axis)
        if notes.get("lying_handle") or np.linalg.norm(radial) < 0.3 * radius:
            # a lying handle is scooped from above (lying_handle_from_above); p1 on the axis
            # has no radial direction
            z = unit(_project_out(-up, axis))
        else:
            z = -unit(radial)
    elif z_rule == "surface_normal":
        source = part_points if len(part_points) >= 10 else local
        near = _neighbourhood(source, p1, p.neighbourhood_m)
        plane = fit_plane_ransac(near, p.plane_threshold_m, p.iterations, p.seed)
        z = _inward(plane.normal, p1, c_obj, up, p.slab_tolerance_m)
        notes.update(plane_inliers=int(len(plane.inliers)), plane_points=int(len(near)))
    elif z_rule == "forward_axis":
        offset = p1 - grip.mean(axis=0)          # the trigger sits in front of the grip
        if np.linalg.norm(offset) < 1e-3:
            offset = p1 - c_obj
        spread = pca(object_points)
        if abs(spread.axes[0] @ up) > STANDING_ROD_COS:
            # upright tool (its longest axis, grip or body, within 45 deg of vertical):
            # forward is the major horizontal axis
            horizontal = object_points - np.outer(object_points @ up, up)
            z = unit(_project_out(pca(horizontal).axes[0], up))
            ref = _project_out(offset, up)
            z = _oriented(z, ref if np.linalg.norm(ref) > 1e-3 else offset)
            notes.update(forward_rule="horizontal")
        else:
            # any other pose: of the tool's principal axes, the one best aligned with p1's
            # offset from the grip (principal axes of an L-shaped tool tilt by 10-20 deg)
            axes = spread.axes
            z = _oriented(unit(axes[int(np.argmax(np.abs(axes @ offset)))]), offset)
            notes.update(forward_rule="principal")
    elif z_rule == "rotation_axis":
        cyl = fit_cylinder_ransac(part_points, threshold_m=p.cylinder_threshold_m,
                                  iterations=p.iterations, seed=p.seed)
        fraction = len(cyl.inliers) / len(part_points)
        candidates = [pca(part_points).axes[2]]                # disc-like knobs, wheels
        if fraction >= p.min_cylinder_inliers:
            candidates.insert(0, cyl.axis)
        # a cap turns about its bottle's long axis: a few dozen cap Gaussians fit worse
        # than the whole tool (the clutter's lying bottle: 30 deg vs 2 deg)
        candidates.append(pca(object_points).axes[0])
        # a knob sits on its tool along its rotation axis (caps, valve wheels on stems):
        # of the candidate axes take the one nearest the tool-to-knob direction
        offset = c_part - c_obj
        if np.linalg.norm(offset) > 0.01:
            z = max(candidates, key=lambda a: abs(a @ offset))
        else:
            z = candidates[0]
        notes.update(cylinder_inlier_fraction=float(fraction), cylinder_radius_m=cyl.radius_m)
        z = _inward(unit(z), c_part, c_obj, up, p.slab_tolerance_m)
        if kappa == "open" and p.open_at_centre:
            # on the axis through the part's centroid, at its outer face (z points into the
            # tool): the middle of what turns, on the part's surface
            outer = float(np.percentile(part_points @ z, 5))
            p1 = c_part + (outer - c_part @ z) * z
            notes.update(open_centre=p1.tolist())
    else:  # pragma: no cover - FRAME_RULES is closed
        raise AssertionError(z_rule)

    # ---- y: the in-plane axis ----
    if y_rule in ("rod_axis", "rod_axis_tool"):
        y = _rod_axis(part_points if y_rule == "rod_axis" else object_points, p)
        if z_rule == "radial_standing":
            # a standing rod is held from the side with the hand upright (thumb side up):
            # the centroid rule would turn the hand upside down on a body below its cap
            y = _oriented(y, up)
        elif np.linalg.norm(c_obj - c_part) > 1e-3:
            y = _oriented(y, c_obj - c_part)
        else:
            y = _deterministic_sign(y)
    elif y_rule == "handle_axis":
        y = part_handle_axis if part_handle_axis is not None else _handle_fit(
            part_points, p, {}, up)[0]
        y = _oriented(y, c_obj - c_part) if np.linalg.norm(c_obj - c_part) > 1e-3 \
            else _deterministic_sign(y)
    elif y_rule == "handle_axis_up":
        # the grip's axis; from the trigger at its top, the grip region's centroid lies
        # towards the tool's working end (barrel, head): y points there (butt -> head)
        y, ratio = _in_plane_major(grip, z)
        y = _oriented(y, grip.mean(axis=0) - p1)
        notes.update(in_plane_ratio=ratio)
    elif y_rule in ("tangential", "major_in_plane", "major_in_plane_tool"):
        source = object_points if y_rule == "major_in_plane_tool" else part_points
        y, ratio = _in_plane_major(source, z)
        # a knob is round when its section is, or when it turns about z and its Gaussians
        # lie on a cylinder about an axis (the views saw one side of a lying bottle's cap:
        # in-plane ratio 0.29, cylinder inliers 100 %)
        round_knob = ratio > 0.8 or (z_rule == "rotation_axis" and notes.get(
            "cylinder_inlier_fraction", 0.0) >= p.min_cylinder_inliers)
        if y_rule == "tangential" and round_knob:
            # any tangent, so the fixed one the open placement was calibrated with (the
            # table's x, or y, made orthogonal to z; fsr_cases.ideal_keypoint). Not turned
            # toward the tool's centroid: that lies on the knob's axis, so the sign would
            # follow noise (a lying bottle's cap: the hand turned 171 deg).
            y = table_tangent(z)
        else:
            ref = c_obj - p1
            y = _oriented(y, ref) if abs(y @ ref) > 1e-3 else _deterministic_sign(y)
        notes.update(in_plane_ratio=ratio)
    else:  # pragma: no cover
        raise AssertionError(y_rule)

    y = _project_out(y, z)
    y = table_tangent(z) if np.linalg.norm(y) < 1e-6 else unit(y)   # y fit parallel to z
    x = np.cross(y, z)
    rot = np.column_stack([x, y, z])
    if (kappa, tau) == ("click", "surface") and params.click_centre:
        p1 = _surface_centre(part_points, p1, x, y, z, params.neighbourhood_m / 8)
        notes.update(click_centre=p1.tolist())
    if z_rule == "forward_axis" and params.press_face_fraction > 0:
        p1 = _press_face(part_points, c_obj, x, z, params.press_face_fraction)
        notes.update(press_face=p1.tolist())
    notes.update(z=z.tolist(), y=y.tolist())
    return LocalFrame(world_from_local=rot, z_rule=z_rule, y_rule=y_rule, p1=p1, notes=notes)


def normal_frame(p1: np.ndarray, means: np.ndarray, quats_wxyz: np.ndarray,
                 log_scales: np.ndarray, object_centroid: np.ndarray,
                 up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """Ablation "without local frame": rotation [3, 3] from the Gaussian normal at p1.

    z is the shortest axis of the Gaussian nearest to p1 (the splat's surface normal), turned
    to point into the tool (towards object_centroid); y is the table x axis (or y) projected
    orthogonal to z, as a frame without task knowledge would have it.
    means [N, 3] m, quats_wxyz [N, 4], log_scales [N, 3].
    """
    i = int(cKDTree(means).query(p1)[1])
    w, qx, qy, qz = np.asarray(quats_wxyz[i], dtype=np.float64) / np.linalg.norm(quats_wxyz[i])
    rot = np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)],
        [2 * (qx * qy + w * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w * qx)],
        [2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), 1 - 2 * (qx * qx + qy * qy)]])
    z = unit(rot[:, int(np.argmin(log_scales[i]))])
    z = _oriented(z, np.asarray(object_centroid) - np.asarray(p1)) \
        if np.linalg.norm(np.asarray(object_centroid) - p1) > 1e-6 else z
    y = table_tangent(z)
    return np.column_stack([np.cross(y, z), y, z])
