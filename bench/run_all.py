"""`make bench`: every benchmark, each writing its table under docs/benchmarks/ or docs/results/.

Speed and memory targets live here, never in timed tests. Each script documents its command;
they run one after another (they would compete for the two cores otherwise).
"""
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BENCHES = [
    ["bench/bench_engine.py", "--write", "docs/benchmarks/engine.md"],
    ["bench/bench_capture.py", "--out", "docs/results/capture.md"],
    ["bench/bench_sfm.py", "--out", "docs/benchmarks/sfm.md"],
    ["bench/bench_sfm_repeat.py", "--out", "docs/benchmarks/sfm_repeat.md"],
    ["bench/bench_masks.py"],
    ["bench/bench_splat.py", "--threads", "2", "--write", "docs/benchmarks/splat.md"],
    ["bench/bench_query.py"],
    ["bench/bench_sim.py"],
    ["bench/bench_klp.py"],
]


def main() -> int:
    only = set(sys.argv[1:])
    failed = []
    for cmd in BENCHES:
        if only and Path(cmd[0]).stem not in only:
            continue
        print(f"== {' '.join(cmd)}", file=sys.stderr, flush=True)
        if subprocess.run([sys.executable, *cmd], cwd=REPO).returncode != 0:
            failed.append(cmd[0])
    if failed:
        print(f"benchmarks failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
