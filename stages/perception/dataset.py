"""Region datasets rendered by the project itself (never the evaluation scenes in
configs/scenes/): random training scenes from stages.scene.spec.random_scene, their
ground-truth object and part regions, and the encoder descriptors of those regions under
the three ways the features are read (padded crop + mask, plain box crop, whole image).
Rendered views and descriptors are cached under .cache/perception/ (git-ignored).
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CACHE = Path(os.environ.get("BLADA_CACHE", REPO / ".cache")) / "perception"

VARIANT_PADDED, VARIANT_BOX, VARIANT_WHOLE = 0, 1, 2
"""How a descriptor was read: padded crop pooled in the mask (HSE parts), plain box crop
without mask (baseline parts), whole-image maps pooled in the mask (object level)."""


def stable_key(obj) -> str:
    """16 hex digits of sha256 over canonical JSON (sorted keys, no spaces)."""
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=list)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass
class RenderedScene:
    """Views of one random scene: rgb uint8 [V,H,W,3], depth float32 [V,H,W] m, K [3,3],
    object_id / part_id int16 [V,H,W], objects (names, scene order), part_names (global)."""

    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    object_id: np.ndarray
    part_id: np.ndarray
    objects: list[str]
    part_names: list[str]


def render_spec(scene, tag: str) -> RenderedScene:
    """Render a SceneSpec at 320x240 (cached on disk under `tag`, which must name it uniquely)."""
    path = CACHE / "renders" / f"{tag}.npz"
    if path.exists():
        d = np.load(path, allow_pickle=False)
        return RenderedScene(d["rgb"], d["depth"], d["K"], d["object_id"], d["part_id"],
                             [str(x) for x in d["objects"]], [str(x) for x in d["part_names"]])
    from stages.scene.render import build_world, render_views

    world = build_world(scene)
    try:
        r = render_views(world)
    finally:
        close = getattr(world, "close", None)
        if close:
            close()
    out = RenderedScene(r.rgb, r.depth, world.K, r.object_id, r.part_id,
                        [o.name for o in scene.objects], list(world.part_names))
    path.parent.mkdir(parents=True, exist_ok=True)
    # a per-process name: two evaluations rendering the same scene must not share one file
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez_compressed(tmp, rgb=out.rgb, depth=out.depth, K=out.K, object_id=out.object_id,
                        part_id=out.part_id, objects=np.array(out.objects),
                        part_names=np.array(out.part_names))
    tmp.rename(path)
    return out


def render_random_scene(seed: int, split: str, views: int) -> RenderedScene:
    """Render random_scene(seed, split) with `views` cameras (cached)."""
    from stages.scene.spec import random_scene

    return render_spec(random_scene(seed, split, views=views), f"{split}_{seed}_{views}")


def gt_regions(scene: RenderedScene, view: int, min_px: int = 20) -> list[tuple[str, np.ndarray, str]]:
    """Ground-truth regions of one view: (class name, bool mask [H,W], level) with level in
    {"object", "part"}; class names are object names and global part names."""
    out = []
    oid, pid = scene.object_id[view], scene.part_id[view]
    for i, name in enumerate(scene.objects):
        om = oid == i + 1
        if om.sum() < min_px:
            continue
        out.append((name, om, "object"))
        for j in np.unique(pid[om]):
            pm = om & (pid == j)
            if j > 0 and pm.sum() >= min_px:
                out.append((scene.part_names[j - 1], pm, "part"))
    return out
