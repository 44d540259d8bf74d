"""Grid probe of table-scoop postures for a part lying on the table (calibration tool).

    MUJOCO_GL=egl .venv/bin/python -m stages.hand.lying_grid --case hold_flashlight \
        [--tilts 5,8,11] [--xs -0.025,-0.028 | --table-depths -0.065] [--zs -0.125,-0.135] \
        [--thumb-pre 0.3] [--thumb-close 0.22] [--finger-pre 0.5] [--fingers 1.2,1.34] \
        [--finger-force 10] [--sweeps -0.04,-0.06] [--trials 2] [--workers 2] \
        [--json out.json] [--picture end_on.png]

A lying part is held by the table scoop of stages/hand/scoop.py; this probe lays a regular
grid over its posture. Every point puts the part's top p1 at (x, y, z) of the hand base frame
(fingers -z, palm -x, index +y: x = depth below the hand base, z = distance along the
fingers), the palm facing down with the index-little line along the part's axis and turned by
``tilts`` about it (positive: fingertips down); it sets the pre-grasp thumb pitch and finger
flexion, the coarse-grasp ones, the fingers' force limit and the sweep of the hand along its
finger axis during the close (``sweeps``, m, hand z). Points run through the placement
search's jittered trials (evaluate_fsr, trial_score), in parallel processes; the best one is
the posture to write into data/grasps/library.yaml (``lying_scoop``).
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import dataclass

import numpy as np

from stages.hand.execute import SimExecParams, evaluate_fsr, execute_grasp, lying_scoop
from stages.hand.placement_search import Case, load_case, trial_score
from stages.hand.scoop import ScoopPosture

THUMB_YAW_OPPOSED = 1.30
"""Thumb yaw of every grid posture (rad): opposed, at its limit, as in the hold types."""


@dataclass(frozen=True)
class GridPoint:
    """One probe: the part's top in the hand base frame (m), the hand's tilt about the part's
    axis (deg), pre-grasp and coarse-grasp thumb pitch and finger flexion (rad), the fingers'
    force limit (N; the thumb keeps 10 N) and the sweep along the hand's z (m)."""

    tilt_deg: float
    p1_in_hand: tuple[float, float, float]
    thumb_pre_rad: float
    thumb_rad: float
    finger_pre_rad: float
    finger_rad: float
    finger_force_n: float
    sweep_z_m: float
    table_depth_m: float | None = None
    """Where set, the table's depth below the hand base (m), which replaces p1_in_hand's x."""

    def posture(self) -> ScoopPosture:
        return ScoopPosture(
            self.tilt_deg, tuple(self.p1_in_hand),
            (THUMB_YAW_OPPOSED, self.thumb_pre_rad) + (self.finger_pre_rad,) * 4,
            (THUMB_YAW_OPPOSED, self.thumb_rad) + (self.finger_rad,) * 4,
            (10.0, 10.0) + (self.finger_force_n,) * 4, (0.0, 0.0, self.sweep_z_m),
            self.table_depth_m)


def lying_axis(case: Case) -> np.ndarray:
    """The case's lying part's axis [3] (the wrist frame's x, the local frame's y); refuses a
    case whose grasp is not a lying hold."""
    if lying_scoop(case.grasp) is None:
        raise ValueError(f"lying_grid: the part of case {case.name!r} is not lying (its hold "
                         f"approaches along {np.round(case.world_from_wrist[:3, 2], 2)})")
    return case.world_from_wrist[:3, 0].copy()


def probe_grasp(case: Case, point: GridPoint) -> dict:
    """The case's grasp with the point's scoop posture."""
    return dict(case.grasp, scoop=point.posture().as_dict())


def evaluate_point(case: Case, point: GridPoint, trials: int, seed: int) -> dict:
    """The point's score (mean trial_score), FSR and hold rate as a JSON-ready dict."""
    verdicts = evaluate_fsr(case.objects, case.target, probe_grasp(case, point), trials=trials,
                            seed=seed, params=SimExecParams(render=False),
                            add_object=case.add_object)["per_trial"]
    score = float(np.mean([trial_score(v) for v in verdicts]))
    return {**point.__dict__, "score": round(score, 4),
            "fsr": float(np.mean([v["success"] for v in verdicts])),
            "hold_rate": float(np.mean([v["checks"]["held_2s"] for v in verdicts]))}


def end_on_strip(case: Case, point: GridPoint | None = None, size: tuple[int, int] = (400, 300)
                 ) -> tuple[bytes, dict]:
    """(PNG bytes, verdict) of one nominal execution (no jitter, the stage's friction) of the
    point's posture (None: the library's), its six phases seen along the part's axis through a
    near-orthographic camera."""
    axis = lying_axis(case)
    grasp = case.grasp if point is None else probe_grasp(case, point)
    view = (float(np.degrees(np.arctan2(axis[1], axis[0]))), -3.0, 4.0)
    res = execute_grasp(case.objects, case.target, grasp,
                        SimExecParams(render=True, render_size=size, strip_view=view),
                        add_object=case.add_object)
    return res.strip_png, res.verdict


_WORKER_CASE: dict = {}


def _load_worker_case(name: str) -> None:
    _WORKER_CASE["case"] = load_case(name)  # once per worker process, not once per point


def _evaluate(job: tuple) -> dict:
    point, trials, seed = job
    return evaluate_point(_WORKER_CASE["case"], point, trials, seed)


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v]


def main(argv: list[str] | None = None) -> None:
    from multiprocessing import Pool

    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", required=True, help="a lying-part hold case of stages.hand.fsr_cases")
    ap.add_argument("--tilts", type=_floats, default=[5.0, 8.0, 11.0], help="deg")
    ap.add_argument("--xs", type=_floats, default=[-0.025, -0.028, -0.031],
                    help="the part's top below the hand base, hand base x (m)")
    ap.add_argument("--table-depths", type=_floats, default=None,
                    help="the table's depth below the hand base (m, hand x); replaces --xs: "
                         "p1 sits at it plus its height above the table")
    ap.add_argument("--zs", type=_floats, default=[-0.125, -0.135],
                    help="the part's top along the fingers, hand base z (m)")
    ap.add_argument("--y", type=float, default=0.005, help="hand base y of the top (m)")
    ap.add_argument("--thumb-pre", type=_floats, default=[0.3], help="rad")
    ap.add_argument("--thumb-close", type=_floats, default=[0.22],
                    help="coarse-grasp thumb pitch minus the pre-grasp one (rad)")
    ap.add_argument("--finger-pre", type=_floats, default=[0.5], help="rad")
    ap.add_argument("--fingers", type=_floats, default=[1.2, 1.34], help="rad")
    ap.add_argument("--finger-force", type=_floats, default=[10.0], help="N")
    ap.add_argument("--sweeps", type=_floats, default=[-0.04, -0.06],
                    help="hand travel along its z during the close (m; negative: toward "
                         "the fingertips)")
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1, help="trial seed (common to every point)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write every point's result here")
    ap.add_argument("--picture", default=None,
                    help="PNG: the best point's phases seen along the part's axis")
    args = ap.parse_args(argv)
    try:
        lying_axis(load_case(args.case))  # fail early on an unknown or standing case
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    # with table depths, x is not used (0) and each depth is a grid axis in its place
    depths = args.table_depths or [None]
    xs = [0.0] if args.table_depths else args.xs
    points = [GridPoint(t, (x, args.y, z), pre, min(pre + d, 0.52), fpre, f, force, sweep,
                        depth)
              for t, x, depth, z, pre, d, fpre, f, force, sweep in itertools.product(
                  args.tilts, xs, depths, args.zs, args.thumb_pre, args.thumb_close,
                  args.finger_pre, args.fingers, args.finger_force, args.sweeps)]
    jobs = [(p, args.trials, args.seed) for p in points]
    results = []
    with Pool(args.workers, initializer=_load_worker_case, initargs=(args.case,)) as pool:
        for res in tqdm(pool.imap(_evaluate, jobs), total=len(jobs), file=sys.stderr,
                        desc=f"grid {args.case}"):
            results.append(res)
    results.sort(key=lambda r: -r["score"])  # stable: ties keep the grid's order
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    best = results[0]
    if args.picture:
        fields = {k: best[k] for k in GridPoint.__dataclass_fields__}
        fields["p1_in_hand"] = tuple(fields["p1_in_hand"])
        png, _ = end_on_strip(load_case(args.case), GridPoint(**fields))
        with open(args.picture, "wb") as fh:
            fh.write(png)
    print(json.dumps({"case": args.case, "points": len(results),
                      "held": sum(r["hold_rate"] > 0 for r in results),
                      "succeeded": sum(r["fsr"] > 0 for r in results),
                      "best": best}, indent=1))


if __name__ == "__main__":
    main()
