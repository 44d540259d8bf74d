"""FSR per intent against the sim issue's targets, with binomial confidence intervals.

Ten trials per task give an FSR whose 95 % interval spans about +-0.3, so the per-intent
summary pools the trials of the intent's tasks and states the pooled rate with its Wilson
score interval.
"""
from __future__ import annotations

import math

TARGETS = {"hold": 0.9, "press": 0.7, "click": 0.7, "open": 0.7}
"""Issue 9: FSR with the pipeline's grasps, per intent."""


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """(low, high) Wilson score interval of a binomial rate (z = 1.96: 95 %); (0, 1) when
    there are no trials."""
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def per_intent(rows: list[dict], rate_key: str = "fsr") -> list[dict]:
    """One summary per intent (kappa) of eval_fsr rows (each with ``kappa``, ``trials`` and the
    rate under ``rate_key``; a failed run is a row with rate 0 over its trials; rows without
    the rate, e.g. no ground truth, count only in ``tasks``): tasks, pooled successes /
    trials, the pooled rate (the mean of the per-task rates, all tasks having the same
    trials), its 95 % interval, the target and whether the rate meets it."""
    out = []
    for kappa in sorted({r["kappa"] for r in rows}):
        mine = [r for r in rows if r["kappa"] == kappa]
        scored = [r for r in mine if r.get("trials") and r.get(rate_key) is not None]
        trials = sum(int(r["trials"]) for r in scored)
        successes = sum(round(float(r[rate_key]) * int(r["trials"])) for r in scored)
        mean = successes / trials if trials else 0.0
        low, high = wilson_interval(successes, trials)
        target = TARGETS.get(kappa)
        out.append({"kappa": kappa, "tasks": len(mine), "successes": successes,
                    "trials": trials, "rate": mean, "ci95_low": low, "ci95_high": high,
                    "target": target, "met": None if target is None else mean >= target})
    return out
