"""Part-relevance metrics (paper Table I) of feature maps rendered from the trained Gaussian
field, side by side with the 2D teacher maps they were distilled from (issues 6 and 7).

For each evaluated view (default: the splat stage's held-out views, capture view indices) the
field is rendered with the project's rasteriser from the SfM camera of that view, exactly as
training rendered it: colour and latent composited in one pass at the training resolution,
the latent area-pooled to the teacher's grid (masks ``feature_stride``), then decoded by the
trained MLP's ``part`` head (pool-then-decode is what the distillation loss saw). A field with a
feature gate gives each cell the gate the loss gave it (composited gate / alpha) read as the
mask it was trained to predict (BCE against the teacher's binary cell coverage): 1 from
``GATE_THRESHOLD`` up, else 0 (``gate="hard"``, default), or as the probability itself
(``gate="soft"``, the ``field_soft_gate`` side). The teacher's maps are binary in the same way:
a cell carries its majority region's unit feature or nothing (features.cell_labels). The same heat
function, ``parts.relevance`` against the canonical negatives, scores the teacher's
``part_features`` and the field's decoded map, and ``parts.all_metrics`` compares both with the
ground-truth part cells (the capture's ``part_id`` of the queried part on its object's
``object_id``, cells at least half covered, as ``evaluate_parts`` does). Views whose part has
fewer than 30 pixels at full resolution are skipped and counted.

"Within 10%" per metric: the field may be worse than the teacher by at most 10% of |teacher|
in the metric's direction (``HIGHER_IS_BETTER``); being better always passes.

CLI (reads a store, writes nothing into it):
    python -m stages.metrics.field_relevance --store DIR --scene drill [--json F] [--picture PNG]
"""
from __future__ import annotations

import numpy as np

from .parts import HIGHER_IS_BETTER, METRICS, NEGATIVES, QUERY_ITEMS, _gt_cells, all_metrics, relevance

MIN_PART_PIXELS = 30
"""Views whose ground-truth part covers fewer full-resolution pixels are skipped (parts.py)."""
TOLERANCE = 0.10
"""Largest relative shortfall of a field metric against the teacher's (issue 7 target)."""
GATE_THRESHOLD = 0.5
"""A cell's gate at or above this reads as covered (the BCE's decision boundary)."""
GATE_MODES = ("hard", "soft")
SIDES = ("teacher", "field", "field_soft_gate", "field_on_support")
"""Heats scored per view: the teacher's maps, the field's rendered maps (gate read hard), the
same with the gate read soft (fields without a gate: equal to ``field``), and (diagnostic) the
field's heat zeroed outside the teacher's support, i.e. with the teacher's background
constraint lent to the field: it separates distillation error from the background the field
was never trained on (the distillation loss skips pixels whose target is zero)."""
FIELD_SIDES = (("field", ""), ("field_soft_gate", "_soft_gate"), ("field_on_support", "_on_support"))
"""Field sides compared with the teacher, and the suffix of their gap / within keys."""
EXTRA_QUERIES: tuple[tuple[str, str], ...] = (("drill handle", "drill_handle"),)
"""(text, part) pairs the CLI scores besides the Table I items of the scene."""


# --------------------------------------------------------------------------- rendering

def render_field(splat_arrays, cam_from_world: np.ndarray, K: np.ndarray, width: int,
                 height: int, background: float = 0.0, backend: str = "numba"):
    """Render the trained field into one view.

    splat_arrays: mapping with ``means`` [N,3] m, ``quats`` [N,4] wxyz, ``log_scales`` [N,3],
    ``opacity_logits`` [N], ``colors`` [N,3] 0..1, ``latents`` [N,d] (d + 1 with a feature
    gate); cam_from_world [4,4] (OpenCV), K [3,3] pixels at (width, height). Returns rgb
    float32 [H,W,3] 0..1 (background composited), latent float32 [H,W,d (+ 1)], alpha float32
    [H,W].
    """
    import torch

    from stages.splatting.rasterize import rasterize

    def t(name):
        return torch.from_numpy(np.ascontiguousarray(np.asarray(splat_arrays[name], np.float32)))

    colors, latents = t("colors"), t("latents")
    with torch.no_grad():
        image, _depth, alpha = rasterize(
            t("means"), t("quats"), torch.exp(t("log_scales")), torch.sigmoid(t("opacity_logits")),
            torch.cat([colors, latents], dim=1), torch.tensor(cam_from_world, dtype=torch.float32),
            torch.tensor(K, dtype=torch.float32), width, height, backend=backend)
    rgb = (image[..., :3] + (1.0 - alpha)[..., None] * background).clamp(0, 1)
    return rgb.numpy(), image[..., 3:].numpy(), alpha.numpy()


def decoder_weights(splat_arrays) -> dict[str, np.ndarray]:
    """The ``decoder/*`` arrays of a splat artifact as decode_features wants them."""
    return {k.split("/", 1)[1]: np.asarray(splat_arrays[k], np.float32)
            for k in splat_arrays.keys() if k.startswith("decoder/")}


def _area_pool(image: np.ndarray, grid_hw: tuple[int, int]) -> np.ndarray:
    """[H,W,C] -> [h*w,C], each cell's mean (torch adaptive_avg_pool2d, as the loss pools)."""
    import torch
    import torch.nn.functional as F

    img = torch.from_numpy(np.ascontiguousarray(image, np.float32)).permute(2, 0, 1)[None]
    return F.adaptive_avg_pool2d(img, grid_hw)[0].permute(1, 2, 0).reshape(-1, image.shape[2]).numpy()


def field_feature_map(latent: np.ndarray, decoder: dict[str, np.ndarray], grid_hw: tuple[int, int],
                      head: str = "part", alpha: np.ndarray | None = None,
                      gate: str = "hard") -> np.ndarray:
    """Decoded ``head`` features [h,w,D] of a rendered latent [H,W,d] (d + 1 with a feature
    gate), area-pooled to grid_hw before decoding, as the distillation loss pooled it.

    alpha [H,W]: the render's opacity; with a gate column a cell's gate is its pooled gate
    over its pooled alpha (+ 1e-3, at most 1), as in the loss (alpha None: the pooled gate),
    then read ``gate="hard"`` (>= GATE_THRESHOLD -> 1, else 0) or ``"soft"`` (as is)."""
    from stages.splatting.train import decode_features, split_gate

    if gate not in GATE_MODES:
        raise ValueError(f"field_relevance: gate must be one of {GATE_MODES}, not {gate!r}")
    h, w = grid_hw
    pooled = _area_pool(latent, (h, w))
    d = decoder["hidden.weight"].shape[1]
    _lat, cell_gate = split_gate(pooled, d)
    if cell_gate is not None:
        if alpha is not None:
            cell_alpha = _area_pool(np.asarray(alpha, np.float32)[..., None], (h, w))[:, 0]
            cell_gate = np.minimum(cell_gate / (cell_alpha + 1e-3), 1.0)
        if gate == "hard":
            cell_gate = (cell_gate >= GATE_THRESHOLD).astype(np.float32)
        pooled = pooled.copy()
        pooled[:, d] = cell_gate
    decoded = decode_features(pooled, decoder)
    if head not in decoded:
        raise ValueError(f"field_relevance: the decoder has no {head!r} head (has {sorted(decoded)})")
    return decoded[head].reshape(h, w, -1)


# --------------------------------------------------------------------------- ground truth

def part_object_index(capture_record: dict, part: str) -> int:
    """Index in capture_record["objects"] of the object carrying part (-1: none)."""
    for i, obj in enumerate(capture_record.get("objects", [])):
        if part in obj.get("parts", []):
            return i
    return -1


def gt_part_mask(capture_arrays, capture_record: dict, view: int, part: str) -> np.ndarray:
    """bool [H,W]: pixels of part on its own object in one capture view (empty if absent)."""
    object_id = np.asarray(capture_arrays["object_id"][view])
    names = list(capture_record.get("part_names", []))
    oi = part_object_index(capture_record, part)
    if part not in names or oi < 0:
        return np.zeros(object_id.shape, bool)
    part_id = np.asarray(capture_arrays["part_id"][view])
    return (object_id == oi + 1) & (part_id == names.index(part) + 1)


def scene_queries(capture_record: dict, extra=EXTRA_QUERIES) -> list[tuple[str, str]]:
    """(text, part) of every Table I item whose tool is in the scene, then the extra pairs
    whose part the scene has."""
    tools = {o.get("name") for o in capture_record.get("objects", [])}
    names = set(capture_record.get("part_names", []))
    out = [(text, part) for text, (tool, part) in QUERY_ITEMS.items() if tool in tools]
    out += [(t, p) for t, p in extra if p in names and (t, p) not in out]
    return out


# --------------------------------------------------------------------------- the table

def relative_gap(field: float, teacher: float) -> float:
    """(field - teacher) / |teacher| (inf-signed when the teacher is 0 and they differ)."""
    if teacher == 0:
        return 0.0 if field == 0 else float(np.sign(field - teacher) * np.inf)
    return float((field - teacher) / abs(teacher))


def within_tolerance(metric: str, gap: float, tolerance: float = TOLERANCE) -> bool:
    """Whether the field is at most `tolerance` worse than the teacher on metric."""
    return bool(gap >= -tolerance) if HIGHER_IS_BETTER[metric] else bool(gap <= tolerance)


def view_heats(capture_arrays, capture_record: dict, sfm_arrays, masks_arrays, masks_record: dict,
               splat_arrays, view: int, query_vectors: np.ndarray, negatives: np.ndarray,
               downscale: int | None = None, background: float = 0.0, backend: str = "numba"):
    """Teacher and field relevance heats of one view for several queries.

    query_vectors [Q,384] unit text embeddings, negatives [k,384]. downscale: the factor the
    field was trained at (None: capture height / held-out render height, else 1). Returns a
    dict: ``teacher`` / ``field`` float32 [Q,h,w], ``rgb`` rendered uint8 [H',W',3].
    """
    H, W = np.asarray(capture_arrays["rgb"][view]).shape[:2]
    if downscale is None:
        held = splat_arrays["heldout_rgb"] if "heldout_rgb" in splat_arrays.keys() else None
        downscale = max(1, H // held.shape[1]) if held is not None and len(held.shape) == 4 \
            and held.shape[1] else 1
    K = np.array(sfm_arrays["K"][view], np.float64)
    K[:2] /= downscale
    rgb, latent, alpha = render_field(splat_arrays, np.asarray(sfm_arrays["cam_from_world"][view]),
                                      K, W // downscale, H // downscale, background, backend)
    teacher_maps = np.asarray(masks_arrays["part_features"][view], np.float32)
    decoder = decoder_weights(splat_arrays)
    field_maps, soft_maps = (field_feature_map(latent, decoder, teacher_maps.shape[:2],
                                               alpha=alpha, gate=g) for g in GATE_MODES)
    t_norm, f_norm = np.linalg.norm(teacher_maps, axis=-1), np.linalg.norm(field_maps, axis=-1)
    support = t_norm > 0  # the teacher's masks (predicted by the masks stage, not ground truth)
    cosine = (teacher_maps * field_maps).sum(-1) / np.maximum(t_norm * f_norm, 1e-12)
    field = np.stack([relevance(field_maps, q, negatives) for q in query_vectors])
    heat = {"teacher": np.stack([relevance(teacher_maps, q, negatives) for q in query_vectors]),
            "field": field, "field_on_support": field * support,
            "field_soft_gate": np.stack([relevance(soft_maps, q, negatives) for q in query_vectors]),
            "cosine": float(cosine[support].mean()) if support.any() else float("nan"),
            "rgb": (rgb * 255).round().astype(np.uint8)}
    return heat


def _stride(masks_record: dict, masks_arrays, capture_arrays) -> int:
    if "feature_stride" in masks_record:
        return int(masks_record["feature_stride"])
    return int(np.asarray(capture_arrays["rgb"][0]).shape[0] // masks_arrays["part_features"].shape[1])


def field_relevance_table(capture_arrays, capture_record: dict, sfm_arrays, masks_arrays,
                          masks_record: dict, splat_arrays, views: list[int] | None = None,
                          queries: list[tuple[str, str]] | None = None,
                          text_embeddings: dict[str, np.ndarray] | None = None,
                          downscale: int | None = None, background: float = 0.0,
                          backend: str = "numba", tolerance: float = TOLERANCE) -> dict:
    """Table I metrics of the teacher's and the rendered field's part maps, per query item.

    *_arrays: mappings name -> array of the capture, sfm, masks and splat artifacts (see
    docs/CONTRACTS.md); *_record: their records. views: capture view indices (default: the
    splat's ``heldout_views``). queries: (text, part name) pairs (default: scene_queries); a
    pair may score a text against another part's mask (a mismatched query). text_embeddings:
    text -> unit [384] vector for every query text and parts.NEGATIVES (default: MiniLM).

    Returns {"views", "stride", "tolerance", "items": {text: {"part", "views_scored",
    "views_skipped" (list of views with < 30 part pixels), "teacher" / "field" /
    "field_soft_gate" / "field_on_support" {metric: mean over views}, "gap" {metric: (field -
    teacher) / |teacher|}, "within" {metric: bool}, "all_within", the same three with the
    suffixes "_soft_gate" and "_on_support" for those sides (FIELD_SIDES), "cosine" (mean
    cosine of field and teacher features on the teacher's support), "per_view" [{"view",
    "cosine", side: metrics}]}},
    "absent": [(text, part) pairs whose part the scene lacks]}.
    """
    if views is None:
        views = [int(v) for v in np.asarray(splat_arrays["heldout_views"])]
    queries = scene_queries(capture_record) if queries is None else list(queries)
    names = list(capture_record.get("part_names", []))
    absent = [(t, p) for t, p in queries if p not in names or part_object_index(capture_record, p) < 0]
    scored = [(t, p) for t, p in queries if (t, p) not in absent]
    texts = sorted({t for t, _ in scored})
    if text_embeddings is None:
        from stages.language.text_encoder import encode_texts

        vecs = encode_texts(texts + list(NEGATIVES))
        text_embeddings = dict(zip(texts + list(NEGATIVES), vecs))
    negatives = np.stack([text_embeddings[n] for n in NEGATIVES])
    query_vectors = np.stack([text_embeddings[t] for t, _ in scored]) if scored else np.zeros((0, 384))
    stride = _stride(masks_record, masks_arrays, capture_arrays)
    per_item = {t: {"part": p, "views_skipped": [], "per_view": []} for t, p in scored}
    for v in views:
        masks = [gt_part_mask(capture_arrays, capture_record, v, p) for _, p in scored]
        cells = [_gt_cells(m, stride) for m in masks]
        live = [i for i, (m, c) in enumerate(zip(masks, cells)) if m.sum() >= MIN_PART_PIXELS and c.any()]
        for i, (t, _p) in enumerate(scored):
            if i not in live:
                per_item[t]["views_skipped"].append(int(v))
        if not live:
            continue
        heat = view_heats(capture_arrays, capture_record, sfm_arrays, masks_arrays, masks_record,
                          splat_arrays, v, query_vectors, negatives, downscale, background, backend)
        for i in live:
            t = scored[i][0]
            per_item[t]["per_view"].append({
                "view": int(v), "cosine": heat["cosine"],
                **{side: all_metrics(heat[side][i], cells[i]) for side in SIDES}})
    for t, item in per_item.items():
        rows = item["per_view"]
        item["views_scored"] = len(rows)
        item["cosine"] = float(np.mean([r["cosine"] for r in rows])) if rows else float("nan")
        for side in SIDES:
            item[side] = {k: float(np.mean([r[side][k] for r in rows])) if rows else float("nan")
                          for k in METRICS}
        for side, suffix in FIELD_SIDES:
            gap = {k: relative_gap(item[side][k], item["teacher"][k]) if rows else float("nan")
                   for k in METRICS}
            within = {k: bool(rows) and within_tolerance(k, gap[k], tolerance) for k in METRICS}
            item["gap" + suffix], item["within" + suffix] = gap, within
            item["all_within" + suffix] = bool(rows) and all(within.values())
    return {"views": [int(v) for v in views], "stride": stride, "tolerance": tolerance,
            "items": per_item, "absent": [list(a) for a in absent]}


def table_markdown(result: dict, command: str = "") -> str:
    """A markdown table of a field_relevance_table result: teacher / field / gap per metric."""
    arrows = {k: "up" if HIGHER_IS_BETTER[k] else "down" for k in METRICS}
    lines = []
    if command:
        lines += [f"Command: `{command}`", ""]
    lines += [f"Views {result['views']}, teacher grid stride {result['stride']}; "
              f"cells: teacher / field (gap, ok = within {result['tolerance']:.0%}); the "
              f"field's gate read as a mask (>= {GATE_THRESHOLD}), and the metrics within "
              f"tolerance with it read soft (its probability).", "",
              "| item | views (skipped) | " + " | ".join(f"{k} ({arrows[k]})" for k in METRICS)
              + " | all within | soft gate: within |",
              "|---|---|" + "---|" * len(METRICS) + "---|---|"]
    for side, suffix in (("field", ""), ("field_on_support", "_on_support")):
        if suffix:
            lines += ["", "Diagnostic: the field's heat zeroed outside the teacher's support "
                      "(the masks stage's predicted masks), teacher / field; cos = mean cosine "
                      "of field and teacher features there.", "",
                      "| item | cos | " + " | ".join(f"{k} ({arrows[k]})" for k in METRICS)
                      + " | all within |", "|---|---|" + "---|" * len(METRICS) + "---|"]
        for text, d in result["items"].items():
            cells = []
            for k in METRICS:
                if not d["views_scored"]:
                    cells.append("-")
                    continue
                ok = "ok" if d["within" + suffix][k] else "no"
                cells.append(f"{d['teacher'][k]:.3f} / {d[side][k]:.3f} "
                             f"({d['gap' + suffix][k]:+.0%} {ok})")
            first = f"{d['cosine']:.2f}" if suffix else \
                f"{d['views_scored']} ({len(d['views_skipped'])})"
            soft = ""
            if not suffix:
                n_soft = sum(d["within_soft_gate"].values()) if d["views_scored"] else 0
                soft = f" {n_soft} / {len(METRICS)} |"
            lines.append(f"| {text} | {first} | " + " | ".join(cells)
                         + f" | {'yes' if d['all_within' + suffix] else 'no'} |{soft}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- picture

def relevance_picture(capture_arrays, capture_record: dict, sfm_arrays, masks_arrays,
                      masks_record: dict, splat_arrays, views: list[int], path: str,
                      text: str = "drill button", part: str = "drill_button",
                      text_embeddings: dict[str, np.ndarray] | None = None,
                      downscale: int | None = None, background: float = 0.0,
                      backend: str = "numba") -> None:
    """PNG: one row per view, ground-truth RGB | rendered RGB | teacher part relevance |
    rendered-field part relevance (one colour scale per row), the GT part outlined in white."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if text_embeddings is None:
        from stages.language.text_encoder import encode_texts

        text_embeddings = dict(zip([text, *NEGATIVES], encode_texts([text, *NEGATIVES])))
    negatives = np.stack([text_embeddings[n] for n in NEGATIVES])
    fig, axes = plt.subplots(len(views), 4, figsize=(13, 2.55 * len(views)), squeeze=False)
    for row, v in zip(axes, views):
        heat = view_heats(capture_arrays, capture_record, sfm_arrays, masks_arrays, masks_record,
                          splat_arrays, v, text_embeddings[text][None], negatives, downscale,
                          background, backend)
        gt = gt_part_mask(capture_arrays, capture_record, v, part)
        H, W = gt.shape
        top = float(max(heat["teacher"].max(), heat["field"].max(), 1e-6))
        panels = [(f"view {v}: ground truth", np.asarray(capture_arrays["rgb"][v])),
                  ("rendered field", heat["rgb"]),
                  (f"teacher: '{text}'", heat["teacher"][0]),
                  (f"rendered field: '{text}'", heat["field"][0])]
        for ax, (title, img) in zip(row, panels):
            if img.ndim == 3:
                ax.imshow(img, extent=(0, W, H, 0))
            else:
                im = ax.imshow(img, cmap="turbo", vmin=0.0, vmax=top, extent=(0, W, H, 0),
                               interpolation="nearest")
            if gt.any():
                ax.contour(np.arange(W) + 0.5, np.arange(H) + 0.5, gt.astype(float), [0.5],
                           colors="white", linewidths=1.2)
            ax.set_title(title + ("" if gt.sum() >= MIN_PART_PIXELS else " (part < 30 px)"),
                         fontsize=9)
            ax.axis("off")
        fig.colorbar(im, ax=row[3], fraction=0.035)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


# --------------------------------------------------------------------------- CLI

def latest_run(store_root: str, scene: str, features: str | None = "hse") -> dict:
    """The newest run record of scene under store_root/runs/ that has a splat stage
    (ordered by started_ns, then file name for records without it) and, unless features is
    None, whose masks stage ran with that ``masks.features`` (an ablation's run, e.g. the
    baseline features of `blada eval lsr`, is otherwise often the newest)."""
    import json
    from pathlib import Path

    rows = []
    for path in sorted(Path(store_root, "runs").glob("*.json")):
        try:
            rec = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        stages = rec.get("stages") or {}
        ran_with = ((rec.get("config") or {}).get("masks") or {}).get("features", "hse")
        if features is not None and ran_with != features:
            continue
        if rec.get("scene") == scene and all(s in stages and stages[s].get("key")
                                            for s in ("capture", "sfm", "masks", "splat")):
            rows.append((rec.get("started_ns", 0), path.name, rec))
    if not rows:
        which = f" and masks.features={features}" if features is not None else ""
        raise FileNotFoundError(f"field_relevance: no run of scene {scene!r} with a splat stage"
                                f"{which} in {store_root}/runs; run `blada run --scene {scene}` "
                                f"first")
    return max(rows, key=lambda r: (r[0], r[1]))[2]


def main(argv: list[str] | None = None) -> dict:
    import argparse
    import json
    import os
    import sys

    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    ap = argparse.ArgumentParser(description="Table I metrics: rendered field vs 2D teacher")
    ap.add_argument("--store", required=True, help="artifact store folder (BLADA_HOME)")
    ap.add_argument("--scene", default="drill")
    ap.add_argument("--views", type=int, nargs="*", default=None,
                    help="capture views (default: the splat's held-out views)")
    ap.add_argument("--json", default=None, help="write the result JSON here")
    ap.add_argument("--picture", default=None, help="write the relevance picture PNG here")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--features", default="hse", choices=("hse", "baseline", "any"),
                    help="use the newest run whose masks stage had these features (default hse)")
    args = ap.parse_args(argv)

    import torch

    from pipeline.store import Store

    torch.set_num_threads(args.threads)
    run = latest_run(args.store, args.scene, None if args.features == "any" else args.features)
    store = Store(args.store)
    art = {s: store.load(s, run["stages"][s]["key"]) for s in ("capture", "sfm", "masks", "splat")}
    background = float(((run.get("config") or {}).get("splat") or {}).get("background", 0.0))
    common = (art["capture"].arrays, art["capture"].record, art["sfm"].arrays,
              art["masks"].arrays, art["masks"].record, art["splat"].arrays)
    result = field_relevance_table(*common, views=args.views, background=background)
    result["run_id"] = run.get("run_id")
    result["splat_key"] = run["stages"]["splat"]["key"]
    command = "python -m stages.metrics.field_relevance " + " ".join(argv or sys.argv[1:])
    print(f"run {result['run_id']}, splat {result['splat_key'][:12]}")
    print(table_markdown(result, command))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    if args.picture:
        relevance_picture(*common, views=result["views"][:3], path=args.picture,
                          background=background)
    return result


if __name__ == "__main__":
    main()
