"""Run pycolmap 4 on the CPU on a set of in-memory images.

The images are written to a temporary folder as PNG (lossless), features go into a temporary
SQLite database, and the result comes back as plain numpy arrays (`SfmModel`) in COLMAP's own
frame and arbitrary scale. Intrinsics are fixed PINHOLE when given, self-calibrated otherwise.
"""
from __future__ import annotations

import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

MIN_PAIR_INLIERS = 15
"""A pair counts as matched with at least this many verified inliers: pycolmap stores every
tried pair as a two-view geometry, so its own count of verified pairs says little."""


@dataclass(frozen=True)
class ColmapOptions:
    """How pycolmap is run."""

    matcher: Literal["exhaustive", "sequential", "auto"] = "auto"
    """Pair selection: all pairs, neighbours in capture order with loop closure around the
    ring, or auto (exhaustive up to `exhaustive_max_views` views, sequential above)."""
    exhaustive_max_views: int = 32
    """Largest view count for which auto picks exhaustive matching."""
    sequential_overlap: int = 8
    """Sequential matching: each image is matched to this many following images (in ring
    order, wrapping around, so the ring closes)."""
    mapper: Literal["incremental", "global"] = "incremental"
    """COLMAP incremental mapping or GLOMAP-style global mapping."""
    sift_peak_threshold: float = 0.0066667
    """SIFT detector peak threshold (COLMAP default 0.02/3); lower finds more keypoints on
    weak texture."""
    max_features: int = 8192
    """Most SIFT features per image."""
    n_threads: int = 2
    """CPU threads for extraction and matching. Mapping runs single-threaded, so that the
    model is the same from run to run."""
    exact_matching: bool = True
    """Exact (brute-force) nearest descriptors in matching. COLMAP's default approximate
    index search returns slightly different matches from run to run when matching runs on
    more than one thread; exact search gives the same matches every time."""
    seed: int = 0
    """Seed of COLMAP's random number generators (RANSAC, mapping)."""


@dataclass
class SfmModel:
    """A reconstruction in COLMAP's frame (arbitrary scale) as arrays.

    V images, P points, M observations (a point seen in an image).
    """

    cam_from_world: np.ndarray  # [V,4,4] float64; identity where not registered
    K: np.ndarray  # [V,3,3] float64, pixels, pixel centres at +0.5 (COLMAP)
    registered: np.ndarray  # [V] bool
    points: np.ndarray  # [P,3] float64
    colors: np.ndarray  # [P,3] uint8
    point_errors_px: np.ndarray  # [P] float64 mean reprojection error of each point
    obs_point: np.ndarray  # [M] int64 index into points
    obs_image: np.ndarray  # [M] int64 index into images
    obs_xy: np.ndarray  # [M,2] float64 pixel coordinates (COLMAP convention)
    mean_reprojection_error_px: float
    matched_pairs: int  # image pairs with >= MIN_PAIR_INLIERS verified inliers
    models: int  # number of separate models the mapper produced

    @property
    def n_registered(self) -> int:
        return int(self.registered.sum())


def _image_name(i: int) -> str:
    return f"view_{i:04d}.png"


def _write_images(rgb: np.ndarray, image_dir: Path) -> list[str]:
    import cv2

    names = []
    for i, image in enumerate(rgb):
        names.append(_image_name(i))
        cv2.imwrite(str(image_dir / names[-1]), np.ascontiguousarray(image[..., ::-1]))
    return names


def _extract(db: Path, image_dir: Path, names: list[str], K: np.ndarray | None,
             opts: ColmapOptions) -> None:
    import pycolmap

    reader = pycolmap.ImageReaderOptions()
    if K is not None:
        if not np.allclose(K, K[0]):
            camera_mode = pycolmap.CameraMode.PER_IMAGE
        else:
            camera_mode = pycolmap.CameraMode.SINGLE
        reader.camera_model = "PINHOLE"
        k = K[0]
        fx_fy_cx_cy = (k[0, 0], k[1, 1], k[0, 2], k[1, 2])
        reader.camera_params = ",".join(repr(float(v)) for v in fx_fy_cx_cy)
    else:
        camera_mode = pycolmap.CameraMode.SINGLE
        reader.camera_model = "SIMPLE_RADIAL"
    # Images go into the database first, one by one: extract_features then reuses their ids.
    # Left to itself, it numbers images in the order its threads finish, which changes the
    # mapper's choices (and the model) from run to run.
    pycolmap.Database.open(str(db)).close()
    pycolmap.import_images(db, image_dir, camera_mode=camera_mode, image_names=names,
                           options=reader)
    if K is not None and camera_mode == pycolmap.CameraMode.PER_IMAGE:
        _set_per_image_intrinsics(db, names, K)
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.num_threads = opts.n_threads
    extraction.sift.peak_threshold = opts.sift_peak_threshold
    extraction.sift.max_num_features = opts.max_features
    pycolmap.extract_features(db, image_dir, image_names=names, camera_mode=camera_mode,
                              reader_options=reader, extraction_options=extraction,
                              device=pycolmap.Device.cpu)


def _set_per_image_intrinsics(db_path: Path, names: list[str], K: np.ndarray) -> None:
    import pycolmap

    db = pycolmap.Database.open(str(db_path))
    try:
        for i, name in enumerate(names):
            image = db.read_image_with_name(name)
            camera = db.read_camera(image.camera_id)
            camera.params = [K[i, 0, 0], K[i, 1, 1], K[i, 0, 2], K[i, 1, 2]]
            db.update_camera(camera)
    finally:
        db.close()


def _match(db: Path, views: int, opts: ColmapOptions) -> None:
    import pycolmap

    matching = pycolmap.FeatureMatchingOptions()
    matching.num_threads = opts.n_threads
    matching.sift.cpu_brute_force_matcher = opts.exact_matching
    verification = pycolmap.TwoViewGeometryOptions()
    verification.ransac.random_seed = opts.seed
    matcher = opts.matcher
    if matcher == "auto":
        matcher = "exhaustive" if views <= opts.exhaustive_max_views else "sequential"
    if matcher == "exhaustive":
        pycolmap.match_exhaustive(db, matching_options=matching,
                                  verification_options=verification,
                                  device=pycolmap.Device.cpu)
    else:
        pairing = pycolmap.SequentialPairingOptions()
        pairing.overlap = opts.sequential_overlap
        pairing.quadratic_overlap = False
        pairing.num_threads = opts.n_threads
        pycolmap.match_sequential(db, matching_options=matching, pairing_options=pairing,
                                  verification_options=verification,
                                  device=pycolmap.Device.cpu)
        _match_ring_closure(db, views, opts, matching, verification)


def ring_closure_pairs(views: int, overlap: int) -> list[tuple[int, int]]:
    """Pairs (i, j) that sequential matching misses on a closed ring: i within `overlap`
    of the end, j = (i + k) mod views wrapped past the end, 1 <= k <= overlap."""
    k_max = min(overlap, views - 1)
    return sorted({(i, (i + k) % views) for i in range(max(0, views - k_max), views)
                   for k in range(1, k_max + 1) if i + k >= views and (i + k) % views != i})


def _match_ring_closure(db: Path, views: int, opts: ColmapOptions, matching, verification
                        ) -> None:
    """Close the ring: match the last `overlap` images to the first ones (capture order is
    assumed to go around the scene). COLMAP's own loop detection needs a vocabulary tree file,
    which we cannot download."""
    import pycolmap

    names = [_image_name(i) for i in range(views)]
    pairs = [(names[a], names[b]) for a, b in ring_closure_pairs(views, opts.sequential_overlap)]
    if not pairs:
        return
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
        f.write("".join(f"{a} {b}\n" for a, b in pairs))
        pair_file = f.name
    try:
        pairing = pycolmap.ImportedPairingOptions()
        pairing.match_list_path = pair_file
        pycolmap.match_image_pairs(db, matching_options=matching, pairing_options=pairing,
                                   verification_options=verification,
                                   device=pycolmap.Device.cpu)
    finally:
        Path(pair_file).unlink()


def count_matched_pairs(db_path: Path, min_inliers: int = MIN_PAIR_INLIERS) -> int:
    """Image pairs in the database with at least `min_inliers` verified inlier matches."""
    import pycolmap

    db = pycolmap.Database.open(str(db_path))
    try:
        pair_ids, geometries = db.read_two_view_geometries()
        return int(sum(len(g.inlier_matches) >= min_inliers for g in geometries))
    finally:
        db.close()


def _map(db: Path, image_dir: Path, out: Path, fixed_intrinsics: bool, opts: ColmapOptions
         ) -> dict:
    import pycolmap

    if opts.mapper == "incremental":
        options = pycolmap.IncrementalPipelineOptions()
        options.num_threads = 1
        options.random_seed = opts.seed
        options.mapper.random_seed = opts.seed
        options.mapper.num_threads = 1
        options.triangulation.random_seed = opts.seed
        options.min_model_size = 3
        if fixed_intrinsics:
            options.ba_refine_focal_length = False
            options.ba_refine_principal_point = False
            options.ba_refine_extra_params = False
            options.mapper.abs_pose_refine_focal_length = False
            options.mapper.abs_pose_refine_extra_params = False
        return pycolmap.incremental_mapping(db, image_dir, out, options=options)
    options = pycolmap.GlobalPipelineOptions()
    options.num_threads = 1
    options.random_seed = opts.seed
    options.mapper.num_threads = 1
    options.mapper.random_seed = opts.seed
    if fixed_intrinsics:
        options.mapper.bundle_adjustment.refine_focal_length = False
        options.mapper.bundle_adjustment.refine_principal_point = False
        options.mapper.bundle_adjustment.refine_extra_params = False
    return pycolmap.global_mapping(db, image_dir, out, options=options)


def reconstruction_to_model(rec, names: list[str], matched_pairs: int, models: int
                            ) -> SfmModel:
    """Convert a pycolmap Reconstruction to arrays indexed like `names`."""
    views = len(names)
    cam_from_world = np.repeat(np.eye(4)[None], views, 0)
    K = np.repeat(np.eye(3)[None], views, 0)
    registered = np.zeros(views, bool)
    index_of_id = {}
    by_name = {name: i for i, name in enumerate(names)}
    for image_id, image in rec.images.items():
        i = by_name[image.name]
        index_of_id[image_id] = i
        K[i] = image.camera.calibration_matrix()
        if image.has_pose:
            registered[i] = True
            cam_from_world[i, :3, :] = image.cam_from_world().matrix()
    point_ids = sorted(rec.points3D)
    points = np.zeros((len(point_ids), 3))
    colors = np.zeros((len(point_ids), 3), np.uint8)
    errors = np.zeros(len(point_ids))
    obs_point, obs_image, obs_xy = [], [], []
    for p, pid in enumerate(point_ids):
        point = rec.points3D[pid]
        points[p], colors[p], errors[p] = point.xyz, point.color, point.error
        for element in point.track.elements:
            image = rec.images[element.image_id]
            obs_point.append(p)
            obs_image.append(index_of_id[element.image_id])
            obs_xy.append(image.points2D[element.point2D_idx].xy)
    return SfmModel(
        cam_from_world=cam_from_world, K=K, registered=registered, points=points,
        colors=colors, point_errors_px=errors,
        obs_point=np.asarray(obs_point, np.int64), obs_image=np.asarray(obs_image, np.int64),
        obs_xy=np.asarray(obs_xy, np.float64).reshape(-1, 2),
        mean_reprojection_error_px=float(rec.compute_mean_reprojection_error()),
        matched_pairs=matched_pairs, models=models)


def _empty_model(views: int, K: np.ndarray | None, matched_pairs: int) -> SfmModel:
    return SfmModel(
        cam_from_world=np.repeat(np.eye(4)[None], views, 0),
        K=np.asarray(K, np.float64) if K is not None else np.repeat(np.eye(3)[None], views, 0),
        registered=np.zeros(views, bool), points=np.zeros((0, 3)),
        colors=np.zeros((0, 3), np.uint8), point_errors_px=np.zeros(0),
        obs_point=np.zeros(0, np.int64), obs_image=np.zeros(0, np.int64),
        obs_xy=np.zeros((0, 2)), mean_reprojection_error_px=float("nan"),
        matched_pairs=matched_pairs, models=0)


def _progress(last_phase: str):
    """A phase-level progress bar on stderr (pycolmap's calls do not report inside):
    extract, match, then last_phase."""
    from tqdm import tqdm

    bar = tqdm(total=3, desc="sfm", unit="phase", file=sys.stderr, disable=None,
               postfix={"phase": "extract"}, bar_format="{desc}: {n}/{total} {postfix}")
    bar.last_phase = last_phase
    return bar


def _features_and_matches(tmp: Path, rgb: np.ndarray, K: np.ndarray | None,
                          opts: ColmapOptions, bar) -> tuple[Path, Path, list[str], int]:
    """Write images, extract and match; returns (database, image folder, names, pairs)."""
    import pycolmap

    pycolmap.set_random_seed(opts.seed)
    image_dir, db = tmp / "images", tmp / "database.db"
    image_dir.mkdir()
    names = _write_images(rgb, image_dir)
    _extract(db, image_dir, names, K, opts)
    bar.set_postfix(phase="match")
    bar.update()
    _match(db, len(rgb), opts)
    bar.set_postfix(phase=bar.last_phase)
    bar.update()
    return db, image_dir, names, count_matched_pairs(db)


def run_colmap(rgb: np.ndarray, K: np.ndarray | None, opts: ColmapOptions = ColmapOptions()
               ) -> SfmModel:
    """Estimate camera poses and sparse points from images.

    rgb: uint8 [V,H,W,3]. K: [V,3,3] known intrinsics (pixels, pixel centres at +0.5) or
    None to self-calibrate one shared camera. Returns the largest model the mapper built
    (possibly covering only some views; the caller decides what is acceptable).
    """
    with tempfile.TemporaryDirectory(prefix="blada_sfm_") as tmp, _progress("map") as bar:
        tmp = Path(tmp)
        db, image_dir, names, matched_pairs = _features_and_matches(tmp, rgb, K, opts, bar)
        out = tmp / "sparse"
        out.mkdir()
        recs = _map(db, image_dir, out, K is not None, opts) if matched_pairs else {}
        bar.update()
        if not recs:
            return _empty_model(len(rgb), K, matched_pairs)
        best = max(recs.values(), key=lambda r: (r.num_reg_images(), r.num_points3D()))
        return reconstruction_to_model(best, names, matched_pairs, len(recs))


def triangulate_known_poses(rgb: np.ndarray, K: np.ndarray, cam_from_world: np.ndarray,
                            opts: ColmapOptions = ColmapOptions()) -> SfmModel:
    """Sparse points from SIFT matches with the cameras held at given poses.

    rgb uint8 [V,H,W,3]; K [V,3,3]; cam_from_world [V,4,4] (any unit, returned unchanged).
    Uses pycolmap.triangulate_points on a reconstruction built from the database's rigs,
    cameras, frames and images with the given poses.
    """
    import pycolmap

    with tempfile.TemporaryDirectory(prefix="blada_sfm_") as tmp, _progress("triangulate") as bar:
        tmp = Path(tmp)
        db, image_dir, names, matched_pairs = _features_and_matches(tmp, rgb, K, opts, bar)
        rec = pycolmap.Reconstruction()
        database = pycolmap.Database.open(str(db))
        try:
            for camera in database.read_all_cameras():  # cameras before rigs (COLMAP check)
                rec.add_camera(camera)
            for rig in database.read_all_rigs():
                rec.add_rig(rig)
            for frame in database.read_all_frames():
                rec.add_frame(frame)
            images = database.read_all_images()
            for image in images:
                rec.add_image(image)
        finally:
            database.close()
        for image in images:
            i = names.index(image.name)
            rec.frame(image.frame_id).rig_from_world = pycolmap.Rigid3d(
                np.ascontiguousarray(cam_from_world[i, :3, :], np.float64))
            rec.register_frame(image.frame_id)
        out = tmp / "sparse"
        out.mkdir()
        options = pycolmap.IncrementalPipelineOptions()
        options.num_threads = 1
        options.random_seed = opts.seed
        options.triangulation.random_seed = opts.seed
        rec = pycolmap.triangulate_points(rec, db, image_dir, out, options=options)
        bar.update()
        model = reconstruction_to_model(rec, names, matched_pairs, 1)
    model.cam_from_world = np.array(cam_from_world, np.float64, copy=True)
    model.K = np.array(K, np.float64, copy=True)
    model.registered = np.ones(len(rgb), bool)
    return model
