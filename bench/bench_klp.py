"""Benchmark of the language stage: kb latency per instruction, and LRA of each backend.

    .venv/bin/python bench/bench_klp.py                      # kb latency + kb LRA on the test set
    .venv/bin/python bench/bench_klp.py --lra llm-nokb --lra llm --every 4 --out .cache/klp/lra_llm.json

Latency is measured after the encoder and the KB embeddings are loaded (one warm-up parse).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

VARIANTS = {"kb": ("kb", True), "llm": ("llm", True), "llm-nokb": ("llm", False)}


def kb_latency(csv_path: Path, threads: int) -> dict:
    import torch

    from stages.language import parse_instruction

    torch.set_num_threads(threads)
    texts = [r["instruction"] for r in csv.DictReader(csv_path.open())]
    parse_instruction(texts[0])  # load the encoder and the KB embeddings
    times = []
    for text in texts:
        start = time.perf_counter()
        parse_instruction(text)
        times.append(time.perf_counter() - start)
    times.sort()
    return {"n": len(times), "threads": threads, "median_ms": 1e3 * statistics.median(times),
            "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))], "max_ms": 1e3 * times[-1]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", default=str(REPO / "data/eval/instructions.csv"))
    ap.add_argument("--lra", action="append", choices=sorted(VARIANTS), help="variants to score")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--every", type=int, default=1,
                    help="score only rows 0, N, 2N, ... (a fixed subset, for slow backends)")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    from stages.language import evaluate_lra

    if args.every > 1:
        from stages.evaluate import row_subset

        args.csv = str(row_subset(args.csv, args.every, REPO / ".cache" / "klp"))
    result = {"csv": args.csv, "every": args.every}
    variants = args.lra or ["kb"]
    if "kb" in variants:
        result["kb_latency"] = kb_latency(Path(args.csv), args.threads)
        print(json.dumps(result["kb_latency"]), file=sys.stderr)
    for name in variants:
        backend, use_kb = VARIANTS[name]
        start = time.perf_counter()
        options = {"n_threads": args.threads} if backend == "llm" else {}
        res = evaluate_lra(args.csv, backend=backend, use_kb=use_kb, **options)
        res["wall_s"] = time.perf_counter() - start
        result[name] = res
        print(name, json.dumps({k: v for k, v in res.items() if k != "errors"}), file=sys.stderr)
        if args.out:
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.out).write_text(json.dumps(result, indent=1))
    if not args.out:
        print(json.dumps({k: v for k, v in result.items()}, indent=1, default=str))


if __name__ == "__main__":
    main()
