"""Where a pipeline grasp loses to the ground-truth one (diagnostic).

    MUJOCO_GL=egl .venv/bin/python -m stages.hand.frame_error --store STORE --grasp KEY \
        [--trials 10] [--seed 0] [--json]

KEY: a grasp artifact's key or its first digits (the "grasp key" column of `blada eval fsr`
in docs/RESULTS.md). The grasp's scene comes from its capture artifact upstream. The ideal
grasp is the one `blada eval fsr` runs as the upper bound (stages.hand.fsr_cases.
scene_ideal_grasp: ground-truth p1 and local frame, the pipeline's own sextuple). The
pipeline's wrist frame is expressed in the ideal one: a rotation about p1 (a rotation vector
in the ideal wrist axes: x little -> functional finger, y across, z the approach) and a shift
of p1. The same jittered trials (evaluate_fsr, one seed) then run the pipeline's grasp, the
ideal one, and the ideal one moved by each part of the error alone, so the table says which
part of the localisation the grasp's placement does not tolerate.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.store import Store
from stages.hand.execute import evaluate_fsr, normalise_grasp
from stages.hand.templates import hand_template

AXES = ("x", "y", "z")


def find_key(store: Store, stage: str, prefix: str) -> str:
    """The one stored key of ``stage`` that starts with ``prefix``."""
    folder = store.artifacts / stage
    keys = sorted(p.name for p in folder.glob(f"{prefix}*") if (p / "meta.json").is_file())
    if len(keys) != 1:
        raise SystemExit(f"frame_error: {len(keys)} {stage} artifacts in {folder} start with "
                         f"{prefix!r}; give more digits")
    return keys[0]


def upstream(store: Store, stage: str, key: str, wanted: str) -> str:
    """The key of the ``wanted`` artifact the given one was computed from."""
    todo, seen = [(stage, key)], set()
    while todo:
        s, k = todo.pop()
        if (s, k) in seen or not store.exists(s, k):
            continue
        seen.add((s, k))
        for s_in, k_in in store.meta(s, k).get("inputs", {}).items():
            if s_in == wanted:
                return k_in
            todo.append((s_in, k_in))
    raise SystemExit(f"frame_error: no {wanted} artifact upstream of {stage}/{key[:12]}")


def wrist(grasp: dict) -> tuple[np.ndarray, np.ndarray]:
    """(R [3, 3], p1 [3]) of a grasp: its wrist frame and functional point, p1 = T + L13 z
    (KGT3D+: z = (p1 - p3) / |p1 - p3|, T = p3)."""
    g = normalise_grasp(grasp)
    R, T = np.asarray(g["R"], float), np.asarray(g["T"], float)
    L13 = hand_template(g["grasp_type"], g.get("functional_finger", "none"))["L13"]
    return R, T + L13 * R[:, 2]


def wrist_error(ideal: dict, grasp: dict) -> tuple[np.ndarray, np.ndarray]:
    """(rotation vector [3] rad, p1 shift [3] m) of grasp's wrist frame, both in the ideal
    wrist axes: R_grasp = R_ideal @ exp(rotvec), p1_grasp = p1_ideal + R_ideal @ shift."""
    Ri, pi = wrist(ideal)
    Rg, pg = wrist(grasp)
    return Rotation.from_matrix(Ri.T @ Rg).as_rotvec(), Ri.T @ (pg - pi)


def moved(ideal: dict, rotvec: np.ndarray, shift: np.ndarray) -> dict:
    """The ideal grasp turned about its p1 by rotvec (ideal wrist axes) and moved by shift."""
    Ri, pi = wrist(ideal)
    R = Ri @ Rotation.from_rotvec(rotvec).as_matrix()
    L13 = np.linalg.norm(np.asarray(normalise_grasp(ideal)["T"], float) - pi)
    p1 = pi + Ri @ shift
    return dict(ideal, R=R.tolist(), T=(p1 - L13 * R[:, 2]).tolist())


def variants(ideal: dict, grasp: dict) -> dict[str, dict]:
    """Name -> grasp: the pipeline's, the ideal, and the ideal with each error part alone."""
    rotvec, shift = wrist_error(ideal, grasp)
    out = {"pipeline": grasp, "ideal": ideal}
    for k, axis in enumerate(AXES):
        part = np.zeros(3)
        part[k] = rotvec[k]
        out[f"ideal, turned about wrist {axis} only"] = moved(ideal, part, np.zeros(3))
    out["ideal, whole turn"] = moved(ideal, rotvec, np.zeros(3))
    out["ideal, p1 shift only"] = moved(ideal, np.zeros(3), shift)
    for k, axis in enumerate(AXES):
        part = np.zeros(3)
        part[k] = shift[k]
        out[f"ideal, p1 shifted along wrist {axis} only"] = moved(ideal, np.zeros(3), part)
    return out


def diagnose(store: Store, grasp_key: str, trials: int = 10, seed: int = 0) -> dict:
    from pipeline.evaluation import frame_fit
    from stages.hand.fsr_cases import scene_ideal_grasp

    key = find_key(store, "grasp", grasp_key)
    grasp = store.load("grasp", key).record
    capture = store.load("capture", upstream(store, "grasp", key, "capture")).record
    tool = store.load("klp", upstream(store, "grasp", key, "klp")).record["tool"]
    sextuple = {"tool": tool, **{k: grasp[k] for k in ("g_a", "g_t", "g_f", "g_r", "kappa",
                                                       "tau")}}
    # the ground truth follows the frame rules this grasp's frame stage ran with
    fit = frame_fit(store.meta("frame", upstream(store, "grasp", key, "frame")).get("params"))
    ideal = scene_ideal_grasp(capture["objects"], tool, sextuple, fit)
    rotvec, shift = wrist_error(ideal, grasp)
    rows = []
    for name, g in variants(ideal, grasp).items():
        res = evaluate_fsr(capture["objects"], tool, g, trials=trials, seed=seed)
        rows.append({"grasp": name, "fsr": res["fsr"], "hold_rate": res["hold_rate"]})
    return {"grasp_key": key[:12], "tool": tool, "kappa": grasp["kappa"], "g_a": grasp["g_a"],
            "turn_deg": np.round(np.degrees(rotvec), 2).tolist(),
            "turn_total_deg": round(float(np.degrees(np.linalg.norm(rotvec))), 2),
            "p1_shift_mm": np.round(shift * 1000, 1).tolist(), "trials": trials, "seed": seed,
            "rows": rows}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", required=True, type=Path, help="BLADA_HOME of the evaluation")
    ap.add_argument("--grasp", required=True, help="grasp artifact key or its first digits")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = diagnose(Store(args.store), args.grasp, args.trials, args.seed)
    if args.json:
        print(json.dumps(res, indent=1))
        return
    print(f"{res['tool']} {res['kappa']} ({res['g_a']}), grasp {res['grasp_key']}: turn "
          f"{res['turn_deg']} deg about the ideal wrist x, y, z ({res['turn_total_deg']} deg), "
          f"p1 shift {res['p1_shift_mm']} mm")
    for row in res["rows"]:
        print(f"  {row['grasp']:34s} FSR {row['fsr']:.2f}  hold {row['hold_rate']:.2f}")


if __name__ == "__main__":
    main()
