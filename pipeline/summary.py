"""What a run shows people (stderr tables) and scripts (the --json object)."""
from __future__ import annotations

from pipeline.runner import Plan, explain
from pipeline.store import Store

# stage -> key of the --json object its record fills
_RESULT_FIELDS = {"klp": "sextuple", "frame": "keypoints", "grasp": "grasp", "sim": "sim"}
_PICK = {
    "sextuple": ("tool", "task", "g_a", "g_r", "g_t", "g_f", "tau", "kappa", "confidence"),
    "keypoints": ("p1", "p2", "p3"),
    "grasp": ("R", "T", "J", "F"),
    "sim": ("success", "checks"),
}


def run_summary(record: dict, store: Store) -> dict:
    out = {"run_id": record["run_id"], "scene": record.get("scene"),
           "stages": record["stages"], "seconds": record.get("seconds")}
    for stage, field in _RESULT_FIELDS.items():
        info = record["stages"].get(stage)
        if info is None:
            continue
        full = store.load(stage, info["key"]).record
        out[field] = {k: full[k] for k in _PICK[field] if k in full}
    return out


def stage_table(record: dict) -> list[str]:
    lines = []
    for name, info in record.get("stages", {}).items():
        if "cached" not in info:
            state = "finished" if info.get("finished") else "not finished"
        else:
            state = "cached" if info["cached"] else f"ran {info['seconds']:.2f} s"
        lines.append(f"  {name:8s} {info['key'][:12]}  {state}")
    return lines


def human_result(result: dict) -> list[str]:
    lines = []
    if "sextuple" in result:
        s = result["sextuple"]
        lines.append("sextuple: " + ", ".join(f"{k}={s.get(k)}" for k in
                                              ("g_a", "g_r", "g_t", "g_f", "tau", "kappa")))
    if "keypoints" in result:
        lines.append("keypoints (m, table frame): " + ", ".join(
            f"{k}=({', '.join(f'{v:.3f}' for v in result['keypoints'][k])})"
            for k in ("p1", "p2", "p3") if k in result["keypoints"]))
    if "sim" in result:
        checks = describe_checks(result["sim"].get("checks", {}))
        lines.append(f"sim: success={result['sim'].get('success')}"
                     + (f" ({checks})" if checks else ""))
    return lines


# the execution's phase order (stages/hand/verdicts.py): the first "no" is where it failed
_CHECK_ORDER = ("lifted", "held_2s", "gravity_6dir", "gravity", "pressed", "opened",
                "functional_travel_fraction")


def describe_checks(checks: dict) -> str:
    """The sim verdict's checks in one line, so a failed run says which test failed:
    booleans as yes/no, a dict of booleans (the six gravity directions) as passed / total,
    fractions in per cent."""
    parts = []
    ordered = [k for k in _CHECK_ORDER if k in checks] + sorted(set(checks) - set(_CHECK_ORDER))
    for name in ordered:
        value, label = checks[name], name.replace("_", " ")
        if name == "gravity_6dir" and isinstance(checks.get("gravity"), dict):
            continue                                   # the per-direction count says it
        if isinstance(value, bool):
            parts.append(f"{label} {'yes' if value else 'no'}")
        elif isinstance(value, dict) and all(isinstance(v, bool) for v in value.values()):
            parts.append(f"{label} {sum(value.values())}/{len(value)} directions")
        elif isinstance(value, float) and name.endswith("_fraction"):
            parts.append(f"{label[:-len(' fraction')]} {100 * value:.0f} %")
        elif isinstance(value, (int, float)):
            parts.append(f"{label} {value:.3g}")
    return ", ".join(parts)


def explain_plan(plan: Plan, store: Store, records: list[dict]) -> dict[str, str]:
    """stage -> 'cached' or the reason it would recompute, against the newest earlier run."""
    previous: dict[str, str] = {}
    for rec in records:
        for name, info in rec.get("dag", {}).items():
            previous[name] = info["key"]
    return {name: explain(task, store, previous.get(name)) for name, task in plan.tasks.items()}
