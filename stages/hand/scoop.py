"""Holds of a part lying on the table: the table scoop.

Closing on a rod that lies on the table puts every contact at or above its equator (the
fingertips meet the table before they pass under it), and the rod squeezes out of the hand on
the lift (docs/results/sim.md, session 20). The scoop instead comes down palm first, the
part's top just under the palm, fingers half curled beyond it and the thumb hanging on the
near side; while the fingers close, the hand slides along its finger axis (``sweep_m``), so
the thumb pad runs along the table into the part's lower near side, lifts it off the table
and rolls it into the curling fingers (docs/results/sim.md, session 21).

Which holds: kappa "hold" of a rod or handle approached within ``max_approach_deg`` of straight
down (the frame stage's rule for a part lying on the table: z = gravity). The posture is the
library's (data/grasps/library.yaml, ``lying_scoop``): a default and optional ones per
functional part, calibrated with ``python -m stages.hand.lying_grid``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from stages.geometry.primitives import unit
from stages.hand.library import CTRL_HIGH, CTRL_LOW, load_grasp_library

DOWN = np.array([0.0, 0.0, -1.0])
SCOOPED_TOPOLOGIES = ("rod", "handle")


@dataclass(frozen=True)
class ScoopPosture:
    """One scoop: the hand's turn about the part's axis (deg, positive: fingertips down), where
    the part's top point p1 sits in the hand base frame (m; fingers -z, palm -x, index +y),
    the pre-grasp and coarse-grasp actuator targets (rad), the fingertip force limits (N) and
    the sweep of the hand during the close (m, hand base frame).

    table_depth_m: where set, the table plane's depth below the hand base (m, hand x)
    replaces p1_in_hand's x: p1 then sits at that depth plus its own height above the table,
    so that the fingers curl the same way over the table whatever the part's thickness (the
    flashlight's, hammer's and umbrella's best postures all had the table 6.3-6.5 cm below
    the hand base)."""

    tilt_deg: float
    p1_in_hand: tuple[float, float, float]
    preshape: tuple[float, ...]
    targets: tuple[float, ...]
    force_n: tuple[float, ...]
    sweep_m: tuple[float, float, float]
    table_depth_m: float | None = None

    @classmethod
    def from_dict(cls, entry: dict) -> "ScoopPosture":
        depth = entry.get("table_depth_m")
        posture = cls(float(entry["tilt_deg"]), *(tuple(float(v) for v in entry[k]) for k in (
            "p1_in_hand", "preshape", "targets", "force_n", "sweep_m")),
            table_depth_m=None if depth is None else float(depth))
        for key in ("preshape", "targets"):
            vec = np.asarray(getattr(posture, key))
            if vec.shape != (6,) or np.any(vec < CTRL_LOW) or np.any(vec > CTRL_HIGH + 1e-9):
                raise ValueError(f"lying_scoop.{key} must be 6 angles within "
                                 f"{CTRL_LOW.tolist()}..{CTRL_HIGH.tolist()} rad, got {list(vec)}")
        if len(posture.force_n) != 6 or len(posture.p1_in_hand) != 3 or len(posture.sweep_m) != 3:
            raise ValueError(f"lying_scoop: force_n needs 6 values, p1_in_hand and sweep_m 3: "
                             f"{entry}")
        return posture

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _scoop_library() -> dict:
    return load_grasp_library()["lying_scoop"]


def is_lying_hold(kappa: str, tau: str | None, approach_world: np.ndarray) -> bool:
    """Whether a grasp is a hold of a rod or handle lying on the table (approached from above
    within the library's max_approach_deg)."""
    if kappa != "hold" or tau not in SCOOPED_TOPOLOGIES:
        return False
    a = np.asarray(approach_world, float)
    cos = float(a @ DOWN) / max(float(np.linalg.norm(a)), 1e-12)
    return cos >= np.cos(np.radians(float(_scoop_library()["max_approach_deg"])))


def scoop_posture(part: str | None) -> ScoopPosture:
    """The library's posture for the functional part g_a (its own where calibrated)."""
    lib = _scoop_library()
    return ScoopPosture.from_dict((lib.get("parts") or {}).get(part, lib["default"]))


def palm_facing_pose(point: np.ndarray, approach: np.ndarray, axis: np.ndarray, tilt_deg: float,
                     point_in_hand) -> np.ndarray:
    """world_from_hand_base [4, 4]: the palm facing along ``approach`` (hand -x; the palm faces
    -x of the hand base, stages/hand/model.py), the index-little line (hand y) along ``axis``
    made orthogonal to it, turned by tilt_deg about that line (positive: fingertips toward the
    approach), placed so that ``point`` (world, m) sits at ``point_in_hand`` (hand base, m)."""
    x_hand = -unit(approach)
    y_hand = unit(axis - (axis @ x_hand) * x_hand)
    rot = Rotation.from_rotvec(y_hand * np.radians(tilt_deg)).as_matrix() @ np.column_stack(
        [x_hand, y_hand, np.cross(x_hand, y_hand)])  # fingers point along -z
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = point - rot @ np.asarray(point_in_hand, float)
    return pose


def scoop_p1_in_hand(p1_world: np.ndarray, posture: ScoopPosture) -> np.ndarray:
    """Where p1 sits in the hand base frame [3] (m): the posture's p1_in_hand, its x taken from
    the table depth where the posture has one (the table frame's z = 0 is the table top)."""
    at = np.asarray(posture.p1_in_hand, float).copy()
    if posture.table_depth_m is not None:
        at[0] = posture.table_depth_m + float(np.asarray(p1_world, float)[2])
    return at


def scoop_hand_pose(p1_world: np.ndarray, axis_world: np.ndarray, posture: ScoopPosture
                    ) -> np.ndarray:
    """world_from_hand_base [4, 4]: palm down (hand -x = world down) with the hand's y along
    the part's axis, turned by the posture's tilt about it, p1 at scoop_p1_in_hand."""
    return palm_facing_pose(np.asarray(p1_world, float), DOWN, np.asarray(axis_world, float),
                            posture.tilt_deg, scoop_p1_in_hand(p1_world, posture))


def scoop_tighten_delta(posture: ScoopPosture) -> np.ndarray:
    """Tighten after the close: thumb pitch and the four fingers by the library's delta,
    within the actuator limits (rad)."""
    lib = load_grasp_library()
    targets = np.asarray(posture.targets, float)
    tightened = targets.copy()
    tightened[1:] += float(lib["tighten_delta_rad"])
    return np.minimum(tightened, CTRL_HIGH) - targets
