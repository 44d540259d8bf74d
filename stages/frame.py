"""The frame stage: the task-topology local frame at p1, the hand template, p2 and p3.

The (kappa, tau) row of the paper's table picks the rules for z and y (stages/geometry/
local_frame.py); g_t and g_r pick the hand's measured three-point template (stages.hand);
p2 and p3 follow from p1, the frame and the template (stages/geometry/keypoints.py), the
template turned about p1 where that keeps them out of the tool (stages/geometry/clearance.py).
Where no turn does, the query's next most confident part cluster whose template clears is
taken instead (FrameParams.feasible_part). Everything is in the table frame (z up, gravity -z).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.api import Artifact, Output, StageInputError, stage
from stages.geometry.clearance import clear_template
from stages.geometry.keypoints import HandTemplate
from stages.geometry.local_frame import FRAME_RULES, FrameFitParams, local_frame, normal_frame
from stages.geometry.picture import localisation_png


@dataclass(frozen=True)
class FrameParams:
    """Config section `frame`."""

    rule: Literal["task_topology", "gaussian_normal"] = "task_topology"
    """task_topology: the paper's (kappa, tau) rules; gaussian_normal: the ablation "without
    local frame" (z from the normal of the Gaussian at p1, as the published code does)."""
    neighbourhood_m: float = 0.04
    """Radius around p1 of the tool points used for local fits (normals, signs), metres."""
    handle_neighbourhood_m: float = 0.06
    """Radius around p1 whose major axis orthogonal to z is a press grasp's handle axis, m."""
    plane_threshold_m: float = 0.003
    """RANSAC plane inlier distance, metres."""
    cylinder_threshold_m: float = 0.003
    """RANSAC cylinder inlier distance to the surface, metres."""
    line_threshold_m: float = 0.01
    """RANSAC line inlier distance of rod axes, metres."""
    iterations: int = 150
    """RANSAC iterations of every fit."""
    slab_tolerance_m: float = 0.005
    """Below this offset of the tool's centroid along a normal the tool is a thin slab at p1
    and "inward" means downward, metres."""
    min_cylinder_inliers: float = 0.4
    """Inlier fraction under which a knob's axis falls back to its least-variance axis."""
    max_fit_points: int = 4000
    """Point sets are subsampled to at most this many points before fitting."""
    seed: int = 0
    """RANSAC seed."""
    hold_from_behind: bool = True
    """Hold of a standing part: p1 moves to the part's middle height and round to its back (a
    flat part's narrow end away from the rest of the tool; a round part's side away from the
    tool's bulk: the palm behind a drill's grip) before the radial z; False: radial at the
    queried p1."""
    upright_rod_deg: float = 20.0
    """Hold of a standing rod whose fitted axis is within this many degrees of the table
    normal: the axis is the normal (a body standing on its base; the line fits of the bottle's
    and the sprayer's Gaussians are 8-13 deg off it); 0: the fitted axis."""
    top_percentile: float = 95.0
    """Hold of a rod lying on the table (approached from above): p1 moves to the part's
    Gaussian within half the neighbourhood of the vertical line through the queried p1 at this
    percentile of height; 100: the highest one, which a single stray Gaussian decides (the
    umbrella scene's hammer: 1 cm above its handle's top, an LSR miss)."""
    lying_handle_from_above: bool = True
    """Hold of a handle lying on the table (axis within 30 deg of horizontal): p1 moves to the
    middle of the part and onto its top, so the radial z points down and the hand comes from
    above (the table scoop); False: radial at the queried p1, which from the handle's side
    sends the hand along the table top (the clutter's pliers: p3 1 cm under it)."""
    lying_hold_toward_centroid: bool = True
    """Hold of a rod or handle lying on the table: p1 moves along the part to the point of its
    extent nearest the tool's centroid (at least lying_hold_end_margin_m inside its ends), where
    the tool's weight turns it least in the hand; False: the middle of the part. Ground-truth
    keypoint holds of the library cases, 10 trials: hammer 0.1 -> 0.5, flashlight 0.8 -> 0.9,
    umbrella 0.0 -> 0.1 (docs/results/sim.md, session 34)."""
    lying_hold_end_margin_m: float = 0.02
    """How far inside the lying part's ends (5th / 95th percentile along it) p1 stays, metres."""
    click_centre: bool = True
    """Click of a surface (a mouse button): p1 moves to the middle of the part's extent in the
    frame's x-y plane and onto its surface there (FrameFitParams.click_centre;
    docs/results/sim.md, session 32); False: the queried p1."""
    open_at_centre: bool = True
    """Open of a knob: p1 moves onto the rotation axis through the part cluster's centroid, at
    the part's outer face: the middle of the cap or wheel the twist turns, on its surface
    (FrameFitParams.open_at_centre; docs/results/sim.md, session 32); False: the queried p1,
    a surface Gaussian."""
    press_face_fraction: float = 0.35
    """Press of a handle: p1 moves to the centroid of this fraction of the part's Gaussians
    furthest along z (the trigger face the finger pulls back), then along x onto the plane
    through the tool's centroid (a trigger sits on its tool's plane of symmetry; the part's
    Gaussians lean to the side the views saw best); 0: p1 as queried. The calibrated press
    placement takes p1 at the trigger's centre (docs/results/lsr.md: 16 mm off it the default
    drill held 0 of 10 trials)."""
    template_max_tilt_deg: float = 15.0
    """Largest turn of the hand template about the frame's x axis through p1 that keeps p2
    and p3 out of the tool (stages/geometry/clearance.py), degrees; 0 = the template as the
    frame places it. The turn tilts z and y by the same angle (LSR allows 25 deg)."""
    template_tilt_step_deg: float = 1.0
    """Step of that turn's search, degrees: the smallest turn that clears is taken. At 5 deg
    a 2 mm overlap of the default drill's template turned the hand by 5 deg, and the
    calibrated press then failed in simulation (docs/results/lsr.md, session 19)."""
    template_clearance_m: float = 0.001
    """p2 or p3 deeper than this inside the tool (the local convex hull of its Gaussians
    within 5 cm) counts as inside, metres. The Gaussians lie about 3 mm inside the surface
    (docs/results/lsr.md, session 23), so 2 mm here let the clutter drill's press keep p2
    5.7 mm inside the mesh (LSR allows 5); 1 mm turns that template 1 deg more (session 25)."""
    template_enclosure_depth_m: float | None = 0.001
    """p2 or p3 deeper than this in that local hull counts as inside only if the rays from it
    meet the tool's Gaussians (within template_enclosure_tube_m) or the table, all but
    template_enclosure_open_fraction of them; else it lies in a concavity the hull fills (the
    crook between a spray bottle's trigger and its body, 1-2 cm deep in the hull; the one
    between a drill's grip and trigger, 1-3 mm) and counts as outside, metres; None: the hull
    alone (before session 27: the sprayer's press kept p2 1 cm inside its body). Until
    session 33 5 mm, with any one open ray a concavity: the default drill's p2 then counted
    its 1-3 mm crook as solid and a point 11.7 mm inside the grip, where one ray of 128
    slipped out, as open (docs/results/lsr.md)."""
    template_enclosure_tube_m: float = 0.008
    """A ray meets the tool where it passes within this distance of a Gaussian centre, m:
    wider than the spacing of a tool's Gaussians, so that a face the views barely saw (the
    top of a spray bottle's body under its head) still closes. At 6 mm the sprayer's p2 kept
    5-6 mm inside that face; at 10 mm the oracle's lying sprayer no longer clears its crook
    (docs/results/lsr.md, session 27)."""
    template_enclosure_open_fraction: float = 0.05
    """A point lies in a concavity when more than this fraction of the enclosure test's 128
    rays leave without meeting the tool; 0: any one ray (before session 33). On the session-32
    fields a point inside a grip lets 0-3 % out, the drill's crook 7-30 %, the sprayer's 23-32 %."""
    feasible_part: bool = True
    """When no turn clears the template off the tool at the query's part cluster (p2 or p3
    still deeper than template_clearance_m), the query's other part clusters are tried, most
    confident first, and the first whose template clears is taken: a region the hand cannot
    take in the task's grasp is not the part to use (the spray bottle scene's field calls a
    patch of the body "button" more confidently than the trigger, docs/results/lsr.md,
    session 27). False: the query's part cluster only (published)."""
    table_clearance_m: float = 0.02
    """p2 and p3 must lie this far above the table top (z = 0 of the table frame), else the
    template turns as for the tool (template_max_tilt_deg), metres: the palm heel and the
    little finger are 2-3 cm thick."""

    def fit(self) -> FrameFitParams:
        """The fitting settings: every FrameFitParams field, taken from this section."""
        return FrameFitParams(**{f.name: getattr(self, f.name)
                                 for f in dataclasses.fields(FrameFitParams)})

    def clear(self, p1: np.ndarray, rot: np.ndarray, template: HandTemplate,
              tool_points: np.ndarray) -> dict:
        """The template turned clear of the tool points [N, 3] m and the table by this
        section's settings (stages.geometry.clearance.clear_template; same return dict)."""
        return clear_template(p1, rot, template, tool_points, self.template_max_tilt_deg,
                              step_deg=self.template_tilt_step_deg,
                              clearance_m=self.template_clearance_m,
                              table_clearance_m=self.table_clearance_m,
                              enclosure_depth_m=self.template_enclosure_depth_m,
                              tube_m=self.template_enclosure_tube_m,
                              open_fraction=self.template_enclosure_open_fraction)


def hand_template_for(g_t: str, g_r: str) -> tuple[HandTemplate, dict]:
    """The measured template of grasp type g_t with functional finger g_r, and its raw dict."""
    try:
        from stages.hand import hand_template
    except ImportError as exc:
        raise RuntimeError(f"frame: stages.hand.hand_template is not available ({exc}); the hand "
                         f"templates (data/grasps) are needed for p2, p3") from None
    try:
        raw = dict(hand_template(g_t, g_r))
    except (KeyError, ValueError) as exc:
        raise StageInputError(f"frame: no hand template for grasp type {g_t!r} with functional "
                              f"finger {g_r!r} ({exc}); measure it in data/grasps") from None
    return HandTemplate.from_mapping(raw), raw


def _placed(kappa: str, tau: str, p1: np.ndarray, object_points: np.ndarray,
            part_points: np.ndarray, template: HandTemplate, query: Artifact,
            params: FrameParams) -> tuple:
    """The local frame at a part cluster and the template turned clear: (p1 as the rules move
    it, R [3, 3], z rule, y rule, fit notes, FrameParams.clear's dict)."""
    notes: dict = {}
    if params.rule == "task_topology":
        try:
            fitted = local_frame(kappa, tau, object_points, part_points, p1, params=params.fit())
        except ValueError as exc:
            raise StageInputError(f"frame: {exc}; the query found too little of the tool") from None
        rot, z_rule, y_rule, notes = (fitted.world_from_local, fitted.z_rule, fitted.y_rule,
                                      fitted.notes)
        p1 = fitted.p1                           # moved by the top-down, behind and press rules
    else:
        rot = normal_frame(p1, p1[None, :], np.asarray(query.arrays["p1_quat"])[None, :],
                           np.asarray(query.arrays["p1_log_scales"])[None, :],
                           object_points.mean(axis=0))
        z_rule, y_rule = "gaussian_normal", "table_x"
    # a fixed template can put the little finger or the palm heel inside a tapered part
    return p1, rot, z_rule, y_rule, notes, params.clear(p1, rot, template, object_points)


@stage(inputs=("query", "klp"), params=FrameParams, outputs=("arrays", "record", "files"))
def frame(query: Artifact, klp: Artifact, params: FrameParams) -> Output:
    kappa, tau = klp.record["kappa"], klp.record["tau"]
    if (kappa, tau) not in FRAME_RULES:
        rows = ", ".join(f"{k}/{t}" for k, t in sorted(FRAME_RULES))
        raise StageInputError(f"frame: no local-frame rule for kappa={kappa!r}, tau={tau!r}; "
                              f"the table has {rows}; fix the sextuple (klp)")
    p1_query = np.asarray(query.arrays["p1"], dtype=np.float64)
    object_points = np.asarray(query.arrays["object_points"], dtype=np.float64)
    template, raw = hand_template_for(klp.record["g_t"], klp.record["g_r"])
    candidates = [(p1_query, np.asarray(query.arrays["part_points"], dtype=np.float64))]
    if params.rule == "task_topology" and params.feasible_part \
            and "part_candidates_p1" in query.arrays:
        ranks = np.asarray(query.arrays["object_part_rank"])
        starts = np.asarray(query.arrays["part_candidates_p1"], dtype=np.float64)
        candidates += [(starts[k], object_points[ranks == k]) for k in range(1, len(starts))]
    for rank, (start, part_points) in enumerate(candidates):
        placed = _placed(kappa, tau, start, object_points, part_points, template, query, params)
        if rank == 0:
            first = placed
        if placed[-1]["depth_m"] <= params.template_clearance_m:
            break
    else:                            # no candidate clears: the query's part, as it is
        placed, rank = first, 0
    p1, rot, z_rule, y_rule, notes, cleared = placed
    rot, p2, p3 = cleared["rot"], cleared["p2"], cleared["p3"]
    part_points = candidates[rank][1]
    record = {
        "kappa": kappa, "tau": tau, "rule": params.rule, "z_rule": z_rule, "y_rule": y_rule,
        "R": rot.tolist(), "p1": p1.tolist(), "p2": p2.tolist(), "p3": p3.tolist(),
        "p1_query": p1_query.tolist(),
        "template": {"L12": template.l12_m, "L13": template.l13_m, "L23": template.l23_m,
                     "A1_deg": math.degrees(template.a1_rad),
                     "source": raw.get("source", "stages.hand")},
        "g_t": klp.record["g_t"], "g_r": klp.record["g_r"],
        "fit": notes,
        "template_tilt_deg": cleared["tilt_deg"],
        "template_depth_m": {"before": cleared["depth_before_m"], "after": cleared["depth_m"]},
        "template_below_table_m": cleared["table_short_m"],
        "part_candidate": rank, "part_candidates": len(candidates),
    }
    title = f"{klp.record.get('tool', '')}: {kappa} / {tau} ({z_rule}, {y_rule})"
    picture = localisation_png(object_points, part_points, p1, p2, p3, rot, title)
    return Output(arrays={"R": rot, "p1": p1, "p2": p2, "p3": p3}, record=record,
                  files={"frame.png": picture})
