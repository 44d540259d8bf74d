"""Benchmark of the CPU Gaussian rasterisers: seconds per training step, fast vs dense reference.

    .venv/bin/python bench/bench_splat.py [--threads 2] [--write docs/benchmarks/splat.md]

One step = render RGB + 16-d latent (19 channels, plus depth) of one view, an L1 loss (the
project's fused L1, ``stages.splatting.losses.l1_loss``, which the splat stage trains its
colour with) plus 0.1 x mean depth, the backward pass and an Adam update: what the splat stage
does per iteration. Each (backend, Gaussians, resolution) case runs in its own process so its
peak memory (ru_maxrss) is its own.
The scene: N Gaussians uniformly in a 2 x 1.5 x 1 m box 3 m in front of the camera (focal =
width px), log-normal scales ~2 cm x sqrt(10k / N) (so coverage stays comparable across N),
opacities 0.1-0.9. GFLOP/s counts ~220 flops per evaluated pixel-Gaussian pair per step at
19 channels (forward + backward) against ~205 GFLOP/s fp32 per core.
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch: idle OpenMP threads must sleep

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CASES = [(n, w, h) for (w, h) in ((160, 120), (320, 240)) for n in (2000, 10000, 30000)]
FLOPS_PER_PAIR = 220.0
CORE_GFLOPS = 205.0


def _scene(n: int, width: int, height: int):
    import torch

    g = torch.Generator().manual_seed(0)
    means = (torch.rand(n, 3, generator=g) - 0.5) * torch.tensor([2.0, 1.5, 1.0]) + torch.tensor([0, 0, 3.0])
    quats = torch.randn(n, 4, generator=g)
    log_scales = torch.randn(n, 3, generator=g) * 0.3 + torch.log(torch.tensor(0.02 * (10000 / n) ** 0.5))
    opacity_logits = torch.logit(torch.rand(n, generator=g) * 0.8 + 0.1)
    feats = torch.rand(n, 19, generator=g)
    K = torch.tensor([[float(width), 0, width / 2], [0, float(width), height / 2], [0, 0, 1]])
    return [means, quats, log_scales, opacity_logits, feats], K


def run_case(backend: str, n: int, width: int, height: int, threads: int, steps: int,
             max_pairs: float = 2e8) -> dict:
    """Time one case in this process; returns a JSON-able dict."""
    import numba
    import torch

    sys.path.insert(0, str(REPO))
    from stages.splatting.losses import l1_loss
    from stages.splatting.rasterize import rasterize
    from stages.splatting.reference import rasterize_reference

    torch.set_num_threads(threads)
    numba.set_num_threads(threads)
    leaves, K = _scene(n, width, height)
    full_height, band = height, 1.0
    if backend.startswith("reference") and n * width * height > max_pairs:
        # The dense cost is exactly linear in pixels: time a centred band of rows and scale up,
        # which keeps the oracle's memory bounded on the large cases.
        height = max(16, int(height * max_pairs / (n * width * height)))
        band = full_height / height
        K = K.clone()
        K[1, 2] -= (full_height - height) / 2
    leaves = [t.requires_grad_(True) for t in leaves]
    opt = torch.optim.Adam(leaves, lr=1e-3)
    target = torch.rand(height, width, 19, generator=torch.Generator().manual_seed(1))
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    times, cpu_times, pairs = [], [], 0
    warmup = 2 if backend == "numba" else 0  # numba: first calls load the compiled kernels
    for i in range(warmup + steps):
        t0, c0 = time.perf_counter(), time.process_time()
        means, quats, log_scales, opacity_logits, feats = leaves
        if backend == "reference-l2":  # the same oracle in cache-sized chunks (2 MB temporaries)
            image, depth, alpha = rasterize_reference(
                means, quats, torch.exp(log_scales), torch.sigmoid(opacity_logits), feats,
                torch.eye(4), K, width, height, pair_budget=2 ** 19)
            meta = {"pixel_pairs": width * height * n}
        else:
            image, depth, alpha, meta = rasterize(means, quats, torch.exp(log_scales),
                                                  torch.sigmoid(opacity_logits), feats, torch.eye(4),
                                                  K, width, height, backend=backend, return_meta=True)
        loss = l1_loss(image, target) + 0.1 * depth.mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if i >= warmup:
            times.append(time.perf_counter() - t0)
            cpu_times.append(time.process_time() - c0)
        pairs = meta["pixel_pairs"]
    times.sort()
    cpu_times.sort()
    step = times[len(times) // 2]
    return {"backend": backend, "n": n, "width": width, "height": full_height, "threads": threads,
            "seconds": step * band, "cpu_seconds": cpu_times[len(cpu_times) // 2] * band,
            "pixel_pairs": pairs * band, "band_rows": height, "rss_before_mb": rss_before,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "vector_bits": _numba_vector_bits()}


def _numba_vector_bits() -> int:
    """512 where numba's code generator may use AVX-512 vectors (see splatting/kernels.py), else 256."""
    from numba.core import registry

    features = registry.cpu_target.target_context.codegen()._tm_features
    return 512 if "+avx512f" in features and "-prefer-256-bit" in features else 256


def _spawn(backend: str, n: int, width: int, height: int, threads: int, steps: int) -> dict:
    cmd = [sys.executable, __file__, "--case", backend, str(n), str(width), str(height),
           "--threads", str(threads), "--steps", str(steps)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=REPO)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_scene(scene: str, overrides: list[str], picture: Path | None, reuse: bool = False,
              query: str = "drill button") -> dict:
    """Train the splat field of a configured scene from the stored capture/sfm(/masks) artifacts.

    Uses the splat stage itself when a masks artifact exists; otherwise trains colour only
    (no feature maps) and says so. Upstream artifacts must already be in the store
    (``blada run --scene SCENE --until masks``).
    """
    sys.path.insert(0, str(REPO))
    from pipeline.config import load_config
    from pipeline.registry import Registry
    from pipeline.api import BladaError
    from pipeline.runner import execute, resolve
    from pipeline.store import Store, default_root
    from stages.capture import capture
    from stages.masks import masks
    from stages.sfm import sfm
    from stages.splat import heldout_picture, splat
    from stages.splatting.train import train_gaussians

    data = REPO / "data"
    registry = Registry.of([capture, sfm, masks, splat],
                           data={"capture": [data / "objects"], "masks": [data / "perception"]})
    config = load_config(scene, overrides)
    plan = resolve(registry, config, ["splat"])
    store = Store(default_root())
    for target in ("sfm", "masks") if not isinstance(reuse, str) else ():  # compute or reuse upstream
        try:
            execute(resolve(registry, config, [target]), store)
        except BladaError as err:
            print(f"bench_splat: {target} unavailable ({err}); continuing without it", file=sys.stderr)
    arts = {name: store.load(name, plan.tasks[name].key) for name in ("capture", "sfm", "masks")
            if store.exists(name, plan.tasks[name].key)}
    params = plan.tasks["splat"].params
    t0, c0 = time.perf_counter(), time.process_time()
    splat_key = plan.tasks["splat"].key
    if reuse and isinstance(reuse, str):  # a given stored splat artifact (key prefix) and its inputs
        matches = [k for st, k in store.all_artifacts() if st == "splat" and k.startswith(reuse)]
        if len(matches) != 1:
            raise SystemExit(f"--splat-key {reuse}: {len(matches)} stored splat artifacts match")
        splat_key = matches[0]
        arts = {n: store.load(n, k) for n, k in store.meta("splat", splat_key)["inputs"].items()}
    if reuse and store.exists("splat", splat_key):  # an engine run already trained this field
        art = store.load("splat", splat_key)
        meta = store.meta("splat", splat_key)
        record = {**art.record, "from_store": splat_key[:12],
                  "engine_wall_seconds": meta.get("seconds")}
        if picture:
            sf = arts["sfm"]
            views = np.flatnonzero(np.asarray(sf.arrays["registered"], bool))
            shown = [int(np.searchsorted(views, v)) for v in record["heldout_views"][:3]]
            picture.write_bytes(relevance_picture(
                art.arrays, np.asarray(arts["capture"].arrays["rgb"])[views],
                np.asarray(sf.arrays["cam_from_world"])[views], np.asarray(sf.arrays["K"])[views],
                shown, query))
        return {**record, "mode": "stored splat artifact", "scene": scene, "query": query}
    if "masks" in arts:
        out = splat(arts["capture"], arts["sfm"], arts["masks"], params=params)
        record, png = out.record, out.files.get("heldout.png")
        mode = "stage (colour + HSE features)"
    else:
        cap, sf = arts["capture"], arts["sfm"]
        views = np.flatnonzero(np.asarray(sf.arrays["registered"], bool))
        rgb = np.asarray(cap.arrays["rgb"])[views]
        depth = np.asarray(cap.arrays["depth"])[views] if "depth" in cap.arrays else None
        res = train_gaussians(rgb, np.asarray(sf.arrays["cam_from_world"])[views],
                              np.asarray(sf.arrays["K"])[views], np.asarray(sf.arrays["points"]),
                              np.asarray(sf.arrays["colors"]), None, params, depth=depth)
        record = {k: res[k] for k in ("psnr_heldout", "ssim_heldout", "n_gaussians", "iterations")}
        curve = res["curve"]
        record["train_psnr_per_100"] = [round(float(curve[i:i + 100, 3].mean()), 2)
                                        for i in range(0, len(curve), 100)]
        record["seconds_at_100s"] = [round(float(curve[i, 6]), 1) for i in range(99, len(curve), 100)]
        record["gaussians_at_100s"] = [int(curve[i, 5]) for i in range(99, len(curve), 100)]
        hv = res["heldout_views"][:3]
        png = heldout_picture(rgb[hv], res["heldout_rgb"][:3], res["heldout_latent"][:3], res["decoder"])
        mode = "colour only (no masks artifact yet)"
    record = {**record, "wall_seconds": time.perf_counter() - t0,
              "cpu_seconds": time.process_time() - c0, "load_average": os.getloadavg(),
              "mode": mode, "scene": scene}
    if picture and png:
        picture.write_bytes(png)
    return record


def relevance_picture(arrays, rgb: np.ndarray, cam_from_world: np.ndarray, K: np.ndarray,
                      views: list[int], query: str) -> bytes:
    """PNG: per held-out view, ground truth | render | relevance of the rendered, decoded part
    feature to a text query (MiniLM, LERF canonical negatives), as a heat map over the render."""
    import io

    import torch
    from PIL import Image

    from stages.geometry.relevance import CANONICAL_NEGATIVES, relevance
    from stages.language.text_encoder import encode_texts
    from stages.splatting.rasterize import rasterize
    from stages.splatting.train import decode_features

    g = {k: torch.from_numpy(np.asarray(arrays[k], np.float32)) for k in
         ("means", "quats", "log_scales", "opacity_logits", "colors", "latents")}
    decoder = {k[len("decoder/"):]: np.asarray(arrays[k]) for k in arrays if k.startswith("decoder/")}
    text = encode_texts([query, *CANONICAL_NEGATIVES])
    rows = []
    for v in views:
        h, w = rgb.shape[1:3]
        with torch.no_grad():
            img, _d, alpha = rasterize(g["means"], g["quats"], torch.exp(g["log_scales"]),
                                       torch.sigmoid(g["opacity_logits"]),
                                       torch.cat([g["colors"], g["latents"]], 1),
                                       torch.tensor(cam_from_world[v], dtype=torch.float32),
                                       torch.tensor(K[v], dtype=torch.float32), w, h)
        render = (img[..., :3].clamp(0, 1).numpy() * 255).astype(np.uint8)
        part = decode_features(img[..., 3:].reshape(h * w, -1).numpy(), decoder)["part"]
        score = relevance(part, text[0], text[1:]).reshape(h, w)
        score = np.clip((score - 0.5) / 0.5, 0, 1)  # 0.5 = as close to the negatives as the query
        score = score * alpha.numpy()  # where nothing was rendered there is no feature
        heat = np.stack([score, 0.2 * score, 1 - score], -1)
        overlay = (0.35 * render + 0.65 * 255 * heat).astype(np.uint8)
        rows.append(np.concatenate([rgb[v], render, overlay], axis=1))
    buf = io.BytesIO()
    Image.fromarray(np.concatenate(rows, 0)).save(buf, format="PNG")
    return buf.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=10, help="timed steps of the fast backend")
    ap.add_argument("--reference-steps", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3, help="fast backend: processes per case; "
                    "the row is the one of median CPU time (this shared host has runs 1.5x slow)")
    ap.add_argument("--reference", default="reference-l2", choices=["reference", "reference-l2"],
                    help="dense baseline: default chunks (2^24 pairs) or cache-sized chunks (2^19)")
    ap.add_argument("--case", nargs=4, metavar=("BACKEND", "N", "W", "H"))
    ap.add_argument("--write", type=Path, help="also write the table into this markdown file")
    ap.add_argument("--scene", help="instead: time the splat stage on this configured scene")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    ap.add_argument("--picture", type=Path, help="--scene: write the held-out picture here")
    ap.add_argument("--reuse", action="store_true", help="--scene: use a stored splat artifact")
    ap.add_argument("--splat-key", help="--scene: use this stored splat artifact (key prefix)")
    ap.add_argument("--query", default="drill button", help="--reuse picture: relevance query")
    args = ap.parse_args()
    if args.scene:
        print(json.dumps(run_scene(args.scene, args.overrides, args.picture,
                                   args.splat_key or args.reuse,
                                   args.query), indent=1, default=str))
        return
    if args.case:
        backend, n, w, h = args.case[0], int(args.case[1]), int(args.case[2]), int(args.case[3])
        print(json.dumps(run_case(backend, n, w, h, args.threads, args.steps)))
        return
    _spawn("numba", 500, 64, 48, args.threads, 1)  # compile (or load) the numba cache first
    rows = ["| Gaussians | resolution | fast s/step (CPU s) | reference s/step (CPU s) | ratio wall "
            "(CPU) | fast peak RSS MB (+ over start) | reference peak RSS MB (+) | fast GFLOP/s "
            f"wall (CPU) | % of {args.threads} x 205 GFLOP/s (of 1 core, CPU) |",
            "|---|---|---|---|---|---|---|---|---|"]
    print(rows[0] + "\n" + rows[1], flush=True)
    for n, w, h in CASES:
        runs = sorted((_spawn("numba", n, w, h, args.threads, args.steps)
                       for _ in range(max(1, args.repeats))), key=lambda r: r["cpu_seconds"])
        fast = runs[len(runs) // 2]
        ref = _spawn(args.reference, n, w, h, args.threads, args.reference_steps)
        band = f" [{ref['band_rows']} rows]" if ref["band_rows"] < h else ""
        flops = FLOPS_PER_PAIR * fast["pixel_pairs"] / 1e9
        gf_wall, gf_cpu = flops / fast["seconds"], flops / fast["cpu_seconds"]
        row = (f"| {n} | {w}x{h} | {fast['seconds']:.4f} ({fast['cpu_seconds']:.4f}) | "
               f"{ref['seconds']:.2f} ({ref['cpu_seconds']:.2f}){band} | "
               f"{ref['seconds'] / fast['seconds']:.0f}x ({ref['cpu_seconds'] / fast['cpu_seconds']:.0f}x) | "
               f"{fast['peak_rss_mb']:.0f} (+{fast['peak_rss_mb'] - fast['rss_before_mb']:.0f}) | "
               f"{ref['peak_rss_mb']:.0f} (+{ref['peak_rss_mb'] - ref['rss_before_mb']:.0f}) | "
               f"{gf_wall:.1f} ({gf_cpu:.1f}) | {100 * gf_wall / (CORE_GFLOPS * args.threads):.1f}% "
               f"({100 * gf_cpu / CORE_GFLOPS:.1f}%) |")
        rows.append(row)
        print(row, flush=True)
    load = os.getloadavg()
    rows.append(f"\n{time.strftime('%Y-%m-%d %H:%M')}, {args.threads} threads, load average during "
                f"the run {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on {os.cpu_count()} cores. "
                "CPU s = process CPU time of the step (all threads): the robust number on a shared, "
                "loaded machine; 'of 1 core, CPU' = flops per CPU-second vs one core's ceiling. "
                "[k rows]: the reference was timed on a centred band of k rows and scaled to the "
                "full image (its cost is linear in pixels), to bound its memory. Fast backend: "
                f"the median-CPU of {max(1, args.repeats)} processes per case (each the median "
                f"of {args.steps} steps).")
    if args.write:
        text = args.write.read_text() if args.write.exists() else ""
        start, end = "<!-- bench_splat:begin -->", "<!-- bench_splat:end -->"
        table = f"{start}\n" + "\n".join(rows) + f"\n{end}"
        if start in text and end in text:
            text = text[:text.index(start)] + table + text[text.index(end) + len(end):]
        else:
            text = text + "\n" + table + "\n"
        args.write.write_text(text)


if __name__ == "__main__":
    main()
