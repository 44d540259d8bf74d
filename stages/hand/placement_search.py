"""Search a grasp type's hand placement and joint targets J in simulation (calibration tool).

    MUJOCO_GL=egl .venv/bin/python -m stages.hand.placement_search --case hold_hammer \
        [--start current|power] [--candidates 60 --local 60 --trials 3 --seed 0] [--json]

A case is one of stages.hand.fsr_cases.CASE_BUILDERS (the tool at the origin, ideal keypoints,
the KB's sextuple). A placement is the hand base pose in the world of that case,
world_from_hand_base [4, 4], plus the coarse-grasp targets J [6] (rad). Candidates move the
start by shifts in the wrist frame (U(+-shift_m) per axis), turns about p1 (a rotation vector
drawn in the wrist frame, angle up to turn_deg) and J offsets (U(+-joint_rad), clipped to the
actuator ranges): first ``candidates`` random ones around the start, then ``local`` ones
around the best so far at ``local_scale`` of those ranges. Each is scored on the same
``trials`` jittered trials (stages.hand.execute.evaluate_fsr with seed ``trial_seed``: common
random numbers, so candidates are compared on the same draws). The whole search is
deterministic for a seed. ``--frame-turn-deg D --frame-shift-m S`` err each trial's keypoints
as the pipeline's frames err (the wrist frame turned about p1 by up to D, p1 moved by up to S
per axis; the same errors for every candidate), so that the search prefers a placement that
survives them.

The candidate is executed exactly as the pipeline would execute it once calibrated: the grasp's
R, T (from the ideal keypoints) stay, and the candidate's wrist_from_hand_base is put in place
of the grasp type's calibration for the duration of the evaluation (in memory only). Store the
result with stages/hand/calibrate.py (CALIBRATIONS: p1, local frame, world_from_hand_base) and
J in data/grasps/library.yaml. A hold of a part lying on the table is executed as a table
scoop (stages/hand/scoop.py, calibrated with stages.hand.lying_grid), not through the grasp
type's placement; the search turns the scoop off (``scoop: False``) to search that placement.

``--start power``: a geometric seed for power grasps, the palm facing the part with the part's
axis along the index-little line, from the side the wrist frame approaches (see power_starts).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import sys
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial.transform import Rotation

from stages.geometry.primitives import unit
from stages.hand.execute import (SimExecParams, evaluate_fsr, grasp_p1, hand_base_pose,
                                 normalise_grasp)
from stages.hand.library import CTRL_HIGH, CTRL_LOW, f2f
from stages.hand.scoop import palm_facing_pose
from stages.hand.templates import hand_template, load_templates


@dataclass(frozen=True)
class SearchParams:
    """Budget and ranges of one placement search."""

    candidates: int = 60
    """Random candidates around the start."""
    local: int = 60
    """Local candidates around the best so far (after the random ones)."""
    trials: int = 3
    """Jittered trials per candidate (evaluate_fsr: +-5 mm, +-5 deg, friction U(0.5, 1))."""
    seed: int = 0
    """Seed of the candidate draws."""
    trial_seed: int = 1
    """Seed of the trials' jitter (the same for every candidate)."""
    shift_m: float = 0.02
    """Largest shift of the hand per wrist-frame axis (m)."""
    turn_deg: float = 15.0
    """Largest turn of the hand about p1 (deg)."""
    joint_rad: float = 0.3
    """Largest change of each coarse-grasp target (rad)."""
    local_scale: float = 0.4
    """Ranges of the local candidates as a fraction of the random ones."""
    wrist: str = "library"
    """The hand base's mount in the trials (SimExecParams.wrist)."""
    search_joints: bool = True
    """Also vary J (False: J stays the start's)."""
    frame_turn_deg: float = 0.0
    """> 0: every trial also gets its own error of the keypoints, as the pipeline's frames
    have (stages.hand.placement_search.frame_errors): the wrist frame turned about p1 by up to
    this angle (deg, random axis) ..."""
    frame_shift_m: float = 0.0
    """... and p1 moved by U(+-frame_shift_m) per world axis (m). The hand follows the erred
    frame (the candidate's wrist_from_hand_base stays), so the search prefers placements that
    survive the frame errors. 0, 0: the ideal keypoints in every trial."""


@dataclass
class Placement:
    """A hand placement in one case and how it scored.

    world_from_hand_base [4, 4] (m, table frame); J [6] rad (actuator order); score: mean
    trial score (see trial_score); fsr, hold_rate over the trials.
    """

    world_from_hand_base: np.ndarray
    J: np.ndarray
    score: float = float("nan")
    fsr: float = float("nan")
    hold_rate: float = float("nan")

    def as_dict(self) -> dict:
        return {"world_from_hand_base": np.round(self.world_from_hand_base, 6).tolist(),
                "J": np.round(self.J, 4).tolist(), "score": round(self.score, 4),
                "fsr": self.fsr, "hold_rate": self.hold_rate}


@dataclass
class SearchResult:
    """Outcome of search(): the start, the best placement, every candidate's score."""

    case: str
    start: Placement
    best: Placement
    scores: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"case": self.case, "start": self.start.as_dict(), "best": self.best.as_dict(),
                "evaluated": len(self.scores)}


@dataclass(frozen=True)
class Case:
    """One fsr_cases case: objects, target, grasp dict (ideal keypoints), object builder."""

    name: str
    objects: list
    target: str
    grasp: dict
    add_object: object = None

    @property
    def world_from_wrist(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = np.asarray(self.grasp["R"], float)
        out[:3, 3] = np.asarray(self.grasp["T"], float)
        return out

    @property
    def p1(self) -> np.ndarray:
        """The functional keypoint [3]: L13 along the wrist z from T (= p3)."""
        return grasp_p1(self.grasp)


def calibration_entry(case: Case, placement: Placement, source: str) -> dict:
    """The stages/hand/calibrate.py CALIBRATIONS entry of a placement: p1 [3], the local frame
    [3, 3] (columns x, y, z; the wrist frame has x = local y, y = -local x, z = local z) and
    world_from_hand_base [4, 4], rounded to 1e-6."""
    wrist = case.world_from_wrist[:3, :3]
    local = np.column_stack([-wrist[:, 1], wrist[:, 0], wrist[:, 2]])
    return {"source": source, "p1": np.round(case.p1, 6).tolist(),
            "local_frame": np.round(local, 6).tolist(),
            "world_from_hand_base": np.round(placement.world_from_hand_base, 6).tolist()}


def load_case(name: str) -> Case:
    from stages.hand.fsr_cases import CASE_BUILDERS

    if name not in CASE_BUILDERS:
        raise ValueError(f"placement_search: unknown case {name!r}; known: {sorted(CASE_BUILDERS)}")
    objects, target, grasp, add = CASE_BUILDERS[name]()
    return Case(name, objects, target, normalise_grasp(grasp), add)


def current_placement(case: Case) -> Placement:
    """The placement the grasp type has now: its wrist_from_hand_base and f2f J."""
    g = case.grasp
    J, _, _ = f2f(g["grasp_type"], g.get("force", "strong"), g.get("functional_finger"),
                  g.get("part"))
    return Placement(hand_base_pose(dict(g, scoop=False)), J)


# Where p1 (the part's near surface point) sits in the hand base frame in the power seeds (m).
# The hand closes thumb pad against finger pads about 6 cm in front of the palm (x ~ -0.06) at
# z ~ -0.10 (thumb) .. -0.13 (fingers at 0.6-0.9 rad): a part standing free can touch the palm
# (x ~ -0.02); a part lying on the table must have its equator there (its top at x ~ -0.04),
# or the fingers only press it onto the table.
POWER_P1_IN_HAND = tuple((x, 0.0, z) for x in (-0.02, -0.035, -0.045) for z in (-0.105, -0.12))


def power_starts(case: Case, p1_in_hand=POWER_P1_IN_HAND, tilts_deg=(0.0,)) -> list[Placement]:
    """Geometric seeds of a power grasp on the case's part: the palm faces the part from the
    side the wrist approaches (the wrist frame's z), the index-little line along the part's
    axis (the local frame's y, which is the wrist frame's x: the template triangle lies in the
    local y-z plane, stages/hand/templates.py), p1 at each of ``p1_in_hand`` (hand base
    frame, m), both hand directions along the axis, each tilted about the part's axis through
    p1 by ``tilts_deg`` (positive: fingertips toward the approach, i.e. down for a lying part).
    J: the grasp type's own."""
    J = current_placement(case).J
    wrist = case.world_from_wrist
    return [Placement(palm_facing_pose(case.p1, wrist[:3, 2], sign * wrist[:3, 0], tilt, at),
                      J.copy())
            for sign in (1.0, -1.0) for at in p1_in_hand for tilt in tilts_deg]


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    """[3, 3] rotation of a rotation vector [3] (axis x angle, rad)."""
    return Rotation.from_rotvec(rotvec).as_matrix()


def perturb(case: Case, placement: Placement, rng: np.random.Generator, params: SearchParams,
            scale: float = 1.0) -> Placement:
    """A candidate around ``placement``: wrist-frame shift, turn about p1, J offset."""
    wrist_rot = case.world_from_wrist[:3, :3]
    shift = wrist_rot @ rng.uniform(-1, 1, 3) * params.shift_m * scale
    direction = unit(rng.normal(size=3))
    angle = np.radians(params.turn_deg) * scale * rng.uniform(0, 1)
    rot = wrist_rot @ _rotation(direction * angle) @ wrist_rot.T
    p1 = case.p1
    pose = placement.world_from_hand_base.copy()
    pose[:3, :3] = rot @ pose[:3, :3]
    pose[:3, 3] = p1 + rot @ (pose[:3, 3] - p1) + shift
    J = placement.J.copy()
    dj = rng.uniform(-1, 1, 6) * params.joint_rad * scale
    if params.search_joints:
        J = np.clip(J + dj, CTRL_LOW, CTRL_HIGH)
    return Placement(pose, J)


@contextlib.contextmanager
def placement_in_place(case: Case, world_from_hand_base: np.ndarray):
    """Within the block, the case's grasp type (and part) is calibrated to put the hand base at
    world_from_hand_base for the case's own wrist pose (in memory; the YAML is untouched)."""
    g = case.grasp
    t = hand_template(g["grasp_type"], g.get("functional_finger", "none"))
    entry = load_templates()[g["grasp_type"]][t["functional_finger"]]
    wrist_from_hand = np.linalg.inv(case.world_from_wrist) @ world_from_hand_base
    parts = entry.setdefault("calibrated_parts", {})
    part = g.get("part")
    saved = parts.get(part)
    parts[part] = {"wrist_from_hand_base": wrist_from_hand.tolist()}
    if saved is not None and "approach_wrist" in saved:  # searched with the same approach
        parts[part]["approach_wrist"] = saved["approach_wrist"]
    try:
        yield
    finally:
        if saved is None:
            del parts[part]
        else:
            parts[part] = saved
        if not parts:
            del entry["calibrated_parts"]


def trial_score(verdict: dict) -> float:
    """Success 1, plus partial credit that orders the failures: held 2 s (0.5), rise toward the
    lift threshold (0.25), share of the six gravity directions kept (0.25), functional travel
    toward half its range (0.25); minus up to 1 for hand-object penetration beyond 5 mm at any
    time (full at 15 mm: a part squeezed through a finger 'holds' in MuJoCo), and the same for
    hand-table penetration (a rigid hand base goes through the table top)."""
    checks = verdict["checks"]
    score = float(verdict["success"]) + 0.5 * float(checks["held_2s"])
    score += 0.25 * float(np.clip(verdict["rise_m"] / 0.10, 0.0, 1.0))
    gravity = checks.get("gravity") or {}
    if gravity and checks["held_2s"]:  # an object left on the table 'passes' some directions
        score += 0.25 * float(np.mean(list(gravity.values())))
    if "functional_travel_fraction" in checks:
        score += 0.25 * float(np.clip(checks["functional_travel_fraction"] / 0.5, 0.0, 1.0))
    for depth in (verdict["penetration_peak_m"], verdict["table_penetration_peak_m"]):
        score -= float(np.clip((depth - 0.005) / 0.010, 0.0, 1.0))
    return score


def frame_errors(case: Case, count: int, turn_deg: float, shift_m: float, seed: int
                 ) -> list[np.ndarray]:
    """``count`` erred wrist frames world_from_wrist [4, 4] of the case (deterministic for a
    seed): the ideal one turned about p1 by U(0, turn_deg) about a random axis, then moved with
    p1 by U(+-shift_m) per world axis."""
    rng = np.random.default_rng(seed)
    wrist, p1 = case.world_from_wrist, case.p1
    out = []
    for _ in range(count):
        rot = _rotation(unit(rng.normal(size=3)) * np.radians(turn_deg) * rng.uniform(0, 1))
        erred = wrist.copy()
        erred[:3, :3] = rot @ wrist[:3, :3]
        erred[:3, 3] = p1 + rot @ (wrist[:3, 3] - p1) + rng.uniform(-shift_m, shift_m, 3)
        out.append(erred)
    return out


def evaluate_placement(case: Case, placement: Placement, trials: int, seed: int,
                       params: SimExecParams = SimExecParams(render=False),
                       frame_turn_deg: float = 0.0, frame_shift_m: float = 0.0) -> Placement:
    """``placement`` scored on ``trials`` jittered trials (evaluate_fsr, seed ``seed``); with
    a frame error (SearchParams.frame_turn_deg, frame_shift_m) trial k runs on the k-th of
    frame_errors(..., seed), the hand placed relative to that erred wrist frame."""
    grasp = dict(case.grasp, J=np.asarray(placement.J, float).tolist(), scoop=False)
    with placement_in_place(case, placement.world_from_hand_base):
        if frame_turn_deg <= 0 and frame_shift_m <= 0:
            verdicts = evaluate_fsr(case.objects, case.target, grasp, trials=trials, seed=seed,
                                    params=params, add_object=case.add_object)["per_trial"]
        else:
            verdicts = []
            for k, wrist in enumerate(frame_errors(case, trials, frame_turn_deg, frame_shift_m,
                                                   seed)):
                erred = dict(grasp, R=wrist[:3, :3].tolist(), T=wrist[:3, 3].tolist())
                verdicts += evaluate_fsr(case.objects, case.target, erred, trials=1,
                                         seed=seed + 1000 * (k + 1), params=params,
                                         add_object=case.add_object)["per_trial"]
    scores = [trial_score(v) for v in verdicts]
    return replace(placement, score=float(np.mean(scores)),
                   fsr=float(np.mean([v["success"] for v in verdicts])),
                   hold_rate=float(np.mean([v["checks"]["held_2s"] for v in verdicts])))


def search(case: Case, starts: list[Placement], params: SearchParams = SearchParams(),
           progress: bool = True) -> SearchResult:
    """Random then local search from the best of ``starts`` (see the module doc)."""
    from tqdm import tqdm

    rng = np.random.default_rng(params.seed)

    def score(placement: Placement) -> Placement:
        return evaluate_placement(case, placement, params.trials, params.trial_seed,
                                  SimExecParams(render=False, wrist=params.wrist),
                                  frame_turn_deg=params.frame_turn_deg,
                                  frame_shift_m=params.frame_shift_m)

    scored = [score(s) for s in starts]
    start = max(scored, key=lambda p: p.score)
    best = start
    history = [p.score for p in scored]
    total = params.candidates + params.local
    bar = tqdm(total=total, desc=f"search {case.name}", file=sys.stderr,
               disable=None if progress else True)
    for k in range(total):
        local = k >= params.candidates
        centre = best if local else start
        cand = perturb(case, centre, rng, params, params.local_scale if local else 1.0)
        cand = score(cand)
        history.append(cand.score)
        if cand.score > best.score:
            best = cand
        bar.update(1)
        bar.set_postfix(best=f"{best.score:.2f}", fsr=f"{best.fsr:.2f}", held=f"{best.hold_rate:.2f}")
    bar.close()
    return SearchResult(case.name, start, best, history)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", required=True, help="a stages.hand.fsr_cases case, e.g. hold_hammer")
    ap.add_argument("--start", choices=("current", "power"), default="current",
                    help="current: the grasp type's placement and J; power: power_starts seeds")
    ap.add_argument("--tilts", default="0", help="power seeds: comma-separated tilts (deg) "
                    "about the part's axis")
    ap.add_argument("--start-json", help="a JSON file {world_from_hand_base, J} to start from "
                    "(e.g. the --json output's best of an earlier search)")
    ap.add_argument("--candidates", type=int, default=SearchParams.candidates)
    ap.add_argument("--local", type=int, default=SearchParams.local)
    ap.add_argument("--trials", type=int, default=SearchParams.trials)
    ap.add_argument("--seed", type=int, default=SearchParams.seed)
    ap.add_argument("--trial-seed", type=int, default=SearchParams.trial_seed)
    ap.add_argument("--shift-m", type=float, default=SearchParams.shift_m)
    ap.add_argument("--turn-deg", type=float, default=SearchParams.turn_deg)
    ap.add_argument("--joint-rad", type=float, default=SearchParams.joint_rad)
    ap.add_argument("--frame-turn-deg", type=float, default=SearchParams.frame_turn_deg,
                    help="each trial's keypoints erred: wrist frame turned about p1 by up to "
                    "this (deg)")
    ap.add_argument("--frame-shift-m", type=float, default=SearchParams.frame_shift_m,
                    help="... and p1 moved by up to this per axis (m)")
    ap.add_argument("--wrist", choices=("library", "rigid", "impedance"),
                    default=SearchParams.wrist, help="the hand base's mount in the trials")
    ap.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    args = ap.parse_args(argv)
    case = load_case(args.case)
    if args.start_json:
        with open(args.start_json) as f:
            doc = json.load(f)
        doc = doc.get("best", doc)
        starts = [Placement(np.asarray(doc["world_from_hand_base"], float),
                            np.asarray(doc["J"], float))]
    elif args.start == "power":
        starts = power_starts(case, tilts_deg=[float(t) for t in args.tilts.split(",")])
    else:
        starts = [current_placement(case)]
    params = SearchParams(candidates=args.candidates, local=args.local, trials=args.trials,
                          seed=args.seed, trial_seed=args.trial_seed, shift_m=args.shift_m,
                          turn_deg=args.turn_deg, joint_rad=args.joint_rad,
                          frame_turn_deg=args.frame_turn_deg, frame_shift_m=args.frame_shift_m,
                          wrist=args.wrist)
    res = search(case, starts, params)
    print(f"{case.name}: start score {res.start.score:.3f} (fsr {res.start.fsr:.2f}) -> best "
          f"{res.best.score:.3f} (fsr {res.best.fsr:.2f}, held {res.best.hold_rate:.2f}) over "
          f"{len(res.scores)} evaluations of {params.trials} trials", file=sys.stderr)
    print("world_from_hand_base:", np.round(res.best.world_from_hand_base, 6).tolist(),
          file=sys.stderr)
    print("J:", np.round(res.best.J, 4).tolist(), file=sys.stderr)
    print("CALIBRATIONS entry:", json.dumps(calibration_entry(case, res.best, "...")),
          file=sys.stderr)
    if args.json:
        print(json.dumps(res.as_dict()))


if __name__ == "__main__":
    main()
