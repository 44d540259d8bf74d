"""The sfm stage: camera poses, intrinsics and sparse points in the metric table frame.

mode colmap: pycolmap SfM on the capture's images, metric scale from the sensor depth (or the
capture's camera positions), then the table frame from a RANSAC plane, with yaw and in-plane
origin fitted to the capture's camera positions when it has them (robot world = table frame).
mode given: the capture's poses are used as they are and only points are triangulated.
Heavy code: stages/reconstruction/.
"""
from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.api import Artifact, Output, StageInputError, stage
from stages.reconstruction import colmap, scale as scaling, table
from stages.reconstruction.colmap_text import colmap_text_model


@dataclass(frozen=True)
class SfmParams:
    """Config section `sfm`."""

    mode: Literal["colmap", "given"] = "colmap"
    """colmap: estimate poses with pycolmap; given: use the capture's poses (robot forward
    kinematics or ground truth) and only triangulate points."""
    matcher: Literal["auto", "exhaustive", "sequential"] = "auto"
    """Image pairs to match: all, ring neighbours (with loop closure), or auto (exhaustive up
    to exhaustive_max_views views)."""
    exhaustive_max_views: int = 32
    """auto matcher: exhaustive matching up to this many views, sequential above."""
    sequential_overlap: int = 8
    """Sequential matcher: neighbours matched per image along the ring."""
    mapper: Literal["incremental", "global"] = "incremental"
    """COLMAP incremental mapping or global (GLOMAP-style) mapping."""
    intrinsics: Literal["auto", "known", "self_calibrate"] = "auto"
    """known: the capture's K, fixed (PINHOLE); self_calibrate: COLMAP estimates one shared
    camera (SIMPLE_RADIAL; K keeps its pinhole part); auto: known unless the capture says its
    K is assumed (record intrinsics_source "assumed_...")."""
    min_registered_fraction: float = 0.8
    """Fewest registered views (fraction of all) for the model to be published."""
    sift_peak_threshold: float = 0.0066667
    """SIFT peak threshold (COLMAP default 0.02/3); lower it for weak texture."""
    low_texture_retry: bool = True
    """When too few views register, run once more with a third of sift_peak_threshold (more
    keypoints on weak texture); the record says which threshold the model came from."""
    max_features: int = 8192
    """Most SIFT features per image."""
    scale_source: Literal["auto", "depth", "poses"] = "auto"
    """Metric scale from sensor depth (median depth ratio) or from the capture's camera
    positions (Sim(3)); auto: depth when the capture has it, else poses."""
    align_to_poses: bool = True
    """With capture poses (record has_poses): fit the table frame's yaw and in-plane origin to
    them, so that the table frame is the robot world. Without: a fixed convention
    (stages/reconstruction/table.py)."""
    plane_threshold_m: float = 0.004
    """RANSAC inlier distance of the table plane, metres."""
    n_threads: int = 2
    """CPU threads for feature extraction and matching (mapping is single-threaded, for
    reproducible output)."""
    exact_matching: bool = True
    """Exact nearest-neighbour SIFT matching: the same matches on every run. False: COLMAP's
    approximate index, faster on large captures, whose matches vary slightly from run to run
    on more than one thread (docs/benchmarks/sfm.md)."""
    seed: int = 0
    """Seed of COLMAP's and open3d's random generators."""


def _colmap_options(params: SfmParams) -> colmap.ColmapOptions:
    return colmap.ColmapOptions(
        matcher=params.matcher, exhaustive_max_views=params.exhaustive_max_views,
        sequential_overlap=params.sequential_overlap, mapper=params.mapper,
        sift_peak_threshold=params.sift_peak_threshold, max_features=params.max_features,
        n_threads=params.n_threads, exact_matching=params.exact_matching,
        seed=params.seed)


def _metric_scale(model: colmap.SfmModel, depth: np.ndarray | None,
                  given_cam_from_world: np.ndarray | None, source: str) -> tuple[float, str]:
    if source == "auto":
        source = "depth" if depth is not None else "poses"
    if source == "depth":
        if depth is None:
            raise StageInputError("sfm: scale_source is depth but the capture has no depth; "
                                  "set sfm.scale_source: poses or capture depth")
        try:
            return scaling.scale_from_depth(model, depth)[0], "depth"
        except ValueError as exc:
            raise StageInputError(f"sfm: cannot take the metric scale from depth ({exc}); "
                                  f"check the depth maps or set sfm.scale_source: poses"
                                  ) from exc
    if given_cam_from_world is None:
        raise StageInputError("sfm: no metric scale: the capture has neither depth nor camera "
                              "poses; provide one of them or set sfm.mode: given")
    reg = model.registered
    given_from_sfm = scaling.umeyama_sim3(scaling.camera_centres(model.cam_from_world[reg]),
                                          scaling.camera_centres(given_cam_from_world[reg]))
    return scaling.sim3_scale(given_from_sfm), "poses"


def _use_known_intrinsics(record: dict, params: SfmParams) -> bool:
    if params.intrinsics == "auto":
        return not str(record.get("intrinsics_source", "")).startswith("assumed")
    return params.intrinsics == "known"


def _too_few_registered(model: colmap.SfmModel, params: SfmParams) -> bool:
    return model.n_registered < params.min_registered_fraction * len(model.registered)


def _check_registration(model: colmap.SfmModel, params: SfmParams, peak_threshold: float
                        ) -> None:
    total = len(model.registered)
    if _too_few_registered(model, params):
        raise StageInputError(
            f"sfm: registered {model.n_registered}/{total} images (need "
            f"{params.min_registered_fraction:.0%}; {model.matched_pairs} image pairs with >= "
            f"{colmap.MIN_PAIR_INLIERS} inliers, {model.models} models, SIFT peak threshold "
            f"{peak_threshold:.5f}); add texture to the scene, capture with more overlap, or "
            f"set sfm.mode: given")


MAX_POSE_FRAME_TILT_DEG = 2.0
"""Capture poses whose world z is further than this from the table normal are not in a
table frame (e.g. a real capture's own COLMAP model): the convention is used instead."""


def _tilt_deg(normal: np.ndarray) -> float:
    """Angle between a unit normal and +z, degrees."""
    return float(np.degrees(np.arccos(np.clip(normal[2], -1.0, 1.0))))


def _table_frame(points_metric: np.ndarray, cams_metric: np.ndarray,
                 given_cam_from_world: np.ndarray | None, registered: np.ndarray,
                 params: SfmParams) -> tuple[np.ndarray, table.TablePlane, dict]:
    """table_from_metric [4,4], the plane, and record entries saying how it was chosen."""
    centres = scaling.camera_centres(cams_metric[registered])
    if len(points_metric) < 50:
        raise StageInputError(f"sfm: only {len(points_metric)} sparse points, too few for the "
                              f"table plane; add texture to the table or set sfm.mode: given")
    plane = table.fit_table_plane(points_metric, centres, params.plane_threshold_m,
                                  seed=params.seed)
    info: dict = {"plane_inlier_fraction": float(plane.inliers.mean())}
    if given_cam_from_world is not None and params.align_to_poses:
        given_centres = scaling.camera_centres(given_cam_from_world[registered])
        given_from_metric = scaling.umeyama_sim3(centres, given_centres)
        R = given_from_metric[:3, :3] / scaling.sim3_scale(given_from_metric)
        info["capture_pose_frame_tilt_deg"] = _tilt_deg(R @ plane.normal)
        if info["capture_pose_frame_tilt_deg"] <= MAX_POSE_FRAME_TILT_DEG:
            info["frame"] = "fitted_to_capture_poses"
            return (table.table_from_world_fitted_to_positions(plane, centres, given_centres),
                    plane, info)
        print(f"sfm: capture poses are not in a z-up table frame (tilt "
              f"{info['capture_pose_frame_tilt_deg']:.1f} deg); using the convention",
              file=sys.stderr)
    info["frame"] = "convention"
    return table.table_from_world_by_convention(plane, cams_metric[registered]), plane, info


def _given_frame_check(points: np.ndarray, cam_from_world: np.ndarray, params: SfmParams
                       ) -> dict:
    """Mode given: how level the capture's world is (a diagnostic; nothing is moved)."""
    if len(points) < 50:
        return {}
    plane = table.fit_table_plane(points, scaling.camera_centres(cam_from_world),
                                  params.plane_threshold_m, seed=params.seed)
    return {"plane_inlier_fraction": float(plane.inliers.mean()),
            "plane_tilt_deg": _tilt_deg(plane.normal),
            "plane_height_m": float(plane.offset / max(plane.normal[2], 1e-9))}


@stage(inputs=("capture",), params=SfmParams, outputs=("arrays", "record", "files"))
def sfm(capture: Artifact, params: SfmParams) -> Output:
    import pycolmap

    pycolmap.logging.minloglevel = 2  # COLMAP's INFO/WARNING chatter is not our log
    rgb = np.asarray(capture.arrays["rgb"])
    K = np.asarray(capture.arrays["K"], np.float64)
    record = capture.record
    depth = np.asarray(capture.arrays["depth"]) if record.get("has_depth", True) else None
    given = (np.asarray(capture.arrays["cam_from_world"], np.float64)
             if record.get("has_poses") else None)
    views, height, width = rgb.shape[:3]
    opts = _colmap_options(params)
    print(f"sfm: {params.mode} on {views} views {width}x{height}", file=sys.stderr)
    extra: dict = {}
    if params.mode == "given":
        if given is None:
            raise StageInputError("sfm: mode given needs capture poses (record has_poses is "
                                  "false); set sfm.mode: colmap")
        model = colmap.triangulate_known_poses(rgb, K, given, opts)
        table_from_sfm = np.eye(4)
        metric_scale, cams, points = 1.0, model.cam_from_world, model.points
        extra.update(scale_source="given", frame="given",
                     **_given_frame_check(points, cams, params))
    else:
        known_K = K if _use_known_intrinsics(record, params) else None
        model = colmap.run_colmap(rgb, known_K, opts)
        if _too_few_registered(model, params) and params.low_texture_retry:
            print(f"sfm: registered {model.n_registered}/{views}; retrying with SIFT peak "
                  f"threshold {opts.sift_peak_threshold / 3:.5f}", file=sys.stderr)
            opts = dataclasses.replace(opts, sift_peak_threshold=opts.sift_peak_threshold / 3)
            model = colmap.run_colmap(rgb, known_K, opts)
        _check_registration(model, params, opts.sift_peak_threshold)
        extra["sift_peak_threshold"] = opts.sift_peak_threshold
        metric_scale, source = _metric_scale(model, depth, given, params.scale_source)
        metric_from_sfm = np.diag([metric_scale] * 3 + [1.0])
        cams_metric = scaling.transform_cameras(model.cam_from_world, metric_from_sfm)
        points_metric = scaling.transform_points(model.points, metric_from_sfm)
        table_from_metric, _, frame_info = _table_frame(points_metric, cams_metric, given,
                                                        model.registered, params)
        table_from_sfm = table_from_metric @ metric_from_sfm
        cams = scaling.transform_cameras(model.cam_from_world, table_from_sfm)
        cams[~model.registered] = np.nan  # an unregistered view has no pose: never use one
        points = scaling.transform_points(model.points, table_from_sfm)
        extra.update(scale_source=source, intrinsics="known" if _use_known_intrinsics(
            record, params) else "self_calibrated", **frame_info)
    files = colmap_text_model(
        cams, model.K, model.registered, width, height, points, model.colors,
        model.point_errors_px, model.obs_point, model.obs_image, model.obs_xy,
        [colmap._image_name(i) for i in range(views)])
    record_out = {
        "mode": params.mode, "scale": float(metric_scale),
        "registered": model.n_registered, "total": views,
        "mean_reprojection_error_px": float(model.mean_reprojection_error_px),
        "table_from_sfm": table_from_sfm.tolist(), "points": int(len(points)),
        "matched_pairs": model.matched_pairs, "models": model.models, **extra}
    print(f"sfm: registered {model.n_registered}/{views}, {len(points)} points, "
          f"{model.mean_reprojection_error_px:.3f} px, scale {metric_scale:.5f}",
          file=sys.stderr)
    return Output(
        arrays={"cam_from_world": cams, "K": model.K, "points": points,
                "colors": model.colors, "registered": model.registered},
        record=record_out, files={f"colmap/{name}": data for name, data in files.items()})
