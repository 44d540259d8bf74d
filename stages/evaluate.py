"""Evaluation: metrics over finished artifacts (no engine code; pipeline/evaluation.py runs it).

Each function takes the records and arrays of artifacts a run produced (plus the ground
truth the synthetic capture carries) and returns plain dicts that become tables.
"""
from __future__ import annotations

import math

import numpy as np


def _rotation_angle_deg(R: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


def sfm_errors(gt_cam_from_world: np.ndarray, est_cam_from_world: np.ndarray,
               registered: np.ndarray, scale_record: float | None = None) -> dict:
    """Pose errors of SfM after a Sim(3) alignment of camera centres to the ground truth.

    gt_cam_from_world, est_cam_from_world: [V, 4, 4] (est NaN where unregistered).
    Returns median rotation error (deg), median and max centre error (mm), the scale error of
    the alignment (% away from 1: the stage already claims metric scale), registration rate.
    """
    from stages.reconstruction.scale import camera_centres, sim3_scale, umeyama_sim3

    ok = np.asarray(registered, bool)
    gt, est = gt_cam_from_world[ok], est_cam_from_world[ok]
    world_from_est = umeyama_sim3(camera_centres(est), camera_centres(gt))
    s = sim3_scale(world_from_est)
    R_align = world_from_est[:3, :3] / s
    centres = camera_centres(est) @ world_from_est[:3, :3].T + world_from_est[:3, 3]
    centre_err_mm = np.linalg.norm(centres - camera_centres(gt), axis=1) * 1000.0
    rot_err = [_rotation_angle_deg(g[:3, :3] @ (e[:3, :3] @ R_align.T).T) for g, e in zip(gt, est)]
    return {"registered": int(ok.sum()), "total": int(len(ok)),
            "rotation_err_deg_median": float(np.median(rot_err)),
            "centre_err_mm_median": float(np.median(centre_err_mm)),
            "centre_err_mm_max": float(np.max(centre_err_mm)),
            "scale_err_pct": float(abs(s - 1.0) * 100.0)}


def lsr(runs: list[tuple[dict, dict, dict]]) -> dict:
    """LSR table (per intent and mean) of (capture, klp, frame) records."""
    from stages.metrics.lsr import lsr_of_runs

    return lsr_of_runs(runs)


def fsr_of_grasp(capture_record: dict, tool: str, grasp_record: dict, trials: int,
                 seed: int = 0) -> dict:
    """FSR of the pipeline's own grasp over randomised trials (pose jitter, friction)."""
    from stages.hand.execute import evaluate_fsr

    objects = capture_record["objects"]
    return evaluate_fsr(objects, tool, grasp_record, trials=trials, seed=seed)


def fsr_per_intent(rows: list[dict], rate_key: str = "fsr") -> list[dict]:
    """Per-intent FSR of eval_fsr rows with Wilson 95 % intervals and the targets."""
    from stages.metrics.fsr import per_intent

    return per_intent(rows, rate_key)


def fsr_of_ideal(capture_record: dict, klp_record: dict, trials: int, seed: int = 0,
                 fit=None) -> dict:
    """Upper bound of a task's FSR: the same trials (seed, jitter, friction) with the grasp
    built from the ground-truth keypoint and local frame of the task's part in the same scene
    (stages.hand.fsr_cases.scene_ideal_grasp) and the pipeline's own sextuple, so that only the
    localisation differs from fsr_of_grasp. fit: the run's FrameFitParams, whose rules the
    ground truth follows (where a lying part is held); None: the frame stage's defaults."""
    from stages.hand.execute import evaluate_fsr
    from stages.hand.fsr_cases import scene_ideal_grasp

    objects = capture_record["objects"]
    grasp = scene_ideal_grasp(objects, klp_record["tool"], klp_record, fit)
    return evaluate_fsr(objects, klp_record["tool"], grasp, trials=trials, seed=seed)


def markdown_table(rows: list[dict], columns: list[tuple[str, str]]) -> str:
    """rows of dicts -> a markdown table with (key, header) columns; floats to 3 places."""
    def cell(v):
        if isinstance(v, float):
            return f"{v:.3f}"
        if isinstance(v, bool):
            return "yes" if v else "no"
        return "" if v is None else str(v)

    head = "| " + " | ".join(h for _, h in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(cell(r.get(k)) for k, _ in columns) + " |" for r in rows]
    return "\n".join([head, rule, *body])


def row_subset(csv_path, every: int, folder) -> "Path":
    """Write rows 0, every, 2 every, ... of a labelled CSV (header kept) to
    folder/<stem>_every<every>.csv and return that path: a fixed subset for slow backends."""
    import csv
    from pathlib import Path

    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    subset = Path(folder) / f"{Path(csv_path).stem}_every{every}.csv"
    subset.parent.mkdir(parents=True, exist_ok=True)
    with open(subset, "w", newline="") as f:
        csv.writer(f).writerows([rows[0]] + rows[1:][::every])
    return subset


def lra(csv_path, backend: str, use_kb: bool, every: int = 1) -> dict:
    """Per-field language reasoning accuracy of the klp parser on a labelled CSV, on every
    `every`-th row (row_subset)."""
    import tempfile

    from stages.language import evaluate_lra

    if every <= 1:
        return evaluate_lra(csv_path, backend=backend, use_kb=use_kb)
    with tempfile.TemporaryDirectory() as tmp:
        return evaluate_lra(row_subset(csv_path, every, tmp), backend=backend, use_kb=use_kb)


def lsr_variants() -> dict[str, tuple[str, ...]]:
    """Table II variants: name -> `--set` overrides of the pipeline."""
    from stages.metrics.lsr import ABLATION_OVERRIDES

    return dict(ABLATION_OVERRIDES)


def parts(quick: bool, figure_dir=None) -> dict:
    """The 2D part-localisation table (Table I), ours vs the GraspSplats baseline, with the
    alpha x gamma sweep; averaged over the committed head and any other training seeds'
    heads found under .cache/perception/heads/. quick: three views of one held-out scene
    per item (CI-sized). figure_dir: where the relevance and sweep pictures go (None: none)."""
    from pathlib import Path

    from stages.metrics.parts import evaluate_parts
    from stages.perception.dataset import CACHE, REPO

    heads = [str(REPO / "data" / "perception" / "head.pt")]
    heads += sorted(str(p) for p in (CACHE / "heads").glob("rseed*/head.pt"))
    settings = ({"scenes_per_item": 1, "views": 3, "sets": ("heldout_scenes",)} if quick
                else {"scenes_per_item": 2, "views": 2})
    figures = {}
    if figure_dir is not None:
        figures = {"figure_path": str(Path(figure_dir) / "relevance_drill.png"),
                   "sweep_png": str(Path(figure_dir) / "relevance_sweep_flashlight.png")}
    return evaluate_parts(head_paths=heads, **settings, **figures)


def parts_markdown(result: dict, command: str) -> str:
    """The parts tables as a section of RESULTS.md (headings one level down)."""
    from stages.metrics.parts import report_markdown

    body = report_markdown(result, command).split("\n", 1)[1]
    return "\n".join("#" + line if line.startswith("## ") else line for line in body.split("\n"))


def field_relevance(capture, sfm, masks, splat) -> dict:
    """Part relevance of the rendered field vs the 2D teacher on the splat's held-out views
    (stages.metrics.field_relevance), from the four artifacts of one scene."""
    from stages.metrics.field_relevance import field_relevance_table

    return field_relevance_table(capture.arrays, capture.record, sfm.arrays, masks.arrays,
                                 masks.record, splat.arrays)


def object_votes(scene: str, capture, masks, splat, baseline_splat) -> list[dict]:
    """Rows {"scene", "tool", "teacher", "ours", "baseline", "runner_up"} of the per-Gaussian
    object retrieval of one scene (stages.metrics.object_votes), HSE field vs baseline field."""
    from stages.metrics.object_votes import (field_object_votes, object_surfaces,
                                             teacher_object_votes, tool_name_encoder)

    names, tools = tool_name_encoder(masks.record)
    surfaces = object_surfaces(capture.record, tools)
    ours = field_object_votes(capture.record, splat.arrays, names, tools, surfaces=surfaces)
    base = field_object_votes(capture.record, baseline_splat.arrays, names, tools,
                              surfaces=surfaces)
    teacher = teacher_object_votes(capture.arrays, capture.record, masks.arrays, names, tools)
    return [{"scene": scene, "tool": t, "teacher": teacher[t], "ours": ours[t]["own_vote"],
             "baseline": base[t]["own_vote"], "runner_up": ours[t]["runner_up"]} for t in ours]


def object_votes_markdown(rows: list[dict]) -> str:
    from stages.metrics.object_votes import votes_markdown

    return votes_markdown(rows)


def field_relevance_markdown(result: dict) -> str:
    from stages.metrics.field_relevance import table_markdown

    return table_markdown(result)
