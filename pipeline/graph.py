"""The DAG of blada, read top to bottom like the diagram in DESIGN.md.

    capture -> sfm -> masks -> splat -> query -> frame -> grasp -> sim
                        `-------------------^  (the masks backend's text encoder)
    klp ----------------------------------^--------^--------^

The scene stages (capture, sfm, masks, splat) never read the instruction, so every
instruction on a scene reuses one trained field.
"""
from pathlib import Path

from pipeline.registry import Registry
from stages.capture import capture
from stages.klp import klp
from stages.sfm import sfm
from stages.masks import masks
from stages.splat import splat
from stages.query import query
from stages.frame import frame
from stages.grasp import grasp
from stages.sim import sim
from stages import evaluate as EVALUATION  # evaluate / report close the loop

DATA = Path(__file__).resolve().parent.parent / "data"

REGISTRY = Registry.of(
    [capture, klp, sfm, masks, splat, query, frame, grasp, sim],
    # data files whose content is part of a stage's identity
    data={
        "capture": [DATA / "objects"],
        "klp": [DATA / "knowledge"],
        "masks": [DATA / "perception"],
        "frame": [DATA / "grasps"],
        "grasp": [DATA / "grasps"],
        "sim": [DATA / "hand", DATA / "grasps", DATA / "objects"],
    },
)
