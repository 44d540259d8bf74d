"""Render the phase strips of docs/ (paper Fig. 6 style) with ground-truth keypoint grasps on
the library objects (stages.hand.fsr_cases.combination_case: the KB's sextuple, ideal p1 and
local frame from the object annotations).

    MUJOCO_GL=egl .venv/bin/python -m stages.hand.doc_strips

docs/phases_drill.png        "Use the drill to make a hole": press_drill (grasptype_1)
docs/phases_spray_bottle.png "Use the spray bottle to water the flowers": press_spray_bottle
                             (grasptype_1; watering means pulling the trigger)
docs/phases_valve.png        "Turn the valve to open it": open_valve (grasptype_12), bolted
docs/phases_bottle.png       "Open the bottle": open_bottle (grasptype_12), the cap unscrewed
"""
from __future__ import annotations

from pathlib import Path

from stages.hand.execute import SimExecParams, STRIP_PHASES, execute_grasp
from stages.hand.fsr_cases import combination_case
from stages.hand.render import strip_png

DOCS = Path(__file__).resolve().parents[2] / "docs"
FRICTION = 0.75
STRIPS = (("phases_drill.png", "Use the drill to make a hole", "press", "drill"),
          ("phases_spray_bottle.png", "Use the spray bottle to water the flowers", "press",
           "spray_bottle"),
          ("phases_valve.png", "Turn the valve to open it", "open", "valve"),
          ("phases_bottle.png", "Open the bottle", "open", "bottle"))


def save_strip(name: str, instruction: str, kappa: str, tool: str) -> dict:
    objects, target, grasp, add = combination_case(kappa, tool)
    # friction 0.75: the middle of the FSR trials' U(0.5, 1.0)
    res = execute_grasp(objects, target, grasp,
                        SimExecParams(render_size=(280, 220), friction=FRICTION), add_object=add)
    v = res.verdict
    verdict = (f"success={v['success']} held={v['checks']['held_2s']} "
               f"pressed={v['checks'].get('pressed')} opened={v['checks'].get('opened')} "
               f"rise={v['rise_m']:.3f} m")
    title = (f'"{instruction}" (library {tool}, {grasp["grasp_type"]}, {kappa}, friction '
             f'{FRICTION})   [{verdict}]')
    png = strip_png([res.rollout.frames[p] for p in STRIP_PHASES], list(STRIP_PHASES),
                    title=title)
    (DOCS / name).write_bytes(png)
    print(f"wrote docs/{name}: {verdict}")
    return v


def main() -> None:
    for args in STRIPS:
        save_strip(*args)


if __name__ == "__main__":
    main()
