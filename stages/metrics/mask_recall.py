"""Recall of the class-agnostic segmenter: every ground-truth object and part of a view
against the candidates of `segment_view` (IoU >= 0.5), per class and overall.

    python -m stages.metrics.mask_recall --set tuning|benchmark [--param NAME=VALUE ...]
        [--features [--head HEAD.pt]] [--json]

tuning: random training-split scenes (seeds 900000-900015, 3 views each), disjoint from every
training, validation and evaluation seed: the segmenter's parameters are chosen here.
benchmark: every 3rd view of the evaluation scenes of configs/scenes/ (reported, never tuned on).
Objects and parts smaller than MIN_GT_PX pixels in a view are not counted.

--features also scores the HSE teacher built on those masks with the committed head (alpha
0.1, gamma 0.4, stride 4): object-name accuracy (share of an object's feature cells whose
nearest knowledge-base tool name is its own) and part-name accuracy (share of a part's cells
whose part feature is nearest its own name among its tool's part names; cells without a part
feature count as wrong), each averaged over (object or part, view). Names are encoded as the
query stage does by default (phrase ensembles, stages/perception/prompts.py).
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
    from stages.metrics.parts import _iou

    return max((_iou(m, gt) for m in masks), default=0.0)


class _TeacherScorer:
    """Name accuracy of the HSE teacher features of one view (see the module docstring)."""

    def __init__(self, stride: int = 4, head_path: str | None = None):
        import torch

        from stages.language.knowledge import load_kb
        from stages.masks import MasksParams, load_builtin_encoder
        from stages.perception.prompts import name_embeddings

        torch.set_num_threads(1)
        params = MasksParams() if head_path is None else MasksParams(head_path=head_path,
                                                                     head_key="")
        self.encoder, _ = load_builtin_encoder(params)
        self.tools = sorted(load_kb().tools)
        # names as the query stage encodes them (its default text_prompts)
        self.tool_text = name_embeddings(self.tools)
        self.encode, self.stride = name_embeddings, stride
        self._part_texts: dict = {}   # tool's part names -> their embeddings

    def _cells(self, mask: np.ndarray) -> np.ndarray:
        from stages.metrics.parts import _gt_cells

        return _gt_cells(mask, self.stride).reshape(-1)

    def _part_text(self, parts: tuple[str, ...]) -> np.ndarray:
        if parts not in self._part_texts:
            self._part_texts[parts] = self.encode(list(parts))
        return self._part_texts[parts]

    def score(self, rgb, cands, object_id, part_id, names, part_names) -> dict:
        from stages.perception.features import hse_view

        view = hse_view(self.encoder, rgb, cands, 0.1, 0.4, self.stride)
        obj = view.object_features.reshape(-1, view.object_features.shape[-1])
        part = view.part_features.reshape(-1, view.part_features.shape[-1])
        out = {"object": [], "part": []}
        for oi, tool in enumerate(names):
            cells = self._cells(object_id == oi + 1)
            if tool not in self.tools or cells.sum() < 3:
                continue
            f = obj[cells]
            f = f[np.linalg.norm(f, axis=1) > 0]
            right = np.argmax(f @ self.tool_text.T, axis=1) == self.tools.index(tool)
            out["object"].append(float(right.mean()) if len(f) else 0.0)
            own = tuple(p for p in part_names if p.startswith(tool + "_"))
            if len(own) < 2:
                continue
            text = self._part_text(own)
            for j, p in enumerate(own):
                pc = self._cells((object_id == oi + 1) & (part_id == part_names.index(p) + 1))
                if pc.sum() < 2:
                    continue
                f = part[pc]
                has = np.linalg.norm(f, axis=1) > 0   # no part feature: wrong
                out["part"].append(float((np.argmax(f @ text.T, axis=1) == j)[has].sum()
                                         / len(f)))
        return out


def mask_recall(which: str, params=None, features: bool = False,
                head_path: str | None = None) -> dict:
    """Object and part recall (IoU >= 0.5) of the segmenter with `params` (SegmentParams);
    with features, the teacher's name accuracies too (head_path: that head instead of the
    committed one)."""
    from stages.perception.segment import SegmentParams, segment_view

    params = params or SegmentParams()
    objects, parts = defaultdict(list), defaultdict(list)
    names_hit = {"object": [], "part": []}
    n_candidates = []
    scorer = _TeacherScorer(head_path=head_path) if features else None
    for i, (rgb, depth, K, object_id, part_id, names, part_names) in enumerate(_views(which)):
        cands = segment_view(rgb, depth, K, params, seed=i)
        n_candidates.append(len(cands))
        if scorer is not None:
            for level, hits in scorer.score(rgb, cands, object_id, part_id, names,
                                            part_names).items():
                names_hit[level].extend(hits)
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

    out = {"set": which, "params": dataclasses.asdict(params), "objects": summary(objects),
           "parts": summary(parts), "candidates_per_view": float(np.mean(n_candidates))}
    if features:
        out["teacher_name_accuracy"] = {k: float(np.mean(v)) if v else float("nan")
                                        for k, v in names_hit.items()}
    return out


def main(argv=None) -> None:
    from stages.perception.segment import SegmentParams

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", dest="which", default="tuning", choices=("tuning", "benchmark"))
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="SegmentParams override, e.g. lightness_weight=1.0")
    ap.add_argument("--features", action="store_true",
                    help="also the teacher's object- and part-name accuracy (committed head)")
    ap.add_argument("--head", default=None, help="with --features: this head.pt instead")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    base = SegmentParams()
    overrides = {}
    for item in args.param:
        name, _, value = item.partition("=")
        if not hasattr(base, name):
            raise SystemExit(f"mask_recall: SegmentParams has no field {name!r}")
        overrides[name] = type(getattr(base, name))(value)
    result = mask_recall(args.which, dataclasses.replace(base, **overrides), args.features,
                         args.head)
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for level in ("objects", "parts"):
        r = result[level]
        print(f"{level}: recall {r['recall']:.3f} over {r['n']}; " + ", ".join(
            f"{k} {h}/{n}" for k, (h, n) in r["per_class"].items()))
    print(f"candidates per view: {result['candidates_per_view']:.1f}")
    if args.features:
        acc = result["teacher_name_accuracy"]
        print(f"teacher name accuracy: objects {acc['object']:.3f}, parts {acc['part']:.3f}")


if __name__ == "__main__":
    main()
