"""Benchmark of the query stage's work on 50k Gaussians (target: under 100 ms).

A synthetic tabletop: six tools from stages/geometry/synthetic.py spread on a table, padded
with table Gaussians to N, labels embedded with MiniLM. Times, median of repeats, for
the query stage's path (decoder heads kept factorised, relevance, DBSCAN, p1) and the dense
path (decode [N, 384] features first). The latents and decoder are built so that they decode
to each Gaussian's label embedding plus noise, like a trained field.

    .venv/bin/python bench/bench_query.py [--n 50000] [--repeats 15]

With --capture and --sfm (artifact folders of a synthetic scene, e.g. .blada/artifacts/capture/
<key>), it instead trains a field on that capture with ORACLE features (each pixel's ground-
truth object / part name embedded by MiniLM; an ablation, not the system), runs query, frame
and grasp for KB tasks on it and prints their LSR and the query's time:

    .venv/bin/python bench/bench_query.py --capture DIR --sfm DIR [--tasks press_drill,...]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")                 # one core: comparable on a shared machine
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from stages.geometry import synthetic  # noqa: E402
from stages.geometry.locate import LocateParams, locate_part  # noqa: E402
from stages.geometry.relevance import CANONICAL_NEGATIVES  # noqa: E402
from stages.query import factorised_heads  # noqa: E402


def scene(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    tools = {"drill": synthetic.drill(seed), "hammer": synthetic.hammer(seed),
             "bottle": synthetic.bottle(seed), "knife": synthetic.knife(seed),
             "mouse": synthetic.mouse(seed), "flashlight": synthetic.flashlight(seed)}
    parts = {"drill": "drill button", "hammer": "hammer handle", "bottle": "bottle cap",
             "knife": "knife blade", "mouse": "mouse button", "flashlight": "flashlight switch"}
    offsets = {"drill": (0.0, 0.0), "hammer": (0.25, 0.2), "bottle": (-0.3, 0.3),
               "knife": (0.3, -0.3), "mouse": (-0.4, -0.2), "flashlight": (0.2, 0.35)}
    pts, obj_lab, part_lab = [], [], []
    per_tool = int(0.6 * n / len(tools))
    for name, tool in tools.items():
        keep = rng.choice(len(tool["points"]), min(per_tool, len(tool["points"])), replace=False)
        p = tool["points"][keep] + np.array([*offsets[name], 0.0])
        pts.append(p)
        obj_lab += [name] * len(p)
        part_lab += [parts[name] if f else f"{name} body" for f in tool["part"][keep]]
    m = n - sum(len(p) for p in pts)
    pts.append(np.column_stack([rng.uniform(-0.6, 0.6, m), rng.uniform(-0.45, 0.45, m),
                                rng.normal(0, 5e-4, m)]))
    obj_lab += ["table"] * m
    part_lab += ["table"] * m
    return np.vstack(pts), obj_lab, part_lab


def median_ms(fn, repeats: int) -> tuple[float, float]:
    """Median wall and process-CPU milliseconds of fn() (CPU time is the fairer number on a
    shared, loaded machine; on an idle one the two agree within the BLAS threads' overlap)."""
    fn()                                                          # warm-up
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return 1000 * float(np.median(wall)), 1000 * float(np.median(cpu))


def decoder_for(labels_obj, labels_part, emb, latent_dim, hidden, rng, noise=0.3):
    """Latents [N, latent_dim] and decoder weights that decode to each Gaussian's label
    embeddings plus noise, like a trained field: latent = one-hot(object label) and
    one-hot(part label) plus noise; hidden = the latent (identity rows); heads = embeddings."""
    objs, parts = sorted(set(labels_obj)), sorted(set(labels_part))
    if len(objs) + len(parts) > min(latent_dim, hidden):
        raise SystemExit(f"need latent_dim and hidden >= {len(objs) + len(parts)}")
    n = len(labels_obj)
    lat = np.zeros((n, latent_dim), np.float32)
    lat[np.arange(n), [objs.index(l) for l in labels_obj]] = 1.0
    lat[np.arange(n), [len(objs) + parts.index(l) for l in labels_part]] = 1.0
    lat += noise * np.abs(rng.normal(size=lat.shape)).astype(np.float32) / np.sqrt(latent_dim)
    w = {"hidden.weight": np.eye(hidden, latent_dim, dtype=np.float32),
         "hidden.bias": np.zeros(hidden, np.float32)}
    for head, names, offset in (("object", objs, 0), ("part", parts, len(objs))):
        weight = np.zeros((384, hidden), np.float32)
        for j, name in enumerate(names):
            weight[:, offset + j] = emb[name]
        w[f"heads.{head}.weight"] = weight
        w[f"heads.{head}.bias"] = np.zeros(384, np.float32)
    return lat, w


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=50000)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--latent-dim", type=int, default=32)
    ap.add_argument("--hidden", type=int, default=64)
    args = ap.parse_args()

    from stages.language.text_encoder import encode_texts
    from stages.splatting.train import decode_features

    means, obj_lab, part_lab = scene(args.n)
    vocab = sorted(set(obj_lab) | set(part_lab)) + list(CANONICAL_NEGATIVES)
    emb = dict(zip(vocab, encode_texts(vocab)))
    rng = np.random.default_rng(1)
    lat, w = decoder_for(obj_lab, part_lab, emb, args.latent_dim, args.hidden, rng)
    negatives = np.stack([emb[w_] for w_ in CANONICAL_NEGATIVES])
    # the stage ranks the tool's clusters against the knowledge base's other tools too
    from stages.perception.prompts import name_embeddings
    from stages.query import _kb_tool_names
    others = name_embeddings([n for n in _kb_tool_names() if n != "drill"])   # as the stage
    params = LocateParams()
    only = lambda head: {k: v for k, v in w.items()  # noqa: E731
                         if not k.startswith("heads.") or k.startswith(f"heads.{head}.")}

    def stage_path():                       # what the query stage does with this decoder
        heads = factorised_heads(lat, w)
        return locate_part(means, heads["object"], heads["part"], emb["drill"],
                           emb["drill button"], negatives, None, params,
                           other_tool_embeddings=others)

    def dense_path():                       # decode [N, 384] object features, part for the tool
        obj = decode_features(lat, only("object"))["object"]
        part = lambda i: decode_features(lat[i], only("part"))["part"]  # noqa: E731
        return locate_part(means, obj, part, emb["drill"], emb["drill button"], negatives,
                           None, params, other_tool_embeddings=others)

    found = stage_path()
    dense = dense_path()
    on_part = np.mean([part_lab[i] == "drill button" for i in found.part_index])
    stage_ms, dense_ms = median_ms(stage_path, args.repeats), median_ms(dense_path, args.repeats)
    print(json.dumps({"n_gaussians": args.n, "latent_dim": args.latent_dim, "hidden": args.hidden,
                      "stage_path_wall_ms": round(stage_ms[0], 1),
                      "stage_path_cpu_ms": round(stage_ms[1], 1),
                      "dense_path_wall_ms": round(dense_ms[0], 1),
                      "dense_path_cpu_ms": round(dense_ms[1], 1),
                      "load_average": round(os.getloadavg()[0], 1),
                      "n_object": int(len(found.object_index)), "n_part": int(len(found.part_index)),
                      "part_precision": round(float(on_part), 3),
                      "same_p1_both_paths": bool(np.allclose(found.p1, dense.p1))}))


def oracle_field(capture_dir: Path, sfm_dir: Path, iterations: int, cache: Path) -> dict:
    """Splat arrays trained on the capture with oracle feature maps (cached in an .npz)."""
    if cache.exists():
        z = np.load(cache)
        return {k: z[k] for k in z.files}
    from pipeline.payloads import LazyArrays
    from stages.language.text_encoder import encode_texts
    from stages.splatting.params import SplatParams
    from stages.splatting.train import train_gaussians

    cap, sfm = LazyArrays(capture_dir), LazyArrays(sfm_dir)
    record = json.loads((capture_dir / "record.json").read_text())
    stride = 4                                         # the masks stage's default stride
    ids = {"object": np.asarray(cap["object_id"]), "part": np.asarray(cap["part_id"])}
    names = {"object": [o["name"] for o in record["objects"]], "part": record["part_names"]}
    maps = {}
    for level in ("object", "part"):
        label = ids[level][:, stride // 2::stride, stride // 2::stride]
        emb = encode_texts([n.replace("_", " ") for n in names[level]])
        out = np.zeros(label.shape + (emb.shape[1],), np.float16)
        for k in range(len(emb)):
            out[label == k + 1] = emb[k]
        maps[level] = out
    reg = np.asarray(sfm["registered"], bool)
    trained = train_gaussians(np.asarray(cap["rgb"])[reg], np.asarray(sfm["cam_from_world"])[reg],
                              np.asarray(sfm["K"])[reg], np.asarray(sfm["points"]),
                              np.asarray(sfm["colors"], np.uint8), {k: v[reg] for k, v in maps.items()},
                              SplatParams(iterations=iterations), depth=np.asarray(cap["depth"])[reg])
    arrays = {k: trained[k] for k in ("means", "latents", "opacity_logits", "log_scales", "quats")}
    arrays.update({f"decoder/{k}": v for k, v in trained["decoder"].items()})
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez(cache, **arrays)
    return arrays


def field_main(args) -> None:
    from pipeline.api import Artifact
    from stages.frame import FrameParams, frame
    from stages.grasp import GraspParams, grasp
    from stages.language.knowledge import load_kb
    from stages.metrics.lsr import lsr_of_runs
    from stages.query import QueryParams, query

    capture_dir, sfm_dir = Path(args.capture), Path(args.sfm)
    cache = Path(args.cache or f".cache/bench_query/{capture_dir.name[:16]}_{args.iterations}.npz")
    arrays = oracle_field(capture_dir, sfm_dir, args.iterations, cache)
    record = json.loads((capture_dir / "record.json").read_text())
    art = lambda stage, a, r: Artifact(stage, "0" * 64, Path("."), a, r, {})  # noqa: E731
    # the oracle field decodes to MiniLM label embeddings: the builtin backend's text side
    masks_art = art("masks", {}, {"text_encoder": {"kind": "minilm"}, "feature_dim": 384})
    kb, runs, rows = load_kb(), [], []
    for task in args.tasks.split(","):
        entry = kb.entries[task]
        klp = art("klp", {}, {"tool": entry.tool, "task": task, **entry.sextuple()})
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            q = query(art("splat", arrays, {}), klp, masks_art, QueryParams())
            query_s = (time.perf_counter() - t0, time.process_time() - c0)
            f = frame(art("query", q.arrays, q.record), klp, FrameParams())
            g = grasp(art("frame", f.arrays, f.record), klp, GraspParams())
        except Exception as exc:                         # report and go on with the others
            rows.append({"task": task, "error": f"{type(exc).__name__}: {exc}"})
            continue
        runs.append((record, klp.record, f.record))
        rows.append({"task": task, "n_object": q.record["n_object"], "n_part": q.record["n_part"],
                     "query_wall_ms": round(1000 * query_s[0], 1),
                     "query_cpu_ms": round(1000 * query_s[1], 1),
                     "reachable": g.record["ik"]["reachable"]})
    table = lsr_of_runs(runs)
    for row, trial in zip([r for r in rows if "error" not in r], table["trials"]):
        row.update(success=trial["success"],
                   failed=[k for k, ok in trial["checks"].items() if not ok],
                   z_error_deg=round(trial["z_error_deg"], 1), y_error_deg=round(trial["y_error_deg"], 1),
                   p1_distance_mm=round(1000 * trial["p1_distance_m"], 1))
    print(json.dumps({"n_gaussians": int(len(arrays["means"])),
                      "lsr": {k: v for k, v in table.items() if k != "trials"}, "tasks": rows,
                      "load_average": round(os.getloadavg()[0], 1)}, indent=1))


if __name__ == "__main__":
    if "--capture" in sys.argv:
        ap = argparse.ArgumentParser()
        ap.add_argument("--capture", required=True)
        ap.add_argument("--sfm", required=True)
        ap.add_argument("--iterations", type=int, default=800)
        ap.add_argument("--cache", default="")
        ap.add_argument("--tasks", default="press_drill,hold_drill,hold_hammer,hold_screwdriver,"
                                           "hold_mug")
        field_main(ap.parse_args())
    else:
        main()
