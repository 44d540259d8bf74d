"""Object-level retrieval of a trained field, Gaussian by Gaussian (issues 7 and 8).

The query stage reads each Gaussian's own decoded object feature, while the distillation
loss only constrains blends of them (the rendered map). This metric scores what the query
reads: for every tool of the knowledge base that lies in a synthetic scene, the share of the
Gaussians on that object's surface (within ``radius_m`` of its ground-truth mesh, opacity >=
0.1) whose object feature has the highest cosine with that tool's name among all the KB's
tool names ("own vote"). Side by side for the HSE field and the baseline's field it shows
whether the background constraint helps or hurts the features the query uses; the 2D
teacher's own vote on the object's pixels is given for reference (on objects both teachers
paint the same embeddings).

CLI (reads a store, writes nothing into it):
    python -m stages.metrics.object_votes --store DIR --scene clutter [--features hse|baseline]
"""
from __future__ import annotations

import numpy as np

SURFACE_SAMPLES = 4000
"""Surface samples per object part (seeded): the distance of a Gaussian to the object."""
MIN_OPACITY = 0.1


def tool_name_encoder(masks_record: dict):
    """(encode_names, tools): the masks backend's text encoder with the query's prompt
    ensemble, and the knowledge base's tool names (the vote's candidates)."""
    from stages.perception.prompts import name_embeddings
    from stages.perception.text_side import open_text_encoder
    from stages.query import _kb_tool_names

    encode = open_text_encoder(masks_record["text_encoder"])
    return (lambda texts: name_embeddings(texts, "ensemble", encode=encode)), _kb_tool_names()


def object_surface_points(capture_record: dict, name: str) -> np.ndarray:
    """[P, 3] world points (m) sampled on the surface of the scene's object ``name`` (its
    ground-truth pose and scale from the capture record), deterministic."""
    import trimesh

    from stages.scene.objects import get_object

    entry = next(o for o in capture_record["objects"] if o["name"] == name)
    obj = get_object(name)
    if entry.get("scale") is not None:
        obj = obj.scaled(entry["scale"])
    pose = np.asarray(entry["world_from_object"], dtype=np.float64)
    parts = [p for p in obj.parts if any(g.part == p for g in obj.geoms)]
    points = np.concatenate([trimesh.sample.sample_surface(obj.part_mesh(p), SURFACE_SAMPLES,
                                                           seed=k)[0]
                             for k, p in enumerate(parts)])
    return points @ pose[:3, :3].T + pose[:3, 3]


def object_surfaces(capture_record: dict, tools: list[str]) -> dict:
    """{tool: cKDTree of its surface samples} for every KB tool in the scene."""
    from scipy.spatial import cKDTree

    return {o["name"]: cKDTree(object_surface_points(capture_record, o["name"]))
            for o in capture_record["objects"] if o["name"] in tools}


def field_object_votes(capture_record: dict, splat_arrays, encode_names, tools: list[str],
                       radius_m: float = 0.005, surfaces: dict | None = None) -> dict:
    """{tool: {"gaussians": n, "own_vote": share, "runner_up": name}} for every KB tool in
    the scene. encode_names(list[str]) -> [K, D] text embeddings of tool names (the query's
    prompts); tools: the KB's tool names (the vote's candidates); surfaces: object_surfaces
    of the scene, when several fields of it are scored."""
    from stages.geometry.locate import opaque_mask
    from stages.geometry.relevance import cosines
    from stages.metrics.field_relevance import decoder_weights
    from stages.query import factorised_heads

    means = np.asarray(splat_arrays["means"], dtype=np.float64)
    heads = factorised_heads(np.asarray(splat_arrays["latents"], np.float32),
                             decoder_weights(splat_arrays))
    if heads is None or "object" not in heads:
        raise ValueError("object_votes: the splat decoder has no factorised object head")
    vote = cosines(heads["object"], encode_names(tools)).argmax(axis=1)
    opaque = opaque_mask(np.asarray(splat_arrays["opacity_logits"]).reshape(-1), len(means),
                         MIN_OPACITY)
    surfaces = surfaces if surfaces is not None else object_surfaces(capture_record, tools)
    out = {}
    for name, surface in surfaces.items():
        distance, _ = surface.query(means)
        on = (distance < radius_m) & opaque
        counts = np.bincount(vote[on], minlength=len(tools))
        own = tools.index(name)
        others = counts.copy()
        others[own] = -1
        out[name] = {"gaussians": int(on.sum()),
                     "own_vote": float(counts[own] / max(on.sum(), 1)),
                     "runner_up": tools[int(np.argmax(others))]}
    return out


def teacher_object_votes(capture_arrays, capture_record: dict, masks_arrays, encode_names,
                         tools: list[str]) -> dict:
    """{tool: share of the object's teacher cells (object_features, cell centres on the
    capture's object_id) whose feature votes for the tool's own name}."""
    features = masks_arrays["object_features"]
    object_id = capture_arrays["object_id"]
    names = [o["name"] for o in capture_record["objects"]]
    text = encode_names(tools)
    text = text / np.linalg.norm(text, axis=1, keepdims=True)
    hits = {n: [0, 0] for n in names if n in tools}
    for v in range(features.shape[0]):
        maps = np.asarray(features[v], np.float32)
        h, w, d = maps.shape
        stride = np.asarray(object_id[v]).shape[0] // h
        cells = np.asarray(object_id[v])[stride // 2::stride, stride // 2::stride][:h, :w]
        flat = maps.reshape(-1, d)
        painted = (np.linalg.norm(flat, axis=1) > 0).reshape(h, w)
        vote = (flat @ text.T).argmax(axis=1).reshape(h, w)
        for k, name in enumerate(names, start=1):
            if name in hits:
                on = (cells == k) & painted
                hits[name][0] += int((on & (vote == tools.index(name))).sum())
                hits[name][1] += int(on.sum())
    return {n: (a / b if b else float("nan")) for n, (a, b) in hits.items()}


def votes_markdown(rows: list[dict]) -> str:
    """rows: {"scene", "tool", "ours", "baseline", "teacher", "runner_up"} -> a table."""
    lines = ["| scene | tool | teacher (2D) | field, HSE | field, baseline | HSE runner-up |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['tool']} | {r['teacher']:.2f} | {r['ours']:.2f} | "
                     f"{r['baseline']:.2f} | {r['runner_up']} |")
    means = {s: np.nanmean([r[s] for r in rows]) if rows else float("nan")
             for s in ("teacher", "ours", "baseline")}
    lines.append(f"| **mean** | | **{means['teacher']:.2f}** | **{means['ours']:.2f}** | "
                 f"**{means['baseline']:.2f}** | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    import argparse
    import json

    from pipeline.store import Store
    from stages.metrics.field_relevance import latest_run

    ap = argparse.ArgumentParser(description="object-level retrieval of a field, per Gaussian")
    ap.add_argument("--store", required=True)
    ap.add_argument("--scene", default="clutter")
    ap.add_argument("--features", default="hse", choices=("hse", "baseline"))
    ap.add_argument("--radius-m", type=float, default=0.005)
    args = ap.parse_args(argv)
    run = latest_run(args.store, args.scene, args.features)
    store = Store(args.store)
    art = {s: store.load(s, run["stages"][s]["key"]) for s in ("capture", "masks", "splat")}
    names, tools = tool_name_encoder(art["masks"].record)
    field = field_object_votes(art["capture"].record, art["splat"].arrays, names, tools,
                               args.radius_m)
    teacher = teacher_object_votes(art["capture"].arrays, art["capture"].record,
                                   art["masks"].arrays, names, tools)
    result = {"run_id": run.get("run_id"), "splat_key": run["stages"]["splat"]["key"],
              "field": field, "teacher": teacher}
    print(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
