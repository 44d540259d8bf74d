"""LSR, the localisation success rate of TriLocation (paper Table II). Definition: docs/LSR.md.

A trial (one task-tool combination) succeeds iff all of:
  1. p1 lies on the ground-truth g_a part: within part_distance_m (1 cm) of its surface;
  2. the frame's z axis is within max_angle_deg (25 deg) of the ground-truth z of the trial's
     (kappa, tau) row, and its y axis passes the row's y check (signed, axis or perpendicular);
  3. p2 and p3 lie outside the tool (outside every convex collision piece of the posed tool).
Ground truth comes from the capture record (world_from_object, scale, world-frame annotations
of stages/scene/annotations.py) and the posed meshes of stages/scene/objects.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

YMode = Literal["signed", "axis", "perpendicular"]
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class LsrParams:
    """Tolerances of the LSR success test.

    part_distance_m: largest distance of p1 from the g_a part's surface, metres.
    max_angle_deg: largest angle between an estimated and a ground-truth axis, degrees.
    contact_tolerance_m: p2 / p3 count as outside unless they lie deeper than this inside the
        tool's solid, metres. Template points are finger and palm pads, which touch the tool in
        a wrapping grasp; 0 gives the strict test.
    """

    part_distance_m: float = 0.01
    max_angle_deg: float = 25.0
    contact_tolerance_m: float = 0.005


@dataclass(frozen=True)
class LsrGroundTruth:
    """The posed ground truth of one tool, in the world (= table) frame.

    part_points / part_normals: [P, 3] samples of the g_a part's visible surface (m) and
        their outward unit normals.
    object_points / object_normals: [Q, 3] the same for the whole tool.
    hulls: list of [H_i, 4] half-space equations (n . x + d <= 0 inside) of the tool's convex
        collision pieces; their union is the tool's solid.
    frames: annotation name -> [3] world vector (axes unit, `<axis>_point` points in m).
    """

    part_points: np.ndarray
    part_normals: np.ndarray
    object_points: np.ndarray
    object_normals: np.ndarray
    hulls: list = field(repr=False)
    frames: dict = field(default_factory=dict)

    def inside(self, point: np.ndarray) -> bool:
        """Whether point [3] lies inside the tool's solid."""
        return self.penetration_m(point) > 0.0

    def penetration_m(self, point: np.ndarray) -> float:
        """Depth (m) of point [3] inside the tool's solid, 0 outside: the largest over the
        convex pieces holding it of the distance to that piece's nearest face."""
        p = np.append(np.asarray(point, dtype=np.float64), 1.0)
        depth = 0.0
        for eq in self.hulls:
            signed = eq @ p                                # <= 0 inside every face
            if np.all(signed <= 0.0):
                depth = max(depth, float(-signed.max()))
        return depth


@dataclass(frozen=True)
class GroundTruthAxes:
    """Ground-truth axes of one trial: z [3]; y [3] and how it is compared."""

    z: np.ndarray
    y: np.ndarray
    y_mode: YMode


@dataclass(frozen=True)
class LsrVerdict:
    """One trial's result: success and each check with its measured value."""

    success: bool
    checks: dict
    p1_distance_m: float
    z_error_deg: float
    y_error_deg: float
    p2_depth_m: float = 0.0
    p3_depth_m: float = 0.0


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _project_out(v, z) -> np.ndarray:
    return v - (v @ z) * z


def _axis(frames: dict, *names: str) -> np.ndarray | None:
    for name in names:
        if name in frames and np.linalg.norm(frames[name]) > 1e-9:
            return _unit(frames[name])
    return None


def _major_in_plane(points: np.ndarray, z: np.ndarray) -> np.ndarray:
    flat = points - np.outer(points @ z, z)
    flat = flat - flat.mean(axis=0)
    _, vectors = np.linalg.eigh(flat.T @ flat)
    return _unit(_project_out(vectors[:, -1], z))


NORMAL_RADIUS_M = 0.01
"""Ground-truth surface normals at p1 average the sample normals within this radius (a seam
between two faces of a part then does not decide the normal)."""


def _mean_normal(points: np.ndarray, normals: np.ndarray, p1: np.ndarray) -> np.ndarray:
    tree = cKDTree(points)
    index = tree.query_ball_point(p1, NORMAL_RADIUS_M)
    if not index:
        index = [tree.query(p1)[1]]
    mean = normals[np.asarray(index)].sum(axis=0)
    return _unit(mean) if np.linalg.norm(mean) > 1e-9 else _unit(normals[tree.query(p1)[1]])


def ground_truth_axes(kappa: str, tau: str, p1: np.ndarray, gt: LsrGroundTruth) -> GroundTruthAxes:
    """The ground-truth z and y of a (kappa, tau) row at p1 (docs/LSR.md, table "Ground truth").

    z always points from the hand into the tool (the approach direction). Raises KeyError when
    an annotation the row needs is missing.
    """
    p1 = np.asarray(p1, dtype=np.float64)
    f = gt.frames
    c_obj, c_part = gt.object_points.mean(axis=0), gt.part_points.mean(axis=0)
    inward_part = -_mean_normal(gt.part_points, gt.part_normals, p1)
    row = (kappa, tau)
    if row == ("hold", "rod"):
        y, mode = _axis(f, "handle_axis", "forward_axis"), "axis"
        if y is None:
            raise KeyError("handle_axis")
        z = -UP
        if abs(y @ UP) > math.cos(math.radians(45.0)):     # standing rod: from the side
            centre = np.asarray(f.get("handle_axis_point", c_part), dtype=np.float64)
            radial = _project_out(p1 - centre, y)
            z = -_unit(radial) if np.linalg.norm(radial) > 1e-4 else _unit(_project_out(-UP, y))
    elif row == ("hold", "handle"):
        a = _axis(f, "handle_axis")
        if a is None:
            raise KeyError("handle_axis")
        centre = np.asarray(f.get("handle_axis_point", c_part), dtype=np.float64)
        radial = _project_out(p1 - centre, a)
        z = -_unit(radial) if np.linalg.norm(radial) > 1e-4 else _unit(_project_out(-UP, a))
        y, mode = a, "axis"
    elif row in (("hold", "knob"), ("click", "surface")):
        normal = _axis(f, "surface_normal") if row == ("click", "surface") else None
        z = _unit(inward_part) if normal is None else -normal
        if row == ("hold", "knob"):
            y, mode = z, "perpendicular"
        else:
            y = _axis(f, "forward_axis", "handle_axis")
            y = _major_in_plane(gt.object_points, z) if y is None else y
            mode = "axis"
    elif row == ("hold", "surface"):
        normal = _axis(f, "surface_normal")
        z = _unit(inward_part) if normal is None else -normal
        y = _axis(f, "forward_axis", "handle_axis")
        y = _major_in_plane(gt.part_points, z) if y is None else y
        mode = "axis"
    elif row == ("press", "handle"):
        z, y, mode = _axis(f, "forward_axis"), _axis(f, "handle_axis"), "signed"
        if z is None or y is None:
            raise KeyError("forward_axis and handle_axis")
    elif row == ("open", "knob"):
        a = _axis(f, "rotation_axis")
        if a is None:
            raise KeyError("rotation_axis")
        z, y, mode = -a, -a, "perpendicular"
    elif row == ("click", "rod"):
        y, mode = _axis(f, "handle_axis", "forward_axis"), "axis"
        if y is None:
            z = -_mean_normal(gt.object_points, gt.object_normals, p1)
            y = _major_in_plane(gt.object_points, z)
        else:                                               # inward radial of the body
            centre = np.asarray(f.get("handle_axis_point", c_obj), dtype=np.float64)
            radial = _project_out(p1 - centre, y)
            z = -_unit(radial) if np.linalg.norm(radial) > 1e-4 else -_mean_normal(
                gt.object_points, gt.object_normals, p1)
    else:
        raise KeyError(f"no ground-truth rule for (kappa={kappa!r}, tau={tau!r})")
    if y is None:
        raise KeyError(f"an axis annotation for (kappa={kappa}, tau={tau})")
    if mode != "perpendicular":
        y = _project_out(y, z)
        if np.linalg.norm(y) < 1e-3:             # e.g. pliers: forward and handle axes agree
            raise KeyError(f"(kappa={kappa}, tau={tau}): the annotated y axis is parallel to z")
        y = _unit(y)
    return GroundTruthAxes(z=_unit(z), y=_unit(y), y_mode=mode)


def _angle_deg(a, b) -> float:
    return math.degrees(math.acos(float(np.clip(_unit(a) @ _unit(b), -1.0, 1.0))))


def axis_errors_deg(rot: np.ndarray, axes: GroundTruthAxes) -> tuple[float, float]:
    """(z error, y error) in degrees of a frame rot [3, 3] (columns x y z) against ground truth.

    y error: signed angle for "signed", angle to the nearer of +-y for "axis", deviation from
    90 degrees to the ground-truth axis for "perpendicular".
    """
    rot = np.asarray(rot, dtype=np.float64)
    z_err = _angle_deg(rot[:, 2], axes.z)
    y_angle = _angle_deg(rot[:, 1], axes.y)
    if axes.y_mode == "signed":
        y_err = y_angle
    elif axes.y_mode == "axis":
        y_err = min(y_angle, 180.0 - y_angle)
    else:
        y_err = abs(y_angle - 90.0)
    return z_err, y_err


def lsr_trial(kappa: str, tau: str, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray,
              rot: np.ndarray, gt: LsrGroundTruth, params: LsrParams = LsrParams()) -> LsrVerdict:
    """Score one trial: keypoints [3] each (m, world) and the frame rot [3, 3]."""
    p1 = np.asarray(p1, dtype=np.float64)
    dist = float(cKDTree(gt.part_points).query(p1)[0])
    axes = ground_truth_axes(kappa, tau, p1, gt)
    z_err, y_err = axis_errors_deg(rot, axes)
    depth2, depth3 = gt.penetration_m(p2), gt.penetration_m(p3)
    checks = {
        "p1_on_part": dist <= params.part_distance_m,
        "z_axis": z_err <= params.max_angle_deg,
        "y_axis": y_err <= params.max_angle_deg,
        "p2_outside": depth2 <= params.contact_tolerance_m,
        "p3_outside": depth3 <= params.contact_tolerance_m,
    }
    return LsrVerdict(success=all(checks.values()), checks=checks, p1_distance_m=dist,
                      z_error_deg=z_err, y_error_deg=y_err, p2_depth_m=depth2, p3_depth_m=depth3)


def lsr_table(trials: list[tuple[str, LsrVerdict]]) -> dict:
    """Per-intent and mean LSR of (kappa, verdict) pairs.

    Returns {"per_intent": {kappa: rate}, "mean": rate over all trials, "n": {kappa: count},
    "mean_of_intents": mean of the per-intent rates}.
    """
    per: dict[str, list[bool]] = {}
    for kappa, verdict in trials:
        per.setdefault(kappa, []).append(verdict.success)
    rates = {k: float(np.mean(v)) for k, v in per.items()}
    all_ok = [v.success for _, v in trials]
    return {"per_intent": rates, "n": {k: len(v) for k, v in per.items()},
            "mean": float(np.mean(all_ok)) if all_ok else float("nan"),
            "mean_of_intents": float(np.mean(list(rates.values()))) if rates else float("nan")}


# ---------- ground truth from the capture record and the object library ----------

def _hull_equations(vertices: np.ndarray) -> np.ndarray:
    return ConvexHull(vertices).equations


def _sample(mesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return np.asarray(points), np.asarray(mesh.face_normals[faces])


def ground_truth_from_capture(capture_record: dict, tool: str, g_a: str,
                              samples: int = 20000, seed: int = 0) -> LsrGroundTruth:
    """LSR ground truth of `tool` (its first instance) and part g_a in a capture record.

    Uses the record's world_from_object, scale and world-frame `frames`, and the object
    library's part meshes (visible surface) and collision pieces (solid).
    Raises KeyError when the tool or part is not in the record.
    """
    from stages.scene.geometry import geom_trimesh
    from stages.scene.objects import canonical_part_name, get_object

    entry = next((o for o in capture_record.get("objects", []) if o["name"] == tool), None)
    if entry is None:
        names = [o["name"] for o in capture_record.get("objects", [])]
        raise KeyError(f"tool {tool!r} not in the capture (objects: {names})")
    model = get_object(entry["name"])
    scale = entry.get("scale")
    if scale is not None and not np.allclose(scale, 1.0):
        model = model.scaled(scale)
    g_a = canonical_part_name(g_a)
    world_from_object = np.asarray(entry["world_from_object"], dtype=np.float64)
    rot, trans = world_from_object[:3, :3], world_from_object[:3, 3]

    def posed(mesh):
        mesh = mesh.copy()
        mesh.apply_transform(world_from_object)
        return mesh

    part_pts, part_nrm = _sample(posed(model.part_mesh(g_a)), samples, seed)
    whole = [posed(model.part_mesh(p)) for p in model.parts]
    import trimesh

    obj_pts, obj_nrm = _sample(trimesh.util.concatenate(whole), samples, seed + 1)
    hulls = [_hull_equations(np.asarray(geom_trimesh(g, sections=32).vertices) @ rot.T + trans)
             for g in model.geoms if g.role in ("collision", "both")]
    frames = {k: np.asarray(v, dtype=np.float64) for k, v in entry.get("frames", {}).items()}
    return LsrGroundTruth(part_points=part_pts, part_normals=part_nrm, object_points=obj_pts,
                          object_normals=obj_nrm, hulls=hulls, frames=frames)


def ground_truth_from_points(part_points: np.ndarray, part_normals: np.ndarray,
                             object_points: np.ndarray, object_normals: np.ndarray,
                             hull_vertices: list[np.ndarray], frames: dict) -> LsrGroundTruth:
    """LSR ground truth from explicit samples (world frame); hull_vertices: convex pieces."""
    return LsrGroundTruth(part_points=np.asarray(part_points, float),
                          part_normals=np.asarray(part_normals, float),
                          object_points=np.asarray(object_points, float),
                          object_normals=np.asarray(object_normals, float),
                          hulls=[_hull_equations(np.asarray(v, float)) for v in hull_vertices],
                          frames={k: np.asarray(v, float) for k, v in frames.items()})


# ---------- scoring a pipeline run, and the oracle-geometry evaluation ----------

BENCHMARK_TASKS: tuple[str, ...] = (
    "hold_knife", "hold_spray_bottle", "hold_drill", "hold_umbrella", "hold_hammer",
    "hold_pliers", "hold_bottle", "hold_flashlight", "press_drill", "press_spray_bottle",
    "open_valve", "open_bottle", "click_flashlight", "click_mouse")
"""The 14 task-tool combinations of the paper's localisation benchmark (KB task names)."""


def lsr_of_run(capture_record: dict, klp_record: dict, frame_record: dict,
               params: LsrParams = LsrParams()) -> LsrVerdict:
    """Score one pipeline run from its capture, klp and frame records (frame has p1, p2, p3, R).

    The ground truth uses the record's tool and g_a, i.e. the parse the run acted on; score
    the language parse separately (LRA).
    """
    gt = ground_truth_from_capture(capture_record, klp_record["tool"], klp_record["g_a"])
    return lsr_trial(frame_record["kappa"], frame_record["tau"],
                     *(np.asarray(frame_record[k], float) for k in ("p1", "p2", "p3")),
                     np.asarray(frame_record["R"], float), gt, params)


ABLATION_OVERRIDES: dict[str, tuple[str, ...]] = {
    "ours": (),
    "without_local_frame": ("frame.rule=gaussian_normal",),
    "without_hse": ("masks.features=baseline",),
}
"""`blada run --set` overrides of each Table II variant: the frame from the Gaussian normal at
p1 (as the published code does), and the GraspSplats feature recipe instead of HSE (masks and
splat rerun on baseline features)."""


def lsr_of_runs(runs: list[tuple[dict, dict, dict]], params: LsrParams = LsrParams()) -> dict:
    """LSR table of pipeline runs, each (capture record, klp record, frame record).

    Returns lsr_table(...) plus "trials": [{tool, g_a, kappa, tau, success, checks, errors}].
    A run whose tool or part is not in its capture counts as a failure (reason in "error").
    """
    trials, rows = [], []
    for capture_record, klp_record, frame_record in runs:
        row = {k: klp_record.get(k) for k in ("tool", "g_a", "kappa", "tau")}
        try:
            verdict = lsr_of_run(capture_record, klp_record, frame_record, params)
        except KeyError as exc:
            verdict = LsrVerdict(False, {"ground_truth": False}, float("inf"), 180.0, 180.0)
            row["error"] = str(exc)
        trials.append((klp_record["kappa"], verdict))
        row.update(success=verdict.success, checks=verdict.checks,
                   z_error_deg=verdict.z_error_deg, y_error_deg=verdict.y_error_deg,
                   p1_distance_m=verdict.p1_distance_m, p2_depth_m=verdict.p2_depth_m,
                   p3_depth_m=verdict.p3_depth_m)
        rows.append(row)
    return {**lsr_table(trials), "trials": rows}


def _yaw(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def oracle_surface_samples(tool: str, world_from_object: np.ndarray, g_a: str,
                           area_per_point_m2: float = 1e-5, noise_m: float = 5e-4,
                           seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ORACLE (ablation only): Gaussian-like samples of a posed tool's visible mesh surface.

    Returns points [N, 3] (m, world; one per area_per_point_m2, none within 3 mm of the table),
    outward normals [N, 3] and a bool mask [N] of the g_a part. Stands in for a perfect query
    so that the frame rules and templates are scored alone.
    """
    import trimesh

    from stages.scene.objects import canonical_part_name, get_object

    model = get_object(tool)
    g_a = canonical_part_name(g_a)
    pts, nrm, lab = [], [], []
    for k, part in enumerate(model.parts):
        mesh = model.part_mesh(part).copy()
        mesh.apply_transform(world_from_object)
        count = max(200, int(mesh.area / area_per_point_m2))
        p, faces = trimesh.sample.sample_surface(mesh, count, seed=seed + k)
        pts.append(np.asarray(p))
        nrm.append(np.asarray(mesh.face_normals[faces]))
        lab.append(np.full(len(p), part == g_a))
    points, normals, part_mask = np.vstack(pts), np.vstack(nrm), np.concatenate(lab)
    keep = points[:, 2] > 0.003
    rng = np.random.default_rng(seed)
    points = points[keep] + rng.normal(0.0, noise_m, (int(keep.sum()), 3))
    return points, normals[keep], part_mask[keep]


def oracle_geometry_trial(task: str, frame_rule: str = "task_topology", yaw_rad: float = 0.5,
                          seed: int = 0, params: LsrParams = LsrParams(),
                          geometry: dict | None = None, pose: str | None = None) -> LsrVerdict:
    """ORACLE (ablation only): LSR of one KB task with a perfect query (oracle_surface_samples).

    The tool rests in `pose` (default: "upright" where it has one, else its first), turned by
    yaw_rad;
    g_a, tau, g_t, g_r come from the knowledge base entry; the template from stages.hand,
    turned clear of the tool's points as the frame stage turns it (FrameParams defaults).
    frame_rule: "task_topology" (ours) or "gaussian_normal" (without local frame: z from the
    surface normal at p1, y from the table x axis).
    geometry: if a dict is given, it receives the points, part mask, keypoints and frame.
    """
    from stages.frame import FrameParams
    from stages.geometry.keypoints import HandTemplate
    from stages.geometry.local_frame import local_frame, table_tangent
    from stages.hand import hand_template
    from stages.language.knowledge import load_kb
    from stages.scene.annotations import frames_in_world
    from stages.scene.objects import get_object

    entry = load_kb().entries[task]
    model = get_object(entry.tool)
    if pose is None:
        pose = "upright" if "upright" in model.rest_poses else next(iter(model.rest_poses))
    rot = _yaw(yaw_rad) @ np.asarray(model.rest_poses[pose])
    world_from_object = np.eye(4)
    world_from_object[:3, :3] = rot
    world_from_object[:3, 3] = [0.05, 0.0, model.resting_height(rot)]
    record = {"objects": [{"name": entry.tool, "world_from_object": world_from_object.tolist(),
                           "frames": frames_in_world(model, world_from_object)}]}
    gt = ground_truth_from_capture(record, entry.tool, entry.g_a, seed=seed)
    points, normals, part = oracle_surface_samples(entry.tool, world_from_object, entry.g_a,
                                                   seed=seed)
    part_points = points[part]
    centre = part_points.mean(axis=0)
    i = int(np.argmin(np.linalg.norm(part_points - centre, axis=1)))
    p1 = part_points[i]
    if frame_rule == "task_topology":
        fitted = local_frame(entry.kappa, entry.tau, points, part_points, p1)
        frame, p1 = fitted.world_from_local, fitted.p1
    else:
        z = normals[part][i]
        z = -z if z @ (points.mean(axis=0) - p1) < 0 else z     # into the tool, as normal_frame
        y = table_tangent(z)
        frame = np.column_stack([np.cross(y, z), y, z])
    template = HandTemplate.from_mapping(hand_template(entry.g_t, entry.g_r))
    # the frame stage's clearance turn, so that the oracle checks the frames the stage builds
    cleared = FrameParams().clear(p1, frame, template, points)
    frame, p2, p3 = cleared["rot"], cleared["p2"], cleared["p3"]
    if geometry is not None:
        geometry.update(points=points, part=part, p1=p1, p2=p2, p3=p3, frame=frame)
    return lsr_trial(entry.kappa, entry.tau, p1, p2, p3, frame, gt, params)


def oracle_geometry_table(frame_rule: str = "task_topology",
                          yaws_rad: tuple[float, ...] = (0.5, 2.1, -1.2)) -> dict:
    """ORACLE (ablation only): per-task verdicts and the LSR table over every rest pose of
    each tool and several yaws."""
    from stages.language.knowledge import load_kb
    from stages.scene.objects import get_object

    trials, rows = [], []
    for task in BENCHMARK_TASKS:
        for pose in get_object(load_kb().entries[task].tool).rest_poses:
            for k, yaw in enumerate(yaws_rad):
                verdict = oracle_geometry_trial(task, frame_rule, yaw, seed=k, pose=pose)
                trials.append((task.split("_")[0], verdict))
                rows.append(_row(task, pose, yaw, verdict))
    return {"frame_rule": frame_rule, "table": lsr_table(trials), "trials": rows}


def _row(task: str, pose: str, yaw: float, verdict: LsrVerdict) -> dict:
    return {"task": task, "pose": pose, "yaw_rad": yaw, "success": verdict.success,
            "failed": [c for c, ok in verdict.checks.items() if not ok],
            "z_error_deg": round(verdict.z_error_deg, 1),
            "y_error_deg": round(verdict.y_error_deg, 1),
            "p1_distance_mm": round(1000 * verdict.p1_distance_m, 1),
            "p2_depth_mm": round(1000 * verdict.p2_depth_m, 1),
            "p3_depth_mm": round(1000 * verdict.p3_depth_m, 1)}


def oracle_sheet_png(yaw_rad: float = 0.5) -> bytes:
    """ORACLE (ablation only): one 3D panel per benchmark task (ours), as PNG bytes."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stages.geometry.picture import draw_localisation

    fig = plt.figure(figsize=(16, 9), dpi=90)
    for k, task in enumerate(BENCHMARK_TASKS):
        geo: dict = {}
        verdict = oracle_geometry_trial(task, yaw_rad=yaw_rad, geometry=geo)
        ax = fig.add_subplot(3, 5, k + 1, projection="3d")
        failed = ",".join(c for c, ok in verdict.checks.items() if not ok) or "ok"
        draw_localisation(ax, geo["points"], geo["points"][geo["part"]], geo["p1"], geo["p2"],
                          geo["p3"], geo["frame"], title=f"{task}: {failed}")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


if __name__ == "__main__":  # python -m stages.metrics.lsr [SHEET.png]: oracle-geometry table
    import json
    import sys

    print(json.dumps({rule: oracle_geometry_table(rule)
                      for rule in ("task_topology", "gaussian_normal")}, indent=1))
    if len(sys.argv) > 1:
        with open(sys.argv[1], "wb") as fh:
            fh.write(oracle_sheet_png())
    sys.exit(0)
