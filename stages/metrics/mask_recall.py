"""Recall of the class-agnostic segmenter: every ground-truth object and part of a view
against the candidates of `segment_view` (IoU >= 0.5), per class and overall.

    python -m stages.metrics.mask_recall --set tuning|benchmark [--param NAME=VALUE ...] [--json]

tuning: random training-split scenes (seeds 900000-900015, 3 views each), disjoint from every
training, validation and evaluation seed: the segmenter's parameters are chosen here.
benchmark: every 3rd view of the evaluation scenes of configs/scenes/ (reported, never tuned on).
Objects and parts smaller than MIN_GT_PX pixels in a view are not counted.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from collections import defaultdict

import numpy as np

MIN_GT_PX = 30
TUNING_SEEDS = range(900000, 900016)


def _views(which: str):
    """(rgb, depth, K, object_id, part_id, object names, part names) of every view of a set."""
    from stages.perception.dataset import render_spec
    from stages.scene.spec import list_scenes, load_scene, random_scene

    if which == "tuning":
        scenes = [render_spec(random_scene(s, "train", views=3, n_objects=(3, 5)), f"segtune_{s}")
                  for s in TUNING_SEEDS]
        picks = [(sc, v) for sc in scenes for v in range(len(sc.rgb))]
    elif which == "benchmark":
        scenes = [render_spec(load_scene(n), f"benchmark_{n}") for n in list_scenes()]
        picks = [(sc, v) for sc in scenes for v in range(0, len(sc.rgb), 3)]
    else:
        raise ValueError(f"mask_recall: unknown set {which!r} (tuning or benchmark)")
    for sc, v in picks:
        yield sc.rgb[v], sc.depth[v], sc.K, sc.object_id[v], sc.part_id[v], sc.objects, sc.part_names


def _best_iou(gt: np.ndarray, masks: list[np.ndarray]) -> float:
    return max(((gt & m).sum() / (gt | m).sum() for m in masks), default=0.0)


def mask_recall(which: str, params=None) -> dict:
    """Object and part recall (IoU >= 0.5) of the segmenter with `params` (SegmentParams)."""
    from stages.perception.segment import SegmentParams, segment_view

    params = params or SegmentParams()
    objects, parts = defaultdict(list), defaultdict(list)
    n_candidates = []
    for i, (rgb, depth, K, object_id, part_id, names, part_names) in enumerate(_views(which)):
        cands = segment_view(rgb, depth, K, params, seed=i)
        n_candidates.append(len(cands))
        whole = [c.mask for j, c in enumerate(cands) if c.parent == j]
        every = [c.mask for c in cands]
        for oi, name in enumerate(names):
            om = object_id == oi + 1
            if om.sum() < MIN_GT_PX:
                continue
            objects[name].append(_best_iou(om, whole) >= 0.5)
            for pi, part in enumerate(part_names):
                pm = om & (part_id == pi + 1)
                if part.startswith(name + "_") and pm.sum() >= MIN_GT_PX:
                    parts[part].append(_best_iou(pm, every) >= 0.5)

    def summary(table):
        hits = [h for v in table.values() for h in v]
        return {"recall": float(np.mean(hits)) if hits else float("nan"), "n": len(hits),
                "per_class": {k: [int(sum(v)), len(v)] for k, v in sorted(table.items())}}

    return {"set": which, "params": dataclasses.asdict(params), "objects": summary(objects),
            "parts": summary(parts), "candidates_per_view": float(np.mean(n_candidates))}


def main(argv=None) -> None:
    from stages.perception.segment import SegmentParams

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", dest="which", default="tuning", choices=("tuning", "benchmark"))
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="SegmentParams override, e.g. lightness_weight=1.0")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    base = SegmentParams()
    overrides = {}
    for item in args.param:
        name, _, value = item.partition("=")
        if not hasattr(base, name):
            raise SystemExit(f"mask_recall: SegmentParams has no field {name!r}")
        overrides[name] = type(getattr(base, name))(value)
    result = mask_recall(args.which, dataclasses.replace(base, **overrides))
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for level in ("objects", "parts"):
        r = result[level]
        print(f"{level}: recall {r['recall']:.3f} over {r['n']}; " + ", ".join(
            f"{k} {h}/{n}" for k, (h, n) in r["per_class"].items()))
    print(f"candidates per view: {result['candidates_per_view']:.1f}")


if __name__ == "__main__":
    main()
