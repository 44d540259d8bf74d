"""`make eval` / `blada eval ...`: run the benchmark tasks through the cached pipeline and
write docs/RESULTS.md. Every table names the command and the artifact keys it came from;
re-running after a parameter change recomputes only the tasks whose keys changed.
"""
from __future__ import annotations

import datetime as dt
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.api import BladaError
from pipeline.config import build_params, list_scenes, load_config
from pipeline.runner import execute, resolve
from pipeline.store import Store, default_root

REPO = Path(__file__).resolve().parent.parent
# CI-sized settings of `--quick`: the same stages and code paths on smaller problems
QUICK = ("capture.views=16", "splat.iterations=300", "splat.max_gaussians=12000")


@dataclass
class TaskRun:
    scene: str
    instruction: str
    task: dict
    variant: str
    stages: dict
    records: dict
    error: str | None = None
    config: dict = field(default_factory=dict)
    """The run's parameters by section (its record's "config"), {} for a failed run."""


def source_revision(repo: Path = REPO) -> str:
    """The checkout's commit (short hash), marked "+ uncommitted changes" when tracked files
    differ from it; "" outside a git checkout. Results name the code they came from."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True,
                              timeout=30, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "--short=7", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return ""
    return commit + (" + uncommitted changes" if dirty else "")


def _registry():
    from pipeline.graph import REGISTRY

    return REGISTRY


def _evaluation():
    from pipeline.graph import EVALUATION

    return EVALUATION


def benchmark_tasks(scenes: list[str] | None) -> list[tuple[str, dict]]:
    import yaml

    out = []
    for scene in scenes or list_scenes():
        data = yaml.safe_load((REPO / "configs" / "scenes" / f"{scene}.yaml").read_text())
        out.extend((scene, task) for task in data.get("tasks", []))
    return out


def run_task(store: Store, scene: str, task: dict, overrides: tuple[str, ...], until: str,
             variant: str = "ours") -> TaskRun:
    """Run one benchmark task through the pipeline up to `until`; failures become a row."""
    instruction = task.get("instruction") or None
    try:
        config = load_config(scene, overrides, instruction)
        plan = resolve(_registry(), config, [until])
        record = execute(plan, store)
    except BladaError as exc:
        return TaskRun(scene, instruction or "", task, variant, {}, {}, str(exc))
    records = {name: store.load(name, info["key"]).record for name, info in record["stages"].items()
               if name in ("capture", "klp", "sfm", "splat", "query", "frame", "grasp", "sim")}
    return TaskRun(scene, instruction or "", task, variant, record["stages"], records,
                   config=record.get("config", {}))


def prefetch_fields(store: Store, scenes, quick: bool, workers: int) -> list[dict]:
    """Train every field the evaluation reads (each benchmark scene with each Table II
    variant's settings, up to the splat stage) as one deduplicated graph on a local dask
    cluster of ``workers`` processes; the evaluation then finds them in the store. A failed
    field is left to the evaluation, whose row for it reports the error."""
    from pipeline.batch import Row, run_batch

    base = QUICK if quick else ()
    extras = sorted({tuple(extra) for extra in _evaluation().lsr_variants().values()})
    rows = [Row(scene, None, base + extra) for scene in (scenes or list_scenes())
            for extra in extras]
    _say(f"eval: the fields of {len(rows)} scene x variant rows on {workers} workers "
         "(variants that share a field train it once)")
    return run_batch(_registry(), rows, store, workers=workers, targets=["splat"])


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------- metrics
def eval_lsr(store: Store, scenes, quick: bool, overrides: tuple[str, ...] = ()) -> dict:
    """LSR of every Table II variant; overrides (`--set STAGE.KEY=VALUE`) apply to all of them,
    before each variant's own."""
    ev = _evaluation()
    base = (QUICK if quick else ()) + tuple(overrides)
    out = {}
    for variant, extra in ev.lsr_variants().items():
        runs, rows = [], []
        for scene, task in benchmark_tasks(scenes):
            _say(f"eval lsr [{variant}] {scene}: {task.get('instruction')}")
            tr = run_task(store, scene, task, base + tuple(extra), "frame", variant)
            if tr.error:
                rows.append({"scene": scene, "tool": task["tool"], "kappa": task["kappa"],
                             "success": False, "error": tr.error})
                continue
            runs.append((tr.records["capture"], tr.records["klp"], tr.records["frame"]))
            rows.append({"scene": scene, "frame_key": tr.stages["frame"]["key"][:12]})
        table = ev.lsr(runs) if runs else {"trials": []}
        failed = [r for r in rows if r.get("error")]
        total = len(rows)
        table["n_tasks"] = total
        table["failed_runs"] = failed
        if total:
            ok = sum(1 for t in table.get("trials", []) if t.get("success"))
            table["mean_over_all_tasks"] = ok / total
            # a run that stopped before the frame (tool or part not found) is a failure of its
            # intent too, not a task left out of it
            kappas = [t.get("kappa") for t in table.get("trials", [])] + [r["kappa"] for r in failed]
            wins = [bool(t.get("success")) for t in table.get("trials", [])] + [False] * len(failed)
            table["per_intent"] = {k: sum(w for kk, w in zip(kappas, wins) if kk == k)
                                   / kappas.count(k) for k in sorted(set(kappas))}
        table["keys"] = [r.get("frame_key") for r in rows if r.get("frame_key")]
        done = [r for r in rows if r.get("frame_key")]
        if len(done) == len(table.get("trials", [])):   # one trial per run, in run order
            for trial, r in zip(table["trials"], done):
                trial.update(scene=r["scene"], frame_key=r["frame_key"])
        out[variant] = table
    return out


def frame_fit(frame_section: dict | None):
    """The FrameFitParams of a run's frame section (its record's config), None without one."""
    from stages.frame import FrameParams

    return build_params(FrameParams, frame_section, "frame").fit() if frame_section else None


def eval_fsr(store: Store, scenes, quick: bool, trials: int | None = None,
             overrides: tuple[str, ...] = ()) -> dict:
    ev = _evaluation()
    trials = trials or (3 if quick else 10)
    base = (QUICK if quick else ()) + tuple(overrides)
    rows = []
    for scene, task in benchmark_tasks(scenes):
        _say(f"eval fsr {scene}: {task.get('instruction')}")
        tr = run_task(store, scene, task, base, "sim")
        row = {"scene": scene, "tool": task["tool"], "kappa": task["kappa"],
               "instruction": tr.instruction}
        if tr.error:
            row.update(fsr=0.0, trials=trials, error=tr.error)   # a failed run fails its trials
        else:
            result = ev.fsr_of_grasp(tr.records["capture"], tr.records["klp"]["tool"],
                                     tr.records["grasp"], trials)
            row.update(fsr=result["fsr"], hold_rate=result.get("hold_rate"), trials=trials,
                       hold_tilt_deg=result.get("hold_tilt_deg_median"),
                       single_run_success=tr.records["sim"].get("success"),
                       grasp_key=tr.stages["grasp"]["key"][:12])
            if tr.records["capture"].get("synthetic", True):    # annotations: an upper bound
                try:
                    bound = ev.fsr_of_ideal(tr.records["capture"], tr.records["klp"], trials,
                                            fit=frame_fit(tr.config.get("frame")))
                    row.update(fsr_gt_keypoints=bound["fsr"],
                               hold_rate_gt_keypoints=bound.get("hold_rate"))
                except (KeyError, StopIteration) as exc:      # no annotation for this task
                    row.update(fsr_gt_keypoints=None, gt_error=f"no ground truth: {exc}")
        rows.append(row)
    return {"rows": rows, "trials": trials, "per_intent": ev.fsr_per_intent(rows),
            "per_intent_gt_keypoints": ev.fsr_per_intent(rows, "fsr_gt_keypoints")}


def _fsr_intent_table(fsr: dict) -> str:
    """Markdown: per-intent FSR (pooled trials, Wilson 95 % interval) against issue 9's
    targets, for the pipeline's grasps and the ground-truth-keypoint bound."""
    def rate(r):
        return f"{r['rate']:.3f} ({r['successes']} / {r['trials']})" if r.get("trials") else None

    def interval(r):
        return f"{r['ci95_low']:.2f}-{r['ci95_high']:.2f}" if r.get("trials") else None

    bound = {r["kappa"]: r for r in fsr.get("per_intent_gt_keypoints", [])}
    rows = [{"kappa": r["kappa"], "tasks": r["tasks"], "rate": rate(r), "ci": interval(r),
             "target": None if r["target"] is None else str(r["target"]), "met": r["met"],
             "gt": rate(bound.get(r["kappa"], {})), "gt_ci": interval(bound.get(r["kappa"], {}))}
            for r in fsr.get("per_intent", [])]
    return _evaluation().markdown_table(rows, [
        ("kappa", "intent"), ("tasks", "tasks"), ("rate", "FSR (successes / trials)"),
        ("ci", "95 % interval"), ("target", "target"), ("met", "met"),
        ("gt", "ground-truth keypoints"), ("gt_ci", "its 95 % interval")])


def eval_scene_stages(store: Store, scenes, quick: bool) -> list[dict]:
    """SfM pose errors, splat held-out PSNR and the field-vs-teacher part relevance per
    scene (scene stages only); the relevance result is under the row's "field_relevance"."""
    ev = _evaluation()
    base = QUICK if quick else ()
    rows = []
    for scene in scenes or list_scenes():
        _say(f"eval scene stages {scene}")
        try:
            plan = resolve(_registry(), load_config(scene, base), ["splat"])
            record = execute(plan, store)
        except BladaError as exc:
            rows.append({"scene": scene, "error": str(exc)})
            continue
        keys = {n: i["key"] for n, i in record["stages"].items()}
        capture, sfm, masks, splat = (store.load(n, keys[n])
                                      for n in ("capture", "sfm", "masks", "splat"))
        row = {"scene": scene, "sfm_key": keys["sfm"][:12], "masks_key": keys["masks"][:12],
               "splat_key": keys["splat"][:12]}
        row.update(ev.sfm_errors(capture.arrays["cam_from_world"], sfm.arrays["cam_from_world"],
                                 sfm.arrays["registered"]))
        row["sfm_seconds"] = store.meta("sfm", keys["sfm"]).get("seconds")
        row["splat_seconds"] = store.meta("splat", keys["splat"]).get("seconds")
        for k in ("psnr_heldout", "ssim_heldout", "n_gaussians"):
            row[k] = splat.record.get(k)
        if capture.record.get("synthetic", True) and "part_id" in capture.arrays:
            row["field_relevance"] = ev.field_relevance(capture, sfm, masks, splat)
            row["object_votes"] = _object_votes(store, scene, base, capture, masks, splat)
        rows.append(row)
    return rows


def _object_votes(store: Store, scene: str, base: tuple[str, ...], capture, masks, splat) -> list:
    """Per-Gaussian object retrieval (stages.metrics.object_votes) of the scene's HSE field
    and of the without-HSE ablation's field (trained here if the LSR has not yet)."""
    ev = _evaluation()
    extra = tuple(ev.lsr_variants().get("without_hse", ()))
    try:
        record = execute(resolve(_registry(), load_config(scene, base + extra), ["splat"]), store)
    except BladaError as exc:
        _say(f"object votes {scene}: no baseline field ({exc})")
        return []
    baseline = store.load("splat", record["stages"]["splat"]["key"])
    return ev.object_votes(scene, capture, masks, splat, baseline)


LLM_EVERY = 4
"""The local LLM takes ~5-12 s per instruction on 2 cores: make eval scores it on every 4th
row of the test set (a fixed subset; the kb backend is scored on every row)."""


def eval_lra(quick: bool) -> dict:
    ev = _evaluation()
    path = REPO / "data" / "eval" / "instructions.csv"
    out = {"kb": ev.lra(path, backend="kb", use_kb=True)}
    if not quick:
        for name, use_kb in (("llm_kb", True), ("llm_no_kb", False)):
            try:
                out[name] = ev.lra(path, backend="llm", use_kb=use_kb, every=LLM_EVERY)
            except BladaError as exc:
                out[name] = {"error": str(exc)}
    return out


# ------------------------------------------------------------------------------- CLI glue
def _store(store_path) -> Store:
    return Store(Path(store_path) if store_path else default_root())


def lsr_cli(scenes=None, quick=False, store_path=None, overrides=()) -> dict:
    result = eval_lsr(_store(store_path), scenes, quick, tuple(overrides))
    result["lines"] = [f"{v:22s} mean LSR {t.get('mean_over_all_tasks', 0):.3f}  "
                       f"({t.get('n_tasks', 0)} tasks)"
                       + "".join(f"  {k} {r:.2f}" for k, r in sorted(
                           (t.get("per_intent") or {}).items()))
                       for v, t in result.items() if isinstance(t, dict)]
    return result


def fsr_cli(scenes=None, quick=False, store_path=None, overrides=()) -> dict:
    result = eval_fsr(_store(store_path), scenes, quick, overrides=tuple(overrides))
    result["lines"] = [f"{r['scene']:12s} {r['tool']:12s} {r['kappa']:6s} FSR {r['fsr']:.2f}"
                       + (f"  (ground-truth keypoints {r['fsr_gt_keypoints']:.2f})"
                          if r.get("fsr_gt_keypoints") is not None else "")
                       + (f"  ({r['error']})" if r.get("error") else "") for r in result["rows"]]
    result["lines"] += [f"{r['kappa']:6s} FSR {r['rate']:.3f} ({r['successes']}/{r['trials']}, "
                        f"95% {r['ci95_low']:.2f}-{r['ci95_high']:.2f})"
                        + (f"  target {r['target']}: {'met' if r['met'] else 'not met'}"
                           if r["target"] is not None else "")
                        for r in result["per_intent"]]
    return result


def parts_cli(scenes=None, quick=False, store_path=None, overrides=()) -> dict:
    if overrides:
        import click

        raise click.UsageError("eval parts: --set does not apply (the 2D Table I metrics run "
                               "no pipeline stage); use python -m stages.metrics.parts")
    result = _evaluation().parts(quick)
    result["lines"] = [
        f"{split:18s} {item:20s} P_En ours {d['ours']['P_En']:.3f} base {d['baseline']['P_En']:.3f}"
        f"  MAE ours {d['ours']['MAE']:.3f} base {d['baseline']['MAE']:.3f}"
        for split, data in result["sets"].items() for item, d in data["items"].items()]
    return result


# ------------------------------------------------------------------------------- RESULTS.md
def evaluate_all(store_path=None, scenes=None, quick=False, out: Path | None = None,
                 workers: int | None = None) -> Path:
    """Every metric on the benchmark scenes into docs/RESULTS.md (or ``out``); workers: train
    the fields first on a local dask cluster of that many processes (None: one at a time, as
    the evaluation reaches them)."""
    ev = _evaluation()
    store = _store(store_path)
    started = time.perf_counter()
    if workers:
        prefetch_fields(store, scenes, quick, workers)
    flag = " --quick" if quick else ""
    revision = source_revision()
    sections = [f"# Results\n\nGenerated by `make eval` (`blada eval all{flag}`)"
                + (f" at {revision}" if revision else "")
                + f" on {dt.date.today().isoformat()}; artifact keys are the first 12 hex "
                f"digits of each artifact's content key in the store. Per-component reports with "
                f"their own commands: [KLP](results/klp.md), [parts](results/parts.md), "
                f"[splat](results/splat.md), [LSR](results/lsr.md), [sim](results/sim.md), "
                f"[capture](results/capture.md); benchmarks in [BENCHMARKS.md](BENCHMARKS.md); "
                f"LSR definition in [LSR.md](LSR.md).\n"]

    lra = eval_lra(quick)
    fields = ("g_a", "g_t", "g_f", "g_r", "tau", "kappa", "mean")
    rows = [{"variant": name, "n": r.get("n"), **r.get("fields", {}), "mean": r.get("mean"),
             "error": r.get("error")} for name, r in lra.items()]
    sections.append("## Language reasoning accuracy (LRA)\n\nCommand: `blada eval lra "
                    "data/eval/instructions.csv [--backend llm [--no-kb]]`; the llm rows on "
                    f"every {LLM_EVERY}th row (n)\n\n"
                    + ev.markdown_table(rows, [("variant", "variant"), ("n", "n")]
                                        + [(f, f) for f in fields]
                                        + [("error", "note")]))

    _say("eval parts (2D part localisation, ours vs baseline, alpha x gamma sweep)")
    path = Path(out) if out else REPO / "docs" / "RESULTS.md"
    parts = ev.parts(quick, figure_dir=path.parent)
    sections.append("## 2D part localisation (Table I): HSE vs the GraspSplats baseline\n\n"
                    + ev.parts_markdown(parts, f"blada eval parts{flag}")
                    + "\n![alpha x gamma sweep](relevance_sweep_flashlight.png)\n\n"
                    "![relevance maps, ours vs baseline](relevance_drill.png)\n")

    scene_rows = eval_scene_stages(store, scenes, quick)
    sections.append("## Scene stages: SfM pose errors and splat quality\n\nCommand: "
                    f"`blada eval all{flag}` (SfM errors after Sim(3) alignment to the renderer's "
                    "cameras)\n\n" + ev.markdown_table(scene_rows, [
                        ("scene", "scene"), ("registered", "reg."), ("total", "views"),
                        ("rotation_err_deg_median", "rot. err (deg)"),
                        ("centre_err_mm_median", "centre err (mm)"),
                        ("scale_err_pct", "scale err (%)"), ("sfm_seconds", "sfm s"),
                        ("psnr_heldout", "held-out PSNR (dB)"), ("ssim_heldout", "SSIM"),
                        ("n_gaussians", "Gaussians"), ("splat_seconds", "splat s"),
                        ("sfm_key", "sfm key"), ("splat_key", "splat key"), ("error", "error")]))
    field_sections = [f"### {r['scene']} (masks {r['masks_key']}, splat {r['splat_key']})\n\n"
                      + ev.field_relevance_markdown(r["field_relevance"])
                      for r in scene_rows if r.get("field_relevance")]
    if field_sections:
        sections.append("## Part relevance of the rendered field vs the 2D teacher\n\n"
                        "Command: `python -m stages.metrics.field_relevance --store STORE --scene "
                        "S` (the same per scene inside `blada eval all`): the field's part "
                        "features rendered at the splat's held-out views and scored with the "
                        "teacher's heat function against the ground-truth part; target: within "
                        "10 % of the teacher (issue 7).\n\n" + "\n".join(field_sections))

    votes = [v for r in scene_rows for v in r.get("object_votes") or []]
    if votes:
        sections.append("## Object retrieval of the fields, Gaussian by Gaussian\n\n"
                        "Command: `python -m stages.metrics.object_votes --store STORE --scene "
                        "S [--features baseline]` (the same per scene inside `blada eval all`): "
                        "the share of the Gaussians on each tool's surface (within 5 mm of its "
                        "mesh) whose own decoded object feature is nearest that tool's name "
                        "among the knowledge base's 19 tool names, as the query reads it; the "
                        "2D teacher's share on the tool's cells for reference.\n\n"
                        + ev.object_votes_markdown(votes))

    lsr = eval_lsr(store, scenes, quick)
    rows = []
    for variant, table in lsr.items():
        row = {"variant": variant, "mean": table.get("mean_over_all_tasks"),
               "n": table.get("n_tasks"), **(table.get("per_intent") or {})}
        rows.append(row)
    sections.append("## Localisation success rate (LSR), ours and ablations\n\nCommand: "
                    f"`blada eval lsr{flag}`; definition in docs/LSR.md\n\n" + ev.markdown_table(
                        rows, [("variant", "variant"), ("press", "press"), ("click", "click"),
                               ("open", "open"), ("hold", "hold"), ("mean", "mean"),
                               ("n", "tasks")]))
    trial_rows = [dict(t, variant="ours") for t in lsr["ours"].get("trials", [])]
    sections.append(ev.markdown_table(trial_rows, [
        ("scene", "scene"), ("tool", "tool"), ("g_a", "g_a"), ("kappa", "kappa"), ("tau", "tau"),
        ("success", "success"), ("p1_distance_m", "p1 dist (m)"),
        ("z_error_deg", "z err (deg)"), ("y_error_deg", "y err (deg)"),
        ("frame_key", "frame key")]))

    fsr = eval_fsr(store, scenes, quick)
    sections.append("## Functional success rate (FSR) of the pipeline's own grasps\n\nCommand: "
                    f"`blada eval fsr{flag}` ({fsr['trials']} randomised trials per task: object "
                    "pose jitter, friction 0.5-1.0). Upper bound: the same trials with the grasp "
                    "built from the ground-truth keypoint and local frame of the part in the "
                    "same scene and the same sextuple (`stages.hand.fsr_cases.ideal_keypoint`). "
                    "Tilt: how far the object's initially vertical direction leans while held, "
                    "the median over the held trials (reported, not judged)."
                    "\n\n" + _fsr_intent_table(fsr) + "\n\n" + ev.markdown_table(fsr["rows"], [
                        ("scene", "scene"), ("tool", "tool"), ("kappa", "kappa"),
                        ("fsr", "FSR"), ("hold_rate", "hold rate"),
                        ("hold_tilt_deg", "tilt while held (deg, median)"),
                        ("fsr_gt_keypoints", "FSR, ground-truth keypoints"),
                        ("hold_rate_gt_keypoints", "hold rate, ground-truth keypoints"),
                        ("single_run_success", "sim stage verdict"), ("grasp_key", "grasp key"),
                        ("error", "error")]))
    seconds = time.perf_counter() - started
    sections.append(f"\nTotal evaluation time: {seconds:.0f} s (this command's wall clock: "
                    f"stages whose artifacts the store already held were not rerun; the "
                    f"tables' seconds are each stage's own).\n")
    path.write_text("\n\n".join(sections) + "\n")
    return path
