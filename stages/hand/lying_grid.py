"""Grid probe of hold placements on a part lying on the table (calibration tool).

    MUJOCO_GL=egl .venv/bin/python -m stages.hand.lying_grid --case hold_flashlight \
        [--tilts -10,0,10] [--xs -0.05,-0.055] [--zs -0.125,-0.135] [--thumb 0.3,0.35] \
        [--fingers 0.7,0.9] [--finger-force 5,10] [--trials 2] [--workers 2] [--json out.json] \
        [--picture end_on.png]

The random search of stages.hand.placement_search moves a start by a few centimetres and
degrees; this probe lays a regular grid over the geometry a lying rod leaves the hand instead.
Every point puts the part's centre (its axis at the height of p1 minus the part's radius) at
a chosen position in the hand base frame (fingers -z, palm -x, index +y): x = depth below the
palm, z = distance from the wrist along the fingers. At tilt 0 the palm faces down with the
index-little line along the part's axis; ``tilts`` turn the hand about that axis (positive:
fingertips down). Each point also sets the pre-grasp posture's thumb pitch (the thumb hangs
below the palm and must clear the part on the way down), the coarse-grasp J and the fingers'
force limits. Points run through the same jittered trials as the placement search
(evaluate_placement, trial_score), in parallel processes.
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import dataclass, replace

import numpy as np

from stages.hand.placement_search import (Case, Placement, evaluate_placement, load_case,
                                          palm_facing_pose)

THUMB_YAW_OPPOSED = 1.30
"""Thumb yaw of every grid posture (rad): opposed, at its limit, as in the hold types."""


@dataclass(frozen=True)
class GridPoint:
    """One probe: the part centre in the hand base frame (m), the hand's tilt about the part's
    axis (deg), pre-grasp thumb pitch and coarse-grasp thumb pitch and finger flexion (rad),
    the fingers' force limit (N; the thumb keeps 10 N)."""

    tilt_deg: float
    centre_in_hand: tuple[float, float, float]
    thumb_pre_rad: float
    thumb_rad: float
    finger_rad: float
    finger_force_n: float

    def J(self) -> np.ndarray:
        return np.array([THUMB_YAW_OPPOSED, self.thumb_rad] + [self.finger_rad] * 4)

    def preshape(self) -> np.ndarray:
        return np.array([THUMB_YAW_OPPOSED, self.thumb_pre_rad, 0.0, 0.0, 0.0, 0.0])

    def force_limits(self) -> np.ndarray:
        return np.array([10.0, 10.0] + [self.finger_force_n] * 4)


def lying_part_axis(case: Case) -> tuple[np.ndarray, np.ndarray, float]:
    """(centre [3], axis [3] unit, radius m) of the case's lying part: the axis is the wrist
    frame's x (the local frame's y, the part's structural axis); the centre lies below p1 (the
    part's top) by the radius, half the part's height."""
    from stages.scene.objects import get_object

    if case.world_from_wrist[2, 2] > -0.9:  # a lying part's hold approaches from above
        raise ValueError(f"lying_grid: the part of case {case.name!r} is not lying (its hold "
                         f"approaches along {np.round(case.world_from_wrist[:3, 2], 2)})")
    placed = next(o for o in case.objects if o["name"] == case.target)
    world_from_object = np.asarray(placed["world_from_object"], float)
    vertices = get_object(case.target).part_mesh(case.grasp["part"]).vertices
    heights = vertices @ world_from_object[:3, :3].T[:, 2] + world_from_object[2, 3]
    radius = 0.5 * float(case.p1[2] - heights.min())
    return case.p1 - np.array([0.0, 0.0, radius]), case.world_from_wrist[:3, 0].copy(), radius


def grid_pose(centre: np.ndarray, axis: np.ndarray, tilt_deg: float,
              centre_in_hand: tuple[float, float, float]) -> np.ndarray:
    """world_from_hand_base [4, 4]: palm facing down (hand -x = world down) with the hand's y
    along ``axis``, turned by tilt_deg about the axis, placed so that ``centre`` (world, m)
    sits at ``centre_in_hand`` (hand base frame, m)."""
    return palm_facing_pose(centre, np.array([0.0, 0.0, -1.0]), axis, tilt_deg, centre_in_hand)


def evaluate_point(case: Case, point: GridPoint, trials: int, seed: int) -> dict:
    """The point's scored placement (evaluate_placement) as a JSON-ready dict."""
    centre, axis, _ = lying_part_axis(case)
    probe = replace(case, grasp=dict(case.grasp, F=point.force_limits().tolist(),
                                     preshape=point.preshape().tolist()))
    placed = evaluate_placement(probe, Placement(grid_pose(centre, axis, point.tilt_deg,
                                                           point.centre_in_hand), point.J()),
                                trials, seed)
    return {**point.__dict__, "score": round(placed.score, 4), "fsr": placed.fsr,
            "hold_rate": placed.hold_rate}


def end_on_strip(case: Case, point: GridPoint, size: tuple[int, int] = (400, 300)
                 ) -> tuple[bytes, dict]:
    """(PNG bytes, verdict) of one nominal execution of the point (no jitter, the stage's
    friction), its six phases seen along the part's axis through a near-orthographic camera."""
    from stages.hand.execute import SimExecParams, execute_grasp
    from stages.hand.placement_search import placement_in_place

    centre, axis, _ = lying_part_axis(case)
    grasp = dict(case.grasp, J=point.J().tolist(), F=point.force_limits().tolist(),
                 preshape=point.preshape().tolist())
    view = (float(np.degrees(np.arctan2(axis[1], axis[0]))), -3.0, 4.0)
    pose = grid_pose(centre, axis, point.tilt_deg, point.centre_in_hand)
    with placement_in_place(case, pose):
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
    ap.add_argument("--tilts", type=_floats, default=[-10.0, 0.0, 10.0], help="deg")
    ap.add_argument("--xs", type=_floats, default=[-0.046, -0.05, -0.054],
                    help="part centre below the palm, hand base x (m)")
    ap.add_argument("--zs", type=_floats, default=[-0.125, -0.13, -0.135],
                    help="part centre along the fingers, hand base z (m)")
    ap.add_argument("--y", type=float, default=0.005, help="hand base y of the centre (m)")
    ap.add_argument("--thumb-pre", type=_floats, default=[0.25, 0.3, 0.35], help="rad")
    ap.add_argument("--thumb-close", type=_floats, default=[0.0, 0.1],
                    help="coarse-grasp thumb pitch minus the pre-grasp one (rad)")
    ap.add_argument("--fingers", type=_floats, default=[0.7, 0.9], help="rad")
    ap.add_argument("--finger-force", type=_floats, default=[3.0, 5.0, 10.0], help="N")
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1, help="trial seed (common to every point)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write every point's result here")
    ap.add_argument("--picture", default=None,
                    help="PNG: the best point's phases seen along the part's axis")
    args = ap.parse_args(argv)
    try:
        lying_part_axis(load_case(args.case))  # fail early on an unknown or standing case
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    points = [GridPoint(t, (x, args.y, z), pre, min(pre + d, 0.52), f, force)
              for t, x, z, pre, d, f, force in itertools.product(
                  args.tilts, args.xs, args.zs, args.thumb_pre, args.thumb_close, args.fingers,
                  args.finger_force)]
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
        fields["centre_in_hand"] = tuple(fields["centre_in_hand"])
        png, _ = end_on_strip(load_case(args.case), GridPoint(**fields))
        with open(args.picture, "wb") as fh:
            fh.write(png)
    print(json.dumps({"case": args.case, "points": len(results),
                      "held": sum(r["hold_rate"] > 0 for r in results),
                      "succeeded": sum(r["fsr"] > 0 for r in results),
                      "best": best}, indent=1))


if __name__ == "__main__":
    main()
