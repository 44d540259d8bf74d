"""Benchmark of the sfm stage: pose, scale and table-frame accuracy against ground truth.

    .venv/bin/python bench/bench_sfm.py [--out docs/benchmarks/sfm.md] [--only NAME ...]

Cases: every benchmark scene in configs/scenes/ rendered by the capture stage (when
stages/capture.py exists), plus the SfM test tabletop (tests/reconstruction/tabletop.py) in
several settings. The stage runs with has_poses false, so nothing it outputs has seen the
ground truth; errors are measured after a Sim(3) alignment (Umeyama on camera centres) of
the estimate to the truth. Scale error: the scale of that alignment (1 = the stage's metric
scale is exact). Table tilt: angle between the estimated table normal and the true z.
"""
from __future__ import annotations

import argparse
import io
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pipeline.api import Artifact, StageInputError  # noqa: E402
from stages.reconstruction.scale import (  # noqa: E402
    camera_centres, sim3_scale, transform_cameras, umeyama_sim3)
from stages.sfm import SfmParams, sfm  # noqa: E402


@dataclass
class Case:
    name: str
    make: object  # () -> capture arrays dict
    params: SfmParams = field(default_factory=SfmParams)
    note: str = ""


def _sensor_noise(arrays: dict, seed: int = 0) -> dict:
    """RGB: Gaussian noise sigma 3 grey levels + JPEG quality 85; depth: sigma 2 mm x z^2."""
    import cv2

    rng = np.random.default_rng(seed)
    rgb = []
    for image in arrays["rgb"]:
        noisy = np.clip(image + rng.normal(0, 3, image.shape), 0, 255).astype(np.uint8)
        ok, buf = cv2.imencode(".jpg", noisy[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])
        rgb.append(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])
    depth = arrays["depth"]
    depth = np.where(depth > 0, depth + rng.normal(0, 1, depth.shape) * 0.002 * depth ** 2, 0)
    return {**arrays, "rgb": np.stack(rgb), "depth": depth.astype(np.float32)}


def tabletop_cases() -> list[Case]:
    from tests.reconstruction import tabletop

    def ring(views, width, height, noise=False, seed=0, contrast=1.0):
        def make():
            arrays = tabletop.render_tabletop(tabletop.ring_poses(views, seed=seed),
                                              width=width, height=height, seed=seed,
                                              texture_contrast=contrast)
            return _sensor_noise(arrays) if noise else arrays
        return make

    return [
        Case("tabletop-10v-320", ring(10, 320, 240), note="test scene"),
        Case("tabletop-24v-640", ring(24, 640, 480), note="default-like size"),
        Case("tabletop-24v-640-noisy", ring(24, 640, 480, noise=True),
             note="RGB sigma 3 + JPEG 85, depth noise"),
        Case("tabletop-24v-320-seq", ring(24, 320, 240),
             SfmParams(matcher="sequential", sequential_overlap=6), "sequential + ring closure"),
        Case("tabletop-24v-320-global", ring(24, 320, 240), SfmParams(mapper="global"),
             "global mapper"),
        Case("tabletop-24v-320-selfcal", ring(24, 320, 240),
             SfmParams(intrinsics="self_calibrate"), "self-calibrated intrinsics"),
        Case("tabletop-24v-320-weak", ring(24, 320, 240, contrast=0.5),
             note="texture contrast 0.5: default SIFT threshold fails, the retry registers"),
        Case("tabletop-24v-320-weak-noretry", ring(24, 320, 240, contrast=0.5),
             SfmParams(low_texture_retry=False), "same, retry off: the failure path"),
    ]


def scene_cases() -> list[Case]:
    """The configured benchmark scenes, rendered by the real capture stage, with the sfm
    section of their merged config (defaults.yaml + the scene file)."""
    if not (ROOT / "stages" / "capture.py").is_file():
        return []
    from pipeline.config import build_params, list_scenes, load_config

    cases = []
    for name in list_scenes(ROOT / "configs"):
        config = load_config(name, root=ROOT / "configs")
        params = build_params(SfmParams, config.get("sfm"), "sfm")
        cases.append(Case(f"scene:{name}", lambda config=config: _render_scene(config),
                          params, "configs/scenes" + (" (default)" if name == "drill" else "")))
    return cases


def _render_scene(config: dict) -> dict:
    from pipeline.config import build_params
    from stages.capture import CaptureParams, capture

    out = capture(build_params(CaptureParams, config.get("capture"), "capture"))
    return {k: np.asarray(out.arrays[k]) for k in ("rgb", "depth", "K", "cam_from_world")}


def _rotation_errors_deg(a, b):
    R = np.einsum("vij,vkj->vik", a[:, :3, :3], b[:, :3, :3])
    return np.degrees(np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1)))


def evaluate(case: Case) -> dict:
    arrays = case.make()
    views, height, width = arrays["rgb"].shape[:3]
    record = {"scene": case.name, "synthetic": True, "has_poses": False, "has_depth": True,
              "width": width, "height": height, "views": views}
    art = Artifact("capture", case.name, ROOT, arrays, record, {})
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        out = sfm(art, case.params)
    except StageInputError as exc:
        return {"case": case.name, "size": f"{views}v {width}x{height}", "note": case.note,
                "failed": str(exc), "seconds": time.perf_counter() - start}
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    reg = out.arrays["registered"]
    est, truth = out.arrays["cam_from_world"][reg], arrays["cam_from_world"][reg]
    truth_from_est = umeyama_sim3(camera_centres(est), camera_centres(truth))
    aligned = transform_cameras(est, truth_from_est)
    centre_mm = 1e3 * np.linalg.norm(camera_centres(aligned) - camera_centres(truth), axis=1)
    rot_deg = _rotation_errors_deg(aligned, truth)
    R = truth_from_est[:3, :3] / sim3_scale(truth_from_est)
    tilt_deg = np.degrees(np.arccos(np.clip(R[:, 2] @ [0, 0, 1.0], -1, 1)))
    height_mm = 1e3 * np.abs(camera_centres(est)[:, 2] - camera_centres(truth)[:, 2])
    return {"case": case.name, "size": f"{views}v {width}x{height}", "note": case.note,
            "registered": f"{int(reg.sum())}/{views}",
            "rot_med": np.median(rot_deg), "rot_max": rot_deg.max(),
            "centre_med": np.median(centre_mm), "centre_max": centre_mm.max(),
            "scale_err": 100 * abs(sim3_scale(truth_from_est) - 1),
            "tilt": tilt_deg, "height_med": np.median(height_mm),
            "reproj": out.record["mean_reprojection_error_px"],
            "points": out.record["points"], "seconds": seconds, "cpu": cpu}


def markdown(rows: list[dict], command: str) -> str:
    buf = io.StringIO()
    buf.write("# sfm benchmark\n\n")
    buf.write(f"Command: `{command}` on 2 CPU cores shared with other work (load "
              f"{os.getloadavg()[0]:.1f} at the end), so wall times are upper bounds; CPU is "
              "the process's CPU time over all its threads.\n\n")
    buf.write("Errors after Sim(3) alignment to ground truth; the stage ran with has_poses "
              "false (scale from depth, table frame by convention). Table tilt: estimated "
              "table normal vs true z; height: camera height above the table vs truth.\n\n")
    buf.write("| case | views | registered | rot med / max (deg) | centre med / max (mm) | "
              "scale err (%) | table tilt (deg) | height med (mm) | reproj (px) | points | "
              "wall / CPU (s) | note |\n|" + "---|" * 12 + "\n")
    for r in rows:
        if "failed" in r:
            buf.write(f"| {r['case']} | {r['size']} | FAILED: {r['failed']} | | | | | | | | "
                      f"{r['seconds']:.1f} | {r['note']} |\n")
            continue
        buf.write(f"| {r['case']} | {r['size']} | {r['registered']} | {r['rot_med']:.3f} / "
                  f"{r['rot_max']:.3f} | {r['centre_med']:.2f} / {r['centre_max']:.2f} | "
                  f"{r['scale_err']:.3f} | {r['tilt']:.3f} | {r['height_med']:.2f} | "
                  f"{r['reproj']:.2f} | {r['points']} | {r['seconds']:.1f} / {r['cpu']:.1f} | "
                  f"{r['note']} |\n")
    buf.write("\nTargets (issue 4): 100% registration, median centre error < 2 mm, rotation "
              "< 0.2 deg, scale error < 1%, sfm < 60 s on the default scene.\n")
    buf.write("""
## How the numbers come about

- Cases `scene:*` are the benchmark scenes of configs/scenes/ rendered by the capture stage
  (their own capture and sfm config sections); `tabletop-*` is the SfM test scene
  (tests/reconstruction/tabletop.py: boxes on a multi-scale noise table) in more settings.
- The stage sees the capture with `has_poses: false`: poses, metric scale (median over images
  of the median sensor/SfM depth ratio) and table frame (open3d RANSAC plane, 4 mm) come
  from the images and depth alone. The benchmark then aligns the estimated camera centres to
  the true ones with a Sim(3) (Umeyama); rotation / centre errors are after that alignment,
  the scale error is |s - 1| of it, the tilt is the angle between the estimated table normal
  and the true z, the height error compares camera heights above the table (which the
  in-plane convention does not affect).
- Wall time is the sfm stage alone (rendering excluded) on a 2-core machine shared with other
  engineers' jobs; CPU time counts all threads of the process.
- Outputs are byte-identical from run to run (tests/reconstruction/test_sfm_stage.py): images
  are imported into the COLMAP database in capture order before multi-threaded extraction,
  descriptors are matched exactly (sfm.exact_matching), mapping runs single-threaded with
  fixed seeds, and the open3d plane is refitted to a stable inlier set. COLMAP's default
  approximate matcher returned different raw matches, and so a different model, in 3 of 300
  identical runs on 8 threads; exact matching in none of 300 (bench/bench_sfm_repeat.py,
  which `make bench` runs).
""")
    return buf.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "benchmarks" / "sfm.md"))
    parser.add_argument("--only", nargs="*", help="case names to run")
    args = parser.parse_args()
    cases = scene_cases() + tabletop_cases()
    if args.only:
        cases = [c for c in cases if c.name in args.only]
    rows = []
    for case in cases:
        row = evaluate(case)
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()},
              file=sys.stderr)
        rows.append(row)
    command = "python bench/bench_sfm.py" + (" --only " + " ".join(args.only)
                                             if args.only else "")
    text = markdown(rows, command)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
