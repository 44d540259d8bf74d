"""Per-intent FSR with Wilson intervals (stages/metrics/fsr.py)."""
from __future__ import annotations

import pytest

from stages.metrics.fsr import per_intent, wilson_interval


def test_wilson_interval_matches_the_closed_form_and_stays_in_range():
    # 7 of 10: the textbook Wilson 95 % interval is 0.397-0.892
    low, high = wilson_interval(7, 10)
    assert low == pytest.approx(0.3968, abs=1e-3) and high == pytest.approx(0.8922, abs=1e-3)
    assert wilson_interval(0, 10)[0] == 0.0 and 0.0 < wilson_interval(0, 10)[1] < 0.35
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(10, 10)[0] > 0.65
    assert wilson_interval(0, 0) == (0.0, 1.0)
    # more trials, a narrower interval around the same rate
    assert (lambda a, b: (b[1] - b[0]) < (a[1] - a[0]))(wilson_interval(5, 10),
                                                        wilson_interval(50, 100))


def test_per_intent_pools_trials_counts_failed_runs_and_judges_the_target():
    rows = [{"kappa": "hold", "fsr": 1.0, "trials": 10, "fsr_gt_keypoints": 1.0},
            {"kappa": "hold", "fsr": 0.8, "trials": 10, "fsr_gt_keypoints": None},
            {"kappa": "press", "fsr": 0.7, "trials": 10, "fsr_gt_keypoints": 0.9},
            {"kappa": "press", "fsr": 0.0, "trials": 10, "error": "query: not found"}]
    by = {r["kappa"]: r for r in per_intent(rows)}
    assert by["hold"]["successes"] == 18 and by["hold"]["trials"] == 20
    assert by["hold"]["rate"] == pytest.approx(0.9) and by["hold"]["met"] is True
    assert by["hold"]["ci95_low"] < 0.9 < by["hold"]["ci95_high"]
    # the failed run counts as 0 of its 10 trials: 7 / 20, under the 0.7 target
    assert by["press"]["trials"] == 20 and by["press"]["rate"] == pytest.approx(0.35)
    assert by["press"]["met"] is False and by["press"]["target"] == 0.7
    # the bound skips rows without a ground-truth rate but still counts their tasks
    gt = {r["kappa"]: r for r in per_intent(rows, "fsr_gt_keypoints")}
    assert gt["hold"]["trials"] == 10 and gt["hold"]["tasks"] == 2
    assert gt["press"]["successes"] == 9 and gt["press"]["trials"] == 10
