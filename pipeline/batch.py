"""``blada batch``: many (scene, instruction, overrides) rows as one deduplicated dask graph.

Rows that share scene stages share their tasks (equal keys are one node), so a dataset of
instructions over a few scenes trains each scene's field once. A failing row does not stop
the others: its tasks and their dependants report the error, and the summary lists it.
"""
from __future__ import annotations

import csv
import io
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from pipeline.api import BladaError, ConfigError
from pipeline.config import load_config
from pipeline.registry import Registry
from pipeline.runner import Plan, execute_task, resolve, write_run_record
from pipeline.store import Store


@dataclass
class Row:
    scene: str
    instruction: str | None
    overrides: tuple[str, ...]


def read_rows(path: Path) -> list[Row]:
    """CSV (scene,instruction,overrides with ';' between overrides), YAML or JSON list."""
    text = Path(path).read_text()
    if path.suffix.lower() == ".csv":
        items = list(csv.DictReader(io.StringIO(text)))
    else:
        items = yaml.safe_load(text) or []
    if not isinstance(items, list) or not items:
        raise ConfigError(f"batch: {path}: expected a non-empty list of rows")
    rows = []
    for i, item in enumerate(items):
        if not isinstance(item, dict) or not item.get("scene"):
            raise ConfigError(f"batch: {path}: row {i + 1} has no scene")
        overrides = item.get("overrides") or ()
        if isinstance(overrides, str):
            overrides = [o.strip() for o in overrides.split(";") if o.strip()]
        rows.append(Row(str(item["scene"]), item.get("instruction") or None, tuple(overrides)))
    return rows


def safe_task(store_root: str, task, *upstream: dict) -> dict:
    """execute_task that turns failures into a result, so one bad row spares the others."""
    for up in upstream:
        if up.get("error"):
            return {"stage": task.stage, "key": task.key, "cached": False, "seconds": 0.0,
                    "error": f"upstream {up['stage']} failed"}
    try:
        return execute_task(store_root, task)
    except BaseException as exc:  # noqa: BLE001 - reported per row
        return {"stage": task.stage, "key": task.key, "cached": False, "seconds": 0.0,
                "error": str(exc) if isinstance(exc, BladaError) else f"{type(exc).__name__}: {exc}"}


def _node(task) -> str:
    return f"{task.stage}-{task.key[:16]}"


def run_batch(registry: Registry, rows: list[Row], store: Store, *, configs: Path | None = None,
              scheduler: str | None = None, workers: int | None = None,
              progress: bool = True, targets: list[str] | None = None) -> list[dict]:
    """Run every row (up to ``targets`` and what they need; None: the whole graph) as one
    deduplicated graph; returns one summary dict per row."""
    plans: list[Plan | Exception] = []
    for row in rows:
        try:
            plans.append(resolve(registry, load_config(row.scene, row.overrides, row.instruction,
                                                       root=configs), targets))
        except BladaError as exc:
            plans.append(exc)
    graph: dict = {}
    for plan in plans:
        if isinstance(plan, Plan):
            for task in plan.tasks.values():
                graph[_node(task)] = (safe_task, str(store.root), task,
                                      *[_node(plan.tasks[d]) for d in task.spec.inputs])
    if workers and not scheduler and all(
            store.exists(t.stage, t.key) for plan in plans if isinstance(plan, Plan)
            for t in plan.tasks.values()):
        # every artifact is stored: nothing to spread over workers, and a cluster started
        # only to look them up shut down into a worker-heartbeat traceback
        workers = None
    started = time.perf_counter()
    results = _compute(graph, scheduler=scheduler, workers=workers, progress=progress)
    summary = []
    for row, plan in zip(rows, plans):
        entry = {"scene": row.scene, "instruction": row.instruction,
                 "overrides": ";".join(row.overrides)}
        if not isinstance(plan, Plan):
            entry.update(status="failed", error=str(plan))
            summary.append(entry)
            continue
        task_results = {name: results[_node(t)] for name, t in plan.tasks.items()}
        errors = [r["error"] for r in task_results.values()
                  if r.get("error") and not r["error"].startswith("upstream")]
        entry["status"] = "failed" if errors else "ok"
        if errors:
            entry["error"] = errors[0]
        entry["computed"] = sorted(n for n, r in task_results.items()
                                   if not r["cached"] and not r.get("error"))
        entry.update(_row_outcome(plan, store, task_results))
        record = {"run_id": f"batch-{time.strftime('%Y%m%dT%H%M%S')}-{len(summary)}",
                  "started_ns": time.time_ns(), "scene": row.scene, "status": entry["status"], "targets": list(plan.tasks),
                  "dag": {n: {"key": t.key, "inputs": list(t.spec.inputs)}
                          for n, t in plan.tasks.items()},
                  "stages": {n: {"key": r["key"], "cached": r["cached"], "seconds": r["seconds"]}
                             for n, r in task_results.items() if not r.get("error")},
                  "seconds": round(time.perf_counter() - started, 3)}
        write_run_record(store, record)
        summary.append(entry)
    return summary


def _row_outcome(plan: Plan, store: Store, results: dict) -> dict:
    out = {}
    for stage, fields in (("klp", ("tool", "g_a", "kappa")), ("frame", ("p1",)),
                          ("sim", ("success",))):
        task = plan.tasks.get(stage)
        if task and not results[stage].get("error") and store.exists(stage, task.key):
            rec = store.load(stage, task.key).record
            out.update({f: rec.get(f) for f in fields})
    return out


def _compute(graph: dict, *, scheduler, workers, progress) -> dict:
    names = list(graph)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(names), desc="batch tasks", file=sys.stderr, disable=None)
    try:
        if scheduler or workers:
            from distributed import Client, LocalCluster, as_completed

            def run(client):
                futures = client.get(graph, names, sync=False)
                by_future = dict(zip(futures, names))
                out = {}
                for future in as_completed(futures):
                    out[by_future[future]] = future.result()
                    if bar is not None:
                        bar.update(1)
                return out

            if scheduler:
                with Client(scheduler, timeout="30s") as client:
                    return run(client)
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              host="127.0.0.1", dashboard_address=None) as cluster, \
                    Client(cluster) as client:
                return run(client)
        import dask
        from dask.callbacks import Callback

        class Tick(Callback):
            def _posttask(self, key, result, dsk, state, worker_id):
                if bar is not None:
                    bar.update(1)

        with Tick():
            values = dask.get(graph, names)
        return dict(zip(names, values))
    finally:
        if bar is not None:
            bar.close()


def write_summary(summary: list[dict], out_dir: Path) -> tuple[Path, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, csv_path = out_dir / "summary.json", out_dir / "summary.csv"
    json_path.write_text(json.dumps(summary, indent=1, default=str) + "\n")
    columns = ["scene", "instruction", "overrides", "status", "tool", "g_a", "kappa", "p1",
               "success", "computed", "error"]
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for entry in summary:
            writer.writerow({k: (json.dumps(v) if isinstance(v, (list, dict)) else v)
                             for k, v in entry.items()})
    return json_path, csv_path
