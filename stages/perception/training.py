"""Training of the builtin head: a pipeline target whose key is the hash of its recipe.

    python -m stages.perception.training            # renders (cached), trains, writes
                                                    # data/perception/head.pt + head.json

The recipe (DEFAULT_RECIPE) fixes the data (random training scenes: seeds, views, split), the
augmentations, the head and the optimiser; `recipe_key(recipe)` hashes it together with the
descriptor code version. Evaluation scenes (configs/scenes/*.yaml) are never rendered here.
"""
from __future__ import annotations

import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from stages.perception.context import GEOMETRY_DIM, head_rows
from stages.perception.dataset import (CACHE, REPO, VARIANT_BOX, VARIANT_PADDED, VARIANT_WHOLE,
                                       gt_regions, render_random_scene, stable_key)

DESCRIPTOR_VERSION = 1
"""Bump when backbone, crop or descriptor code changes what a cached descriptor holds."""
TRAINING_SET_VERSION = 2
"""Bump when scene_descriptors' outputs change (2: each row's region geometry)."""

DEFAULT_RECIPE = {
    "split": "train",
    "train_seeds": [0, 480],
    "val_seeds": [100000, 100020],
    "views": 3,
    "crop_size": 128,
    "gamma_range": [0.0, 0.6],
    "mask_jitter_px": 2,
    "box_jitter": 0.1,
    "brightness": 0.2,
    "hidden": 512,
    "dropout": 0.5,
    "parent_context": True,
    "geometry": True,
    "epochs": 25,
    "batch": 256,
    "lr": 1e-3,
    "weight_decay": 0.05,
    "temperature": 0.05,
    "seed": 0,
}
"""Optional key: "proposal_purity" (0-1): the segmenter's candidates of every training view as
extra rows (proposal_descriptors); absent, as here, ground-truth regions only."""


def recipe_key(recipe: dict) -> str:
    """The training target's key: hash of the recipe and the descriptor code version."""
    return stable_key({"recipe": recipe, "descriptor_version": DESCRIPTOR_VERSION,
                       "training_set_version": TRAINING_SET_VERSION})


def class_names() -> list[str]:
    """Every object name and every part name of the object library, sorted."""
    from stages.scene.objects import get_object, list_objects

    names = set(list_objects())
    for o in list_objects():
        names.update(get_object(o).parts)
    return sorted(names)


def _jitter_mask(mask: np.ndarray, rng: np.random.Generator, px: int) -> np.ndarray:
    from scipy import ndimage

    k = int(rng.integers(-px, px + 1))
    if k > 0:
        return ndimage.binary_dilation(mask, iterations=k)
    if k < 0:
        eroded = ndimage.binary_erosion(mask, iterations=-k)
        return eroded if eroded.sum() >= 4 else mask
    return mask


def _jitter_box(box, rng: np.random.Generator, frac: float, W: int, H: int):
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    d = rng.uniform(-frac, frac, 4) * np.array([w, h, w, h])
    nb = (int(np.clip(x0 + d[0], 0, W - 1)), int(np.clip(y0 + d[1], 0, H - 1)),
          int(np.clip(x1 + d[2], 1, W)), int(np.clip(y1 + d[3], 1, H)))
    if nb[2] - nb[0] < 2 or nb[3] - nb[1] < 2:
        return box
    return nb


def proposal_regions(rgb: np.ndarray, depth: np.ndarray, K: np.ndarray, object_id: np.ndarray,
                     part_id: np.ndarray, objects: list[str], part_names: list[str],
                     purity: float, seed: int) -> list[tuple[str, np.ndarray, str]]:
    """The class-agnostic segmenter's candidates of one view labelled from the ground truth,
    in gt_regions' form and order (each object, then its parts).

    At inference the part level paints every sub-segment the segmenter finds (fragments of a
    body, half a button), not the ground-truth parts the head trains on: these rows teach the
    head what such fragments look like. An object candidate is labelled by its majority
    ground-truth object and kept (with its sub-segments) when at least `purity` of its pixels
    are that object's; a sub-segment by its majority part of that object when at least
    `purity` of its pixels are that part's (sub-segments on unlabelled pixels are dropped).
    """
    from stages.perception.segment import SegmentParams, segment_view

    cands = segment_view(rgb, depth, K, SegmentParams(), seed=seed)
    labels: dict[int, int] = {}                         # object candidate -> object id
    out: dict[int, list] = {}
    for i, c in enumerate(cands):
        if c.parent != i:
            continue
        counts = np.bincount(object_id[c.mask], minlength=len(objects) + 1)
        best = int(np.argmax(counts))
        if best > 0 and counts[best] >= purity * c.mask.sum():
            labels[i] = best
            out[i] = [(objects[best - 1], c.mask, "object")]
    for i, c in enumerate(cands):
        if c.parent == i or c.parent not in labels:
            continue
        inside = part_id[c.mask & (object_id == labels[c.parent])]
        counts = np.bincount(inside, minlength=len(part_names) + 1)
        counts[0] = 0                                   # unlabelled pixels name no part
        best = int(np.argmax(counts))
        if best > 0 and counts[best] >= purity * c.mask.sum():
            out[c.parent].append((part_names[best - 1], c.mask, "part"))
    return [r for i in sorted(out) for r in out[i]]


def _view_rows(rgb: np.ndarray, regions: list, recipe: dict, rng: np.random.Generator,
               augment: bool, jitter_masks: bool) -> tuple[list[np.ndarray], list]:
    """Descriptor rows of one view's regions, in the layout parent_rows reads: a padded and a
    box crop per region, then one whole-image row per region. Returns (descriptor arrays,
    [(label, variant, level, geometry) per row])."""
    import torch

    from stages.perception.context import region_geometry
    from stages.perception.crops import crop_resize, mask_box, pad_box
    from stages.perception.encoder import backbone_maps, descriptors

    H, W = rgb.shape[:2]
    img = torch.from_numpy(rgb).permute(2, 0, 1)[None].float() / 255.0
    dense_full, head_full = backbone_maps(img)
    crops, crop_masks, rows = [], [], []
    whole_masks, whole_boxes, whole_rows = [], [], []
    for name, mask, level in regions:  # each object, then its parts
        m = _jitter_mask(mask, rng, recipe["mask_jitter_px"]) if jitter_masks else mask
        parent_mask = m if level == "object" else parent_mask
        geometry = region_geometry(m, parent_mask)
        box = mask_box(m)
        if augment:
            box = _jitter_box(box, rng, recipe["box_jitter"], W, H)
        gamma = float(rng.uniform(*recipe["gamma_range"])) if augment else 0.4
        c, cm = crop_resize(rgb, m, pad_box(box, gamma, W, H), recipe["crop_size"])
        crops.append(c), crop_masks.append(cm)
        c, cm = crop_resize(rgb, m, box, recipe["crop_size"])
        crops.append(c), crop_masks.append(torch.ones_like(cm))
        rows += [(name, VARIANT_PADDED, level, geometry), (name, VARIANT_BOX, level, geometry)]
        whole_masks.append(torch.from_numpy(m.astype(np.float32)))
        whole_boxes.append(box)
        whole_rows.append((name, VARIANT_WHOLE, level, geometry))
    dense, head = backbone_maps(torch.stack(crops))
    n = len(whole_masks)
    desc = [descriptors(dense, head, torch.stack(crop_masks)).numpy(),
            descriptors(dense_full.expand(n, -1, -1, -1), head_full.expand(n, -1, -1, -1),
                        torch.stack(whole_masks),
                        torch.tensor(whole_boxes, dtype=torch.float32)).numpy()]
    return desc, rows + whole_rows


def _descriptor_set(desc: list[np.ndarray], rows: list) -> dict[str, np.ndarray]:
    return {"desc": np.concatenate(desc).astype(np.float16) if desc else
            np.zeros((0, 2672), np.float16),
            "label": np.array([r[0] for r in rows]),
            "variant": np.array([r[1] for r in rows], np.int8),
            "level": np.array([r[2] for r in rows]),
            "geometry": np.array([r[3] for r in rows], np.float32).reshape(-1, GEOMETRY_DIM)}


def _cached(path: Path, build) -> dict[str, np.ndarray]:
    """The descriptor set stored at path, else build() written there atomically."""
    if path.exists():
        d = np.load(path)
        return {k: d[k] for k in d.files}
    res = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, **res)
    tmp.rename(path)
    return res


def _brightened(rgb: np.ndarray, rng: np.random.Generator, brightness: float) -> np.ndarray:
    return np.clip(rgb.astype(np.float32) * rng.uniform(1 - brightness, 1 + brightness),
                   0, 255).astype(np.uint8)


def _scene_rows(seed: int, rng_tag: int, recipe: dict, split: str, view_regions,
                augment: bool, jitter_masks: bool) -> dict[str, np.ndarray]:
    """Descriptor set of one random scene: view_regions(scene, v, rng) gives each view's
    (image, regions) or None to skip it; its rng draws come before the view's crops'."""
    import torch

    torch.set_num_threads(1)
    rng = np.random.default_rng([seed, rng_tag])
    scene = render_random_scene(seed, split, recipe["views"])
    desc, rows = [], []
    for v in range(len(scene.rgb)):
        got = view_regions(scene, v, rng)
        if got is None:
            continue
        d, r = _view_rows(*got, recipe, rng, augment, jitter_masks)
        desc += d
        rows += r
    return _descriptor_set(desc, rows)


def scene_descriptors(seed: int, recipe: dict, split: str, augment: bool) -> dict[str, np.ndarray]:
    """Descriptors of every ground-truth region of one random scene, in all three variants.

    Returns desc float16 [N,2672], label (class name) [N], variant int8 [N], level [N],
    geometry float32 [N,7] (the region's layout in its object, context.region_geometry, from
    the same jittered masks).
    Cached under .cache/perception/desc/<data key>/.
    """
    data_key = stable_key({k: recipe[k] for k in ("views", "crop_size", "gamma_range",
                                                  "mask_jitter_px", "box_jitter", "brightness")}
                          | {"v": DESCRIPTOR_VERSION, "set": TRAINING_SET_VERSION,
                             "augment": augment})

    def view_regions(scene, v, rng):
        regions = gt_regions(scene, v)
        if not regions:
            return None
        rgb = _brightened(scene.rgb[v], rng, recipe["brightness"]) if augment else scene.rgb[v]
        return rgb, regions

    return _cached(CACHE / "desc" / data_key / f"{split}_{seed}.npz", lambda: _scene_rows(
        seed, 7, recipe, split, view_regions, augment, jitter_masks=augment))


PROPOSAL_SET_VERSION = 1
"""Bump when proposal_descriptors' outputs change."""


def proposal_descriptors(seed: int, recipe: dict, split: str) -> dict[str, np.ndarray]:
    """Descriptors of the segmenter's labelled candidates (proposal_regions, purity
    recipe["proposal_purity"]) of one random scene, augmented like the ground-truth rows
    except for the mask jitter (these masks are the segmenter's own). Same layout as
    scene_descriptors; cached under .cache/perception/desc/<data key>/."""
    from stages.perception.segment import SEGMENTER_VERSION

    data_key = stable_key({k: recipe[k] for k in ("views", "crop_size", "gamma_range",
                                                  "box_jitter", "brightness", "proposal_purity")}
                          | {"v": DESCRIPTOR_VERSION, "proposals": PROPOSAL_SET_VERSION,
                             "segmenter": SEGMENTER_VERSION})

    def view_regions(scene, v, rng):
        rgb = _brightened(scene.rgb[v], rng, recipe["brightness"])
        regions = proposal_regions(rgb, scene.depth[v], scene.K, scene.object_id[v],
                                   scene.part_id[v], scene.objects, scene.part_names,
                                   recipe["proposal_purity"], seed=v)
        return (rgb, regions) if regions else None

    return _cached(CACHE / "desc" / data_key / f"proposals_{split}_{seed}.npz", lambda: _scene_rows(
        seed, 11, recipe, split, view_regions, augment=True, jitter_masks=False))


def parent_rows(variant: np.ndarray, level: np.ndarray) -> np.ndarray:
    """Row of each region's object context in a descriptor set: its object's whole-image row.

    scene_descriptors writes, view after view, 2n crop rows (padded, box per region) and then
    n whole-image rows, regions in gt_regions order (each object followed by its parts); an
    object is its own parent, and a region's three rows share that object's whole-image row.
    """
    parent = np.full(len(variant), -1, np.int64)
    i, n = 0, len(variant)
    while i < n:
        j = i
        while j < n and variant[j] != VARIANT_WHOLE:
            j += 1
        k = j
        while k < n and variant[k] == VARIANT_WHOLE:
            k += 1
        if j - i != 2 * (k - j):
            raise ValueError(f"training: {j - i} crop rows but {k - j} whole-image rows in a view")
        current = -1
        for q, w in enumerate(range(j, k)):
            if level[w] == "object":
                current = w
            if current < 0:
                raise ValueError("training: a part row comes before any object row in its view")
            parent[[w, i + 2 * q, i + 2 * q + 1]] = current
        i = k
    return parent


def head_inputs(data: dict[str, np.ndarray], recipe: dict) -> np.ndarray:
    """float32 head inputs of a descriptor set: the descriptors, then their object's
    whole-image descriptor (recipe parent_context) and their geometry (recipe geometry)."""
    desc = data["desc"].astype(np.float32)
    parent = desc[parent_rows(data["variant"], data["level"])] if recipe.get("parent_context") \
        else desc
    return head_rows(desc, parent, data["geometry"], bool(recipe.get("parent_context")),
                     bool(recipe.get("geometry")))


def _job(args):
    seed, recipe, split, augment = args
    rows = scene_descriptors(seed, recipe, split, augment)
    if augment and recipe.get("proposal_purity"):    # training rows only: validation stays
        extra = proposal_descriptors(seed, recipe, split)  # on the ground-truth regions
        rows = {k: np.concatenate([rows[k], extra[k]]) for k in rows}
    return rows


def build_set(seeds: range, recipe: dict, split: str, augment: bool, workers: int = 2
              ) -> dict[str, np.ndarray]:
    """Descriptors of many scenes, rendered in `workers` processes (cached per scene)."""
    from tqdm import tqdm

    jobs = [(s, recipe, split, augment) for s in seeds]
    parts = []
    if workers > 1:
        import multiprocessing as mp

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
            for r in tqdm(pool.map(_job, jobs), total=len(jobs), desc=f"{split} scenes",
                          file=sys.stderr, disable=None):
                parts.append(r)
    else:
        parts = [_job(j) for j in tqdm(jobs, desc=f"{split} scenes", file=sys.stderr, disable=None)]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def phrase_table(names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(text embeddings float32 [T,384], class index int [T]) of every training phrase."""
    from stages.language.text_encoder import encode_texts
    from stages.perception.vocab import phrases_for

    texts, owner = [], []
    for i, n in enumerate(names):
        for p in phrases_for(n):
            texts.append(p)
            owner.append(i)
    return encode_texts(texts), np.array(owner)


def level_names(names: list[str], level: str) -> list[str]:
    """The object names (level "object") or the part names (level "part") among names."""
    from stages.scene.objects import list_objects

    objects = set(list_objects())
    return [n for n in names if (n in objects) == (level == "object")]


def retrieval_top1(emb: np.ndarray, labels: np.ndarray, names: list[str],
                   text_prompts: str = "canonical") -> float:
    """Top-1 of each region among the classes `names`, each as its canonical text or its
    phrase ensemble (stages/perception/prompts.py)."""
    from stages.perception.prompts import name_embeddings

    T = name_embeddings(names, text_prompts)
    pred = np.array(names)[np.argmax(emb @ T.T, axis=1)]
    return float((pred == labels).mean()) if len(labels) else float("nan")


def train_head(recipe: dict | None = None, workers: int = 2) -> dict:
    """Train the head; returns {"state_dict", "key", "recipe", "classes", "metrics"}."""
    import torch

    from stages.perception.encoder import Head

    recipe = dict(DEFAULT_RECIPE if recipe is None else recipe)
    t0 = time.perf_counter()
    train = build_set(range(*recipe["train_seeds"]), recipe, recipe["split"], True, workers)
    val = build_set(range(*recipe["val_seeds"]), recipe, recipe["split"], False, workers)
    t_data = time.perf_counter() - t0
    names = class_names()
    index = {n: i for i, n in enumerate(names)}
    P, owner = phrase_table(names)
    P_t = torch.from_numpy(P)
    pos = torch.from_numpy(owner[None, :] == np.arange(len(names))[:, None])  # [C,T]
    X = torch.from_numpy(head_inputs(train, recipe))
    y = torch.tensor([index[n] for n in train["label"]])
    torch.manual_seed(recipe["seed"])
    torch.set_num_threads(1)
    head = Head(hidden=recipe["hidden"], dropout=recipe.get("dropout", 0.1),
                parent_context=bool(recipe.get("parent_context")),
                geometry=bool(recipe.get("geometry")))
    opt = torch.optim.AdamW(head.parameters(), lr=recipe["lr"], weight_decay=recipe["weight_decay"])
    steps = recipe["epochs"] * int(np.ceil(len(X) / recipe["batch"]))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=recipe["lr"], total_steps=steps)
    # balance classes: rare parts are drawn as often as common ones
    counts = torch.bincount(y, minlength=len(names)).float()
    weights = (1.0 / counts.clamp_min(1))[y]
    gen = torch.Generator().manual_seed(recipe["seed"])
    head.train()
    for epoch in range(recipe["epochs"]):
        order = torch.multinomial(weights, len(X), replacement=True, generator=gen)
        for i in range(0, len(X), recipe["batch"]):
            idx = order[i:i + recipe["batch"]]
            z = head(X[idx])
            logits = z @ P_t.T / recipe["temperature"]  # [B,T]
            mask = pos[y[idx]]
            loss = (torch.logsumexp(logits, 1)
                    - torch.logsumexp(logits.masked_fill(~mask, -1e9), 1)).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
        if epoch % 10 == 0 or epoch == recipe["epochs"] - 1:
            print(f"epoch {epoch} loss {loss.item():.3f} ({time.perf_counter() - t0:.0f} s)",
                  file=sys.stderr, flush=True)
    head.eval()
    with torch.no_grad():
        emb = head(torch.from_numpy(head_inputs(val, recipe))).numpy()
    metrics = {"train_regions": int(len(X)), "val_regions": int(len(emb)),
               "final_loss": loss.item(), "data_seconds": round(t_data, 1),
               "total_seconds": round(time.perf_counter() - t0, 1)}
    metrics.update(retrieval_metrics(emb, val, names))
    return {"state_dict": head.state_dict(), "key": recipe_key(recipe), "recipe": recipe,
            "classes": names, "metrics": metrics}


def retrieval_metrics(emb: np.ndarray, data: dict[str, np.ndarray], names: list[str],
                      prefix: str = "val") -> dict[str, float]:
    """Top-1 per variant and level of region embeddings [N,384] of a descriptor set, among
    all class names and (``_in_level``) among the names of the region's own level, the names
    as their canonical texts; ``_in_level_ensemble``: as their phrase ensembles, the query
    stage's default."""
    metrics = {}
    for v, vname in ((VARIANT_PADDED, "padded"), (VARIANT_BOX, "box"), (VARIANT_WHOLE, "whole")):
        for level in ("object", "part"):
            sel = (data["variant"] == v) & (data["level"] == level)
            metrics[f"{prefix}_top1_{level}_{vname}"] = round(
                retrieval_top1(emb[sel], data["label"][sel], names), 4)
            # among the names of its own level only, as the hierarchical query uses them
            metrics[f"{prefix}_top1_{level}_{vname}_in_level"] = round(retrieval_top1(
                emb[sel], data["label"][sel], level_names(names, level)), 4)
            if v == VARIANT_PADDED:   # the variant the masks stage encodes
                metrics[f"{prefix}_top1_{level}_{vname}_in_level_ensemble"] = round(
                    retrieval_top1(emb[sel], data["label"][sel], level_names(names, level),
                                   "ensemble"), 4)
    return metrics


def evaluate_head(head_path: str | Path, split: str, seeds: range, workers: int = 2) -> dict:
    """Retrieval top-1 of a saved head on the ground-truth regions of random scenes of
    `split` ("train": held-out scenes of the training instances when the seeds are not
    training seeds; "heldout_instances": new instances and colour styles), unaugmented."""
    import torch

    from stages.perception.encoder import load_head

    head, blob = load_head(head_path)
    recipe = blob["recipe"]
    data = build_set(seeds, recipe, split, False, workers)
    with torch.no_grad():
        emb = head(torch.from_numpy(head_inputs(data, recipe))).numpy()
    return {"key": blob.get("key"), "split": split, "seeds": [seeds.start, seeds.stop],
            "regions": int(len(emb)), **retrieval_metrics(emb, data, list(blob["classes"]), split)}


def save_head(result: dict, folder: Path = REPO / "data" / "perception") -> Path:
    """Write head.pt (weights + recipe + key) and head.json (key, recipe, metrics)."""
    import torch

    folder.mkdir(parents=True, exist_ok=True)
    torch.save({k: result[k] for k in ("state_dict", "key", "recipe", "classes")}, folder / "head.pt")
    (folder / "head.json").write_text(json.dumps(
        {"key": result["key"], "recipe": result["recipe"], "metrics": result["metrics"],
         "classes": result["classes"]}, indent=1) + "\n")
    return folder / "head.pt"


def _main() -> None:
    import argparse

    # before torch loads: spinning OpenMP threads stall small ops on a shared 2-core box
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    ap = argparse.ArgumentParser(description="train the builtin head (recipe: DEFAULT_RECIPE)")
    ap.add_argument("--seed", type=int, default=None, help="override the recipe's head seed")
    ap.add_argument("--out", default=None, help="folder for head.pt/head.json "
                                               "(default: data/perception, the committed head)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=JSON",
                    help="override recipe entries, e.g. epochs=25 dropout=0.3")
    ap.add_argument("--evaluate", nargs="+", default=None, metavar="HEAD",
                    help="train nothing: print the retrieval top-1 of these head.pt files on "
                         "--split scenes --seeds A B")
    ap.add_argument("--split", default="heldout_instances", choices=("train", "heldout_instances"))
    ap.add_argument("--seeds", nargs=2, type=int, default=[100000, 100020])
    args = ap.parse_args()
    if args.evaluate:
        for path in args.evaluate:
            print(json.dumps({"head": path, **evaluate_head(path, args.split, range(*args.seeds),
                                                            args.workers)}), flush=True)
        return
    recipe = dict(DEFAULT_RECIPE)
    if args.seed is not None:
        recipe["seed"] = args.seed
    for item in args.set:
        k, v = item.split("=", 1)
        recipe[k] = json.loads(v)
    res = train_head(recipe, workers=args.workers)
    print(json.dumps({"key": res["key"], **res["metrics"]}, indent=1))
    print(save_head(res, Path(args.out) if args.out else REPO / "data" / "perception"))


if __name__ == "__main__":
    _main()
