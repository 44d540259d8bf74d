"""Relevance-heatmap metrics against ground-truth part masks (paper Table I), and the
evaluation driver `evaluate_parts` behind `blada eval parts`.

Definitions (heat >= 0 [h,w], gt bool [h,w]; eps = 1e-12):
- MAE:  mean |heat / max(heat) - gt| (lower is better).
- P_En: share of the heat's energy inside the ground truth, sum(heat * gt) / sum(heat)
        (the energy-based pointing game; higher is better).
- KLD:  sum g log(eps + g / (p + eps)) with p = heat / sum(heat), g = gt / sum(gt) (lower).
- SIM:  sum min(p, g) (histogram intersection; higher).
- NSS:  mean over gt pixels of (heat - mean(heat)) / std(heat) (higher).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

EPS = 1e-12
NEGATIVES = ("object", "things", "stuff", "texture")
"""Canonical negatives of the LERF/GraspSplats relevance score."""


def mae(heat: np.ndarray, gt: np.ndarray) -> float:
    """Mean absolute error of the max-normalised heat against the binary mask."""
    m = heat.max()
    h = heat / m if m > 0 else heat
    return float(np.abs(h - gt.astype(np.float64)).mean())


def p_en(heat: np.ndarray, gt: np.ndarray) -> float:
    """Share of the heat inside the ground truth (0 when the heat is all zero)."""
    s = heat.sum()
    return float((heat * gt).sum() / s) if s > 0 else 0.0


def kld(heat: np.ndarray, gt: np.ndarray) -> float:
    """KL divergence of the heat distribution from the ground-truth distribution."""
    p = heat / max(heat.sum(), EPS)
    g = gt.astype(np.float64) / max(gt.sum(), EPS)
    return float((g * np.log(EPS + g / (p + EPS))).sum())


def sim(heat: np.ndarray, gt: np.ndarray) -> float:
    """Histogram intersection of the two normalised distributions."""
    p = heat / max(heat.sum(), EPS)
    g = gt.astype(np.float64) / max(gt.sum(), EPS)
    return float(np.minimum(p, g).sum())


def nss(heat: np.ndarray, gt: np.ndarray) -> float:
    """Normalised scanpath saliency: mean z-scored heat on the ground truth."""
    sd = heat.std()
    if sd <= 0 or not gt.any():
        return 0.0
    return float(((heat - heat.mean()) / sd)[gt].mean())


METRICS = {"MAE": mae, "P_En": p_en, "KLD": kld, "SIM": sim, "NSS": nss}
HIGHER_IS_BETTER = {"MAE": False, "P_En": True, "KLD": False, "SIM": True, "NSS": True}


def all_metrics(heat: np.ndarray, gt: np.ndarray) -> dict[str, float]:
    """The five metrics of one heatmap."""
    heat = np.asarray(heat, np.float64)
    gt = np.asarray(gt, bool)
    if heat.shape != gt.shape:
        raise ValueError(f"heat {heat.shape} and gt {gt.shape} differ in shape")
    return {k: f(heat, gt) for k, f in METRICS.items()}


def relevance(features: np.ndarray, query: np.ndarray, negatives: np.ndarray,
              temperature: float = 0.1) -> np.ndarray:
    """Relevance heat [...] of features [..., D] for a unit query [D].

    LERF's pairwise softmax against canonical negatives [k, D]: min_k of
    exp(s_q/t) / (exp(s_q/t) + exp(s_k/t)), with s = cosine; multiplied by the feature norm so
    that pixels without a feature (the background constraint) carry no heat.
    """
    f = features.astype(np.float32)
    norm = np.linalg.norm(f, axis=-1)
    unit = f / np.maximum(norm, 1e-6)[..., None]
    s_q = unit @ query.astype(np.float32)
    s_n = unit @ negatives.astype(np.float32).T
    rel = 1.0 / (1.0 + np.exp((s_n - s_q[..., None]) / temperature))
    return (rel.min(axis=-1) * np.clip(norm, 0.0, 1.0)).astype(np.float32)


# --------------------------------------------------------------------------- evaluation driver

QUERY_ITEMS: dict[str, tuple[str, str]] = {
    "hammer handle": ("hammer", "hammer_handle"),
    "spray bottle button": ("spray_bottle", "spray_bottle_button"),
    "drill button": ("drill", "drill_button"),
    "flashlight switch": ("flashlight", "flashlight_switch"),
    "bottle head": ("bottle", "bottle_head"),
    "knife handle": ("knife", "knife_handle"),
    "mouse button": ("mouse", "mouse_button"),
    "valve head": ("valve", "valve_head"),
}
"""Query text -> (tool, ground-truth part) of the paper's Table I items."""

EVAL_SEED_BASE = {"heldout_scenes": 500000, "heldout_instances": 600000}
"""Scene seeds of the evaluation sets, disjoint from every training / validation seed."""

ALPHAS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.6)
GAMMAS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)


def _eval_scene(text: str, split: str, k: int, views: int):
    """The k-th evaluation scene of a query item: its tool plus two other library objects."""
    from stages.perception.dataset import render_spec
    from stages.scene.objects import list_objects
    from stages.scene.spec import random_scene

    tool = QUERY_ITEMS[text][0]
    others = [o for o in list_objects() if o != tool]
    for attempt in range(10):  # random_scene drops an object it cannot place: redraw
        seed = EVAL_SEED_BASE[split] + 1000 * list(QUERY_ITEMS).index(text) + 100 * attempt + k
        rng = np.random.default_rng(seed)
        pool = [tool] + [others[i] for i in rng.choice(len(others), 2, replace=False)]
        spec = random_scene(seed, "train" if split == "heldout_scenes" else "heldout_instances",
                            views=views, objects=pool, n_objects=(3, 3))
        if tool in [o.name for o in spec.objects]:
            return render_spec(spec, f"eval_{split}_{seed}_{views}")
    raise RuntimeError(f"evaluate_parts: could not place {tool} in 10 random scenes")


def _item_views(split: str, text: str, scenes_per_item: int, views: int):
    """(view key, scene, view index, object index) of every evaluation view of a query item.

    benchmark: the scenes of configs/scenes/ holding the item's tool, every 6th of their views;
    heldout_scenes / heldout_instances: `scenes_per_item` random scenes with `views` views.
    """
    tool = QUERY_ITEMS[text][0]
    if split == "benchmark":
        from stages.perception.dataset import render_spec
        from stages.scene.spec import list_scenes, load_scene

        for name in list_scenes():
            spec = load_scene(name)
            if tool not in [o.name for o in spec.objects]:
                continue
            scene = render_spec(spec, f"benchmark_{name}")
            for v in range(0, len(scene.rgb), 6):
                yield f"benchmark_{name}_{v}", scene, v, scene.objects.index(tool)
        return
    for k in range(scenes_per_item):
        scene = _eval_scene(text, split, k, views)
        for v in range(len(scene.rgb)):
            yield f"{split}_{text}_{k}_{v}", scene, v, scene.objects.index(tool)


def _gt_cells(mask: np.ndarray, stride: int, min_cover: float = 0.5) -> np.ndarray:
    H, W = mask.shape
    return mask.reshape(H // stride, stride, W // stride, stride).mean(axis=(1, 3)) >= min_cover


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    u = (a | b).sum()
    return float((a & b).sum() / u) if u else 0.0


@dataclass
class _View:
    """Descriptors of one evaluation view, computed once and reused by every head / alpha."""

    rgb: np.ndarray
    cands: list
    whole: object          # torch [n,2672] whole-image descriptors of every candidate
    crops: dict            # gamma -> torch [n,2672] padded-crop descriptors (see _crops)
    max_alpha: float       # crops exist for candidates with ratio < max_alpha
    base_parts: object     # torch [m,2672] plain box crops of the sub-segments
    base_fill: object      # torch [g,2672] per-cell descriptors
    grid_hw: tuple
    dense: np.ndarray


def _prepare_view(scene, v: int, stride: int, seed: int, max_alpha: float) -> _View:
    """Segment one view and compute its descriptors (independent of the query item)."""
    import torch

    from stages.perception.features import (ImageMaps, cell_descriptors, crop_descriptors,
                                            whole_image_descriptors)
    from stages.perception.segment import SegmentParams, segment_view

    rgb = scene.rgb[v]
    H, W = rgb.shape[:2]
    cands = segment_view(rgb, scene.depth[v], scene.K, SegmentParams(), seed=seed)
    maps = ImageMaps.of(rgb)
    subsegs = [c for i, c in enumerate(cands) if c.parent != i]
    return _View(rgb, cands, whole_image_descriptors(maps, cands), {}, max_alpha,
                 crop_descriptors(rgb, subsegs, 0.0, False, 128),
                 cell_descriptors(maps, (H, W)), tuple(maps.head.shape[-2:]),
                 maps.dense_map((H // stride, W // stride)))


def _cached_view(view_key: str, scene, v: int, stride: int, max_alpha: float,
                 gammas: tuple[float, ...]) -> _View:
    """_prepare_view with its crops for `gammas`, cached on disk under .cache/perception/."""
    import dataclasses

    import torch

    from stages.perception.dataset import CACHE, stable_key
    from stages.perception.segment import SEGMENTER_VERSION
    from stages.perception.training import DESCRIPTOR_VERSION

    key = stable_key({"view": view_key, "stride": stride, "max_alpha": max_alpha,
                      "v": DESCRIPTOR_VERSION, "segmenter": SEGMENTER_VERSION,
                      "crops": 2})  # 2: crops of every sub-segment (the part cover)
    path = CACHE / "evalviews" / f"{view_key}_{key}.pt"
    if path.exists():
        view = _View(**torch.load(path, weights_only=False))
        missing = [g for g in gammas if g not in view.crops]
    else:
        view, missing = _prepare_view(scene, v, stride, seed=v, max_alpha=max_alpha), list(gammas)
    for g in missing:
        _crops(view, g)
    if missing:
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({f.name: getattr(view, f.name) for f in dataclasses.fields(view)},
                   path.with_suffix(".tmp"))
        path.with_suffix(".tmp").rename(path)
    return view


def _crops(view: _View, gamma: float):
    """Padded-crop descriptors [n,2672] of every candidate that some alpha of the run can
    put on the part level (ratio < max_alpha, or any sub-segment: the part cover); zero rows
    for the others. Computed once per gamma."""
    import torch

    from stages.perception.features import crop_descriptors

    if gamma not in view.crops:
        idx = [i for i, c in enumerate(view.cands) if c.ratio < view.max_alpha or c.parent != i]
        full = torch.zeros(len(view.cands), 2672)
        if idx:
            full[idx] = crop_descriptors(view.rgb, [view.cands[i] for i in idx], gamma, True, 128)
        view.crops[gamma] = full
    return view.crops[gamma]


def _ours(encoder, view: _View, alpha: float, gamma: float, stride: int, cover: bool):
    from stages.perception.features import assemble_hse
    from stages.perception.select import select_levels

    oi, pi = select_levels(view.cands, alpha, cover)
    return assemble_hse(encoder, view.cands, oi, pi, view.whole, _crops(view, gamma)[pi],
                        view.rgb.shape[:2], stride, view.dense), pi


def _baseline(encoder, view: _View, stride: int):
    from stages.perception.features import assemble_baseline

    return assemble_baseline(encoder, view.cands, view.whole, view.base_parts,
                             view.base_fill, view.grid_hw, view.rgb.shape[:2], stride, view.dense)


def evaluate_parts(*, head_paths: list[str] | None = None, scenes_per_item: int = 2,
                   views: int = 3, stride: int = 4, alpha: float = 0.1, gamma: float = 0.4,
                   cover: bool = True, sweep: bool = True, figure_path: str | None = None,
                   sweep_png: str | None = None,
                   sets: tuple[str, ...] = ("benchmark", "heldout_scenes", "heldout_instances"),
                   text_prompts: str = "ensemble", n_threads: int = 1) -> dict:
    """Table I metrics of the 2D teacher features, ours (HSE) vs the GraspSplats baseline.

    For every query item and each set (benchmark: the evaluation scenes of configs/scenes/;
    heldout_scenes: new random scenes of the training instances; heldout_instances: new
    instances and colour styles), renders `scenes_per_item` scenes of `views` views, segments
    them class-agnostically, and scores the part-level relevance heatmap of the query text
    against the ground-truth part mask at feature resolution. Averages over the heads in
    head_paths (one per training seed; default: the committed head). Also reports mask recall
    (IoU >= 0.5), localisation top-1 and margin of the right region over the second best, and
    (sweep) the alpha x gamma grid of MAE and P_En on "flashlight switch", with the part
    cover off: the cover puts every sub-segment on the part level, so alpha no longer changes
    the part map and the sweep shows the select rule alone. text_prompts: how an item's part
    name becomes its query vector ("ensemble" as the query stage does, or "canonical": the
    item's text alone; stages/perception/prompts.py), the same for ours and the baseline.
    """
    import torch

    from stages.language.text_encoder import encode_texts
    from stages.perception.encoder import BuiltinEncoder, load_head
    from stages.perception.features import object_context

    torch.set_num_threads(n_threads)
    repo = Path(__file__).resolve().parents[2]
    head_paths = head_paths or [str(repo / "data" / "perception" / "head.pt")]
    encoders = [BuiltinEncoder(load_head(p)[0], crop_size=128) for p in head_paths] \
        if head_paths != ["none"] else []  # "none": only segment and cache the views
    negatives = encode_texts(list(NEGATIVES))
    queries = _item_queries(text_prompts)
    result: dict = {"settings": {"scenes_per_item": scenes_per_item, "views": views,
                                 "stride": stride, "alpha": alpha, "gamma": gamma,
                                 "part_cover": cover, "text_prompts": text_prompts,
                                 "heads": [str(p) for p in head_paths]}, "sets": {}}
    figure_view = None
    view_cache: dict = {}
    for split in sets:
        per_item: dict = {}
        recall_hits = recall_total = 0
        for qi, (text, (tool, part)) in enumerate(QUERY_ITEMS.items()):
            q = queries[qi]
            rows = {"ours": [], "baseline": []}
            loc = []  # per (head, view): (hit, margin)
            sweep_rows = {} if (sweep and text == "flashlight switch" and split == sets[0]) else None
            for view_key, scene, v, oi in _item_views(split, text, scenes_per_item, views):
                gt = (scene.object_id[v] == oi + 1) & (
                    scene.part_id[v] == (scene.part_names.index(part) + 1 if part in scene.part_names else -1))
                gt_cells = _gt_cells(gt, stride)
                if gt.sum() < 30 or not gt_cells.any():
                    continue
                if view_key not in view_cache:
                    view_cache[view_key] = _cached_view(
                        view_key, scene, v, stride, max(max(ALPHAS), alpha),
                        tuple(sorted(set(GAMMAS) | {gamma})) if sweep_rows is not None else (gamma,))
                view = view_cache[view_key]
                recall_total += 1
                ious = [_iou(c.mask, gt) for c in view.cands]
                recall_hits += max(ious, default=0.0) >= 0.5
                for enc in encoders:
                    ours, pi = _ours(enc, view, alpha, gamma, stride, cover)
                    base = _baseline(enc, view, stride)
                    rows["ours"].append(all_metrics(relevance(ours.part_features, q, negatives), gt_cells))
                    rows["baseline"].append(all_metrics(relevance(base.part_features, q, negatives), gt_cells))
                    # localisation among part-level regions: right region vs the best other
                    if pi:
                        cos = enc.embed(_crops(view, gamma)[pi],
                                        *object_context(view.cands, pi, view.whole)) @ q
                        right = [j for j, i in enumerate(pi) if ious[i] >= 0.5]
                        wrong = [j for j, i in enumerate(pi) if ious[i] < 0.5]
                        if right:
                            best_right = max(cos[j] for j in right)
                            best_wrong = max((cos[j] for j in wrong), default=-1.0)
                            loc.append((best_right > best_wrong, float(best_right - best_wrong)))
                        else:
                            loc.append((False, float("nan")))
                    if sweep_rows is not None:
                        for a in ALPHAS:
                            for g in GAMMAS:
                                f, _ = _ours(enc, view, a, g, stride, False)
                                m = all_metrics(relevance(f.part_features, q, negatives), gt_cells)
                                sweep_rows.setdefault((a, g), []).append((m["MAE"], m["P_En"]))
                if encoders and tool == "drill" and split == sets[0] and (
                        figure_view is None or gt.sum() > figure_view[1].sum()):
                    figure_view = (view, gt, text, encoders[0])  # the view showing most button
            item = {}
            for method, ms in rows.items():
                item[method] = {k: float(np.mean([m[k] for m in ms])) if ms else float("nan")
                                for k in METRICS}
            item["views"] = len(rows["ours"]) // max(len(encoders), 1)
            item["loc_top1"] = float(np.mean([h for h, _ in loc])) if loc else float("nan")
            margins = [m for _, m in loc if not np.isnan(m)]
            item["margin"] = float(np.mean(margins)) if margins else float("nan")
            item["better_on_all"] = all(
                (item["ours"][k] > item["baseline"][k]) == HIGHER_IS_BETTER[k] for k in METRICS)
            if sweep_rows is not None:
                item["sweep"] = {f"{a},{g}": [float(np.mean([r[0] for r in vals])),
                                              float(np.mean([r[1] for r in vals]))]
                                 for (a, g), vals in sweep_rows.items()}
            per_item[text] = item
        result["sets"][split] = {"items": per_item,
                                 "mask_recall": recall_hits / max(recall_total, 1),
                                 "gt_parts": recall_total}
    if figure_path and figure_view is not None:
        _relevance_figure(figure_view, negatives, alpha, gamma, stride, figure_path, cover,
                          text_prompts)
    sw = result["sets"][sets[0]]["items"].get("flashlight switch", {}).get("sweep")
    if sweep_png and sw:
        _sweep_figure(sw, sweep_png)
    return result


def _item_queries(text_prompts: str) -> np.ndarray:
    """Query vectors [len(QUERY_ITEMS), D] of the Table I items, in QUERY_ITEMS order."""
    from stages.language.text_encoder import encode_texts
    from stages.perception.prompts import name_embeddings

    if text_prompts == "canonical":       # the item's own text ("spray bottle button")
        return encode_texts(list(QUERY_ITEMS))
    return name_embeddings([part for _, part in QUERY_ITEMS.values()], text_prompts)


def _relevance_figure(figure_view, negatives, alpha, gamma, stride, path, cover=True,
                      text_prompts="ensemble"):
    """Object- and part-level relevance of ours and the baseline on one drill view (Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stages.perception.prompts import name_embeddings

    view, gt, text, enc = figure_view
    q_obj = name_embeddings(["drill"], text_prompts)[0]
    q_part = _item_queries(text_prompts)[list(QUERY_ITEMS).index(text)]
    ours, _ = _ours(enc, view, alpha, gamma, stride, cover)
    base = _baseline(enc, view, stride)
    panels = [("RGB", view.rgb), ("ground truth: drill button", gt.astype(float)),
              ("ours: object 'drill'", relevance(ours.object_features, q_obj, negatives)),
              (f"ours: part '{text}'", relevance(ours.part_features, q_part, negatives)),
              ("baseline: object 'drill'", relevance(base.object_features, q_obj, negatives)),
              (f"baseline: part '{text}'", relevance(base.part_features, q_part, negatives))]
    fig, axes = plt.subplots(1, 6, figsize=(18, 2.8))
    for ax, (title, img) in zip(axes, panels):
        ax.imshow(img, cmap=None if img.ndim == 3 else "turbo", vmin=0 if img.ndim == 2 else None,
                  vmax=1 if img.ndim == 2 else None)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _sweep_figure(sweep: dict, path: str):
    """Heatmaps of MAE and P_En over alpha x gamma (the paper's Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = np.array([[sweep[f"{a},{g}"] for g in GAMMAS] for a in ALPHAS])  # [A,G,2]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, k, name in ((axes[0], 0, "MAE (lower better)"), (axes[1], 1, "P_En (higher better)")):
        im = ax.imshow(grid[..., k], cmap="viridis", origin="lower")
        ax.set_xticks(range(len(GAMMAS)), [str(g) for g in GAMMAS])
        ax.set_yticks(range(len(ALPHAS)), [str(a) for a in ALPHAS])
        ax.set_xlabel("gamma")
        ax.set_ylabel("alpha")
        ax.set_title(f"flashlight switch, part cover off: {name}", fontsize=9)
        for i in range(len(ALPHAS)):
            for j in range(len(GAMMAS)):
                ax.text(j, i, f"{grid[i, j, k]:.2f}", ha="center", va="center", fontsize=7, color="w")
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _portable(settings: dict) -> dict:
    """Settings with the head paths relative to the repository (a checkout's or worktree's
    absolute path says nothing to a reader)."""
    repo = Path(__file__).resolve().parents[2]

    def short(p: str) -> str:
        path = Path(p)
        return str(path.relative_to(repo)) if path.is_relative_to(repo) else p
    return {**settings, "heads": [short(p) for p in settings.get("heads", [])]}


def report_markdown(result: dict, command: str) -> str:
    """docs/results/parts.md from an evaluate_parts result."""
    lines = ["# Part-level relevance (paper Table I) on held-out scenes", "",
             f"Command: `{command}`", "",
             "Head training (the committed head, data/perception/head.pt, and its key in "
             "head.json): `OMP_WAIT_POLICY=PASSIVE python -m stages.perception.training`; "
             "the other seeds: `... --seed 1 --out .cache/perception/heads/rseed1` (and 2) (same recipe, "
             "cached descriptors). Evaluation scenes: configs/scenes/*.yaml (benchmark, never "
             "trained on) and random scenes with seeds >= 500000.", "",
             f"Settings: {_portable(result['settings'])}", "",
             "Heatmaps: part-level feature maps (2D teacher features, 80 x 60) scored with the",
             "LERF relevance against canonical negatives, times the feature norm (pixels without a",
             "feature carry no heat); ground truth: the rendered part mask at the same resolution.",
             "Ours = HSE (alpha select, gamma-padded mask-pooled crops painted on the mask,",
             "background zero); baseline = GraspSplats recipe on the same encoder (plain box crops",
             "pasted into the box, no select, no padding, no background zeroing). Means over views",
             "and the heads of all training seeds.", "",
             "**Select rule** (stages/perception/select.py): every class-agnostic mask m belongs to",
             "an object candidate O (the whole-object mask it was cut from; an object belongs to",
             "itself). r(m) = |m| / |box(O)|. m is part-level iff r(m) < alpha, else object-level.",
             "Whole objects fill much of their own box (r ~ 0.4-0.9); functional parts (trigger,",
             "switch, button, cap) cover a small share of it; a larger alpha sends larger",
             "sub-segments (handles, bodies) to the part level as well. With the part cover",
             "(settings `part_cover`, the masks stage's default) the object-level sub-segments are",
             "drawn on the part level too, beneath the part-level masks, so a large part is not",
             "blank there; whole objects never are.", "",
             "Localisation top-1 / margin: among the part-level regions of a view, does the region",
             "overlapping the ground-truth part (IoU >= 0.5) have the highest cosine to the query,",
             "and by how much it beats the best other region (no such region = a miss).", ""]
    import json
    from pathlib import Path

    lines += ["## Encoder: text-to-region retrieval on validation scenes (ground-truth masks)", "",
              "Top-1 of each region's embedding among the canonical names of all "
              "object and part classes of the library, and (in level) among the names of its "
              "own level only: object names for objects, part names for parts, as the "
              "hierarchical query uses them (random training-split scenes with seeds "
              "never trained on; data/perception/head.json).", "",
              "| head | key | object, padded crop | object, in level | part, padded crop | "
              "part, in level | part, plain box | part, whole image | train regions | seconds |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    columns = ("val_top1_object_padded", "val_top1_object_padded_in_level", "val_top1_part_padded",
               "val_top1_part_padded_in_level", "val_top1_part_box", "val_top1_part_whole")
    rows = []
    for hp in result["settings"]["heads"]:
        meta = Path(hp).with_suffix(".json")
        if meta.exists():
            m = json.loads(meta.read_text())
            mm = m["metrics"]
            rows.append([mm.get(c, float("nan")) for c in columns])
            cells = " | ".join(f"{v:.3f}" for v in rows[-1])
            lines.append(f"| {Path(hp).parent.name}/{Path(hp).name} (seed {m['recipe']['seed']}) | "
                         f"{m['key']} | {cells} | {mm['train_regions']} | "
                         f"{mm['total_seconds']:.0f} |")
    if len(rows) > 1:
        cells = " | ".join(f"**{v:.3f}**" for v in np.mean(rows, axis=0))
        lines.append(f"| **mean** | | {cells} | | |")
    lines.append("")
    for split, data in result["sets"].items():
        lines += [f"## {split}", "",
                  f"Class-agnostic mask recall of the queried ground-truth parts (IoU >= 0.5): "
                  f"{data['mask_recall']:.2f} over {data['gt_parts']} part views.", "",
                  "| item | views | MAE ours / base | P_En ours / base | KLD ours / base | "
                  "SIM ours / base | NSS ours / base | better on all | loc. top-1 | margin |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for item, d in data["items"].items():
            o, b = d["ours"], d["baseline"]
            cells = " | ".join(f"{o[k]:.3f} / {b[k]:.3f}" for k in METRICS)
            lines.append(f"| {item} | {d['views']} | {cells} | {'yes' if d['better_on_all'] else 'no'} "
                         f"| {d['loc_top1']:.2f} | {d['margin']:.3f} |")
        means_o = {k: np.nanmean([d["ours"][k] for d in data["items"].values()]) for k in METRICS}
        means_b = {k: np.nanmean([d["baseline"][k] for d in data["items"].values()]) for k in METRICS}
        lines.append("| **mean** | | " + " | ".join(f"**{means_o[k]:.3f} / {means_b[k]:.3f}**"
                                                   for k in METRICS) + " | | | |")
        lines.append("")
        sw = data["items"].get("flashlight switch", {}).get("sweep")
        if sw:
            lines += ["Alpha x gamma sweep on \"flashlight switch\" (MAE / P_En), part cover "
                      "off: the select rule alone. With the cover every sub-segment is on the "
                      "part level whatever alpha is (alpha then decides only the object level, "
                      "where whole objects are drawn on top), so the part map, and this grid, "
                      "would not change with alpha; the cover's own value is the table above.", "",
                      "| alpha \\ gamma | " + " | ".join(str(g) for g in GAMMAS) + " |",
                      "|---|" + "---|" * len(GAMMAS)]
            for a in ALPHAS:
                lines.append(f"| {a} | " + " | ".join(
                    f"{sw[f'{a},{g}'][0]:.3f} / {sw[f'{a},{g}'][1]:.3f}" for g in GAMMAS) + " |")
            lines.append("")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    import argparse
    import json
    import os
    import sys

    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch loads (shared CPUs)
    ap = argparse.ArgumentParser(description="evaluate_parts: Table I metrics, ours vs baseline")
    ap.add_argument("--heads", nargs="*", default=None, help="head .pt files (one per seed)")
    ap.add_argument("--scenes-per-item", type=int, default=2)
    ap.add_argument("--views", type=int, default=3)
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--no-part-cover", action="store_true",
                    help="part level = masks with r < alpha only (select.py)")
    ap.add_argument("--text-prompts", choices=("ensemble", "canonical"), default="ensemble",
                    help="query vector of an item: its part name's phrase ensemble or its text")
    ap.add_argument("--out", default=None, help="markdown report")
    ap.add_argument("--json", default=None, help="raw result JSON")
    ap.add_argument("--figure", default=None, help="relevance picture PNG (drill)")
    ap.add_argument("--sweep-png", default=None)
    ap.add_argument("--sets", nargs="*", default=["benchmark", "heldout_scenes", "heldout_instances"])
    args = ap.parse_args()
    res = evaluate_parts(head_paths=args.heads, scenes_per_item=args.scenes_per_item,
                         views=args.views, cover=not args.no_part_cover,
                         sweep=not args.no_sweep, figure_path=args.figure,
                         sweep_png=args.sweep_png, sets=tuple(args.sets),
                         text_prompts=args.text_prompts)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    if args.out:
        with open(args.out, "w") as f:
            f.write(report_markdown(res, "python -m stages.metrics.parts " + " ".join(sys.argv[1:])))
    print(json.dumps({s: {i: {"ours_P_En": d["ours"]["P_En"], "base_P_En": d["baseline"]["P_En"]}
                          for i, d in v["items"].items()} for s, v in res["sets"].items()}, indent=1))
