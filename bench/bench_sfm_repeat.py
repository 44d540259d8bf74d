"""How often COLMAP's output changes between identical runs, per matcher setting.

    .venv/bin/python bench/bench_sfm_repeat.py [--runs 200] [--threads 8]
        [--out docs/benchmarks/sfm_repeat.md]

The SfM test scene (tests/reconstruction/tabletop.py, 10 views at 320x240) goes through
extraction, matching and mapping `runs` times in one process, the way the sfm stage calls
them. Each run's keypoints and descriptors, raw matches, verified inlier matches and final
model are hashed; the table counts the runs whose hashes differ from the first run's, per
step. More threads than cores make the threads' interleaving vary more, so a race shows up
in fewer runs; a busy machine does the same.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "reconstruction"))

import tabletop  # noqa: E402
from stages.reconstruction import colmap  # noqa: E402

STEPS = ("features", "matches", "verified", "model")


def _digest(chunks) -> str:
    h = hashlib.sha1()
    for c in chunks:
        h.update(c if isinstance(c, bytes) else np.ascontiguousarray(c).tobytes())
    return h.hexdigest()[:12]


def _database_digests(db: Path) -> tuple[str, str, str]:
    import pycolmap

    d = pycolmap.Database.open(str(db))
    try:
        images = sorted(d.read_all_images(), key=lambda im: im.image_id)
        features = _digest(x for im in images for x in (d.read_keypoints(im.image_id),
                                                        d.read_descriptors(im.image_id).data))
        pair_ids, matches = d.read_all_matches()
        raw = _digest(x for p, m in zip(pair_ids, matches) for x in (str(p).encode(), m))
        pair_ids, geometries = d.read_two_view_geometries()
        verified = _digest(x for p, g in zip(pair_ids, geometries)
                           for x in (str(p).encode(), g.inlier_matches))
    finally:
        d.close()
    return features, raw, verified


def one_run(capture: dict, opts: colmap.ColmapOptions) -> tuple[str, ...]:
    """Digests of (features, raw matches, verified matches, model) of one SfM run."""
    with tempfile.TemporaryDirectory(prefix="blada_sfm_repeat_") as tmp:
        tmp = Path(tmp)
        images, db, out = tmp / "images", tmp / "database.db", tmp / "sparse"
        images.mkdir()
        out.mkdir()
        names = colmap._write_images(capture["rgb"], images)
        colmap._extract(db, images, names, capture["K"], opts)
        colmap._match(db, len(names), opts)
        digests = _database_digests(db)
        recs = colmap._map(db, images, out, True, opts)
        best = max(recs.values(), key=lambda r: (r.num_reg_images(), r.num_points3D()))
        model = colmap.reconstruction_to_model(best, names, 0, len(recs))
        return (*digests, _digest((model.cam_from_world, model.points)))


def measure(capture: dict, opts: colmap.ColmapOptions, runs: int) -> dict:
    from tqdm import tqdm

    first, differing, start = None, dict.fromkeys(STEPS, 0), time.perf_counter()
    label = "exact" if opts.exact_matching else "approximate"
    for _ in tqdm(range(runs), desc=f"{label} matching", file=sys.stderr, disable=None):
        digests = one_run(capture, opts)
        first = first or digests
        for step, a, b in zip(STEPS, first, digests):
            differing[step] += a != b
    return {"matching": label, "runs": runs, "threads": opts.n_threads, **differing,
            "seconds_per_run": (time.perf_counter() - start) / runs}


def markdown(rows: list[dict], command: str) -> str:
    lines = ["# sfm repeatability", "", f"Command: `{command}` on 2 CPU cores.", "",
             __doc__.split("\n\n")[2].replace("\n", " ").strip(), "",
             "| matching | threads | runs | features differ | raw matches differ | verified "
             "differ | model differs | s / run |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['matching']} | {r['threads']} | {r['runs']} | {r['features']} | "
                     f"{r['matches']} | {r['verified']} | {r['model']} | "
                     f"{r['seconds_per_run']:.2f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    import pycolmap

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--threads", type=int, default=8)
    parser.add_argument("--out", default=str(ROOT / "docs" / "benchmarks" / "sfm_repeat.md"))
    args = parser.parse_args()
    pycolmap.logging.minloglevel = 2
    capture = tabletop.render_tabletop(tabletop.ring_poses(10, seed=0))
    rows = [measure(capture, dataclasses.replace(colmap.ColmapOptions(), n_threads=args.threads,
                                                 exact_matching=exact), args.runs)
            for exact in (False, True)]
    command = (f"python bench/bench_sfm_repeat.py --runs {args.runs} --threads {args.threads}")
    Path(args.out).write_text(markdown(rows, command))
    print(markdown(rows, command))


if __name__ == "__main__":
    main()
