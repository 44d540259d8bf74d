"""Domain commands of the CLI: parse, eval, report, batch (thin: argument parsing only)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from pipeline.api import BladaError


def register(main: click.Group) -> None:
    """Attach the domain commands to the ``blada`` group."""
    from pipeline.cli import configs_option, emit_json, graph_option, guarded, say, store_option

    @main.command()
    @click.argument("instruction")
    @click.option("--backend", type=click.Choice(["kb", "llm"]), default="kb", show_default=True)
    @click.option("--no-kb", is_flag=True, help="llm backend without the knowledge base.")
    @click.option("--json", "as_json", is_flag=True)
    @guarded
    def parse(instruction, backend, no_kb, as_json):
        """Parse an instruction into the sextuple (g_a, g_r, g_t, g_f, tau, kappa)."""
        from stages.language import parse_instruction

        result = parse_instruction(instruction, backend=backend, use_kb=not no_kb)
        if as_json:
            emit_json(result)
        else:
            say(f"tool={result['tool']} task={result['task']}")
            for field in ("g_a", "g_r", "g_t", "g_f", "tau", "kappa", "confidence"):
                say(f"  {field:10s} {result[field]}")

    @main.group(name="eval")
    def eval_group():
        """Benchmarks of the paper's tables on the project's scenes."""

    @eval_group.command()
    @click.argument("csv_path", type=click.Path(exists=True, dir_okay=False), required=False)
    @click.option("--backend", type=click.Choice(["kb", "llm"]), default="kb", show_default=True)
    @click.option("--no-kb", is_flag=True)
    @click.option("--json", "as_json", is_flag=True)
    @guarded
    def lra(csv_path, backend, no_kb, as_json):
        """Language reasoning accuracy per sextuple field on an instruction set (CSV)."""
        from stages.language import evaluate_lra

        path = Path(csv_path) if csv_path else Path("data/eval/instructions.csv")
        result = evaluate_lra(path, backend=backend, use_kb=not no_kb)
        if as_json:
            emit_json(result)
        else:
            for key, value in result.items():
                if isinstance(value, (int, float)):
                    say(f"  {key:12s} {value:.3f}")

    for name in ("parts", "lsr", "fsr"):
        eval_group.add_command(_metric_command(name, "pipeline.evaluation", f"{name}_cli"))

    @eval_group.command(name="all")
    @click.option("--scenes", default=None, help="Comma-separated scenes (default: all).")
    @click.option("--quick", is_flag=True, help="Reduced benchmark (CI).")
    @click.option("--out", "out_path", default=None, help="Markdown file (default docs/RESULTS.md).")
    @click.option("--workers", type=click.IntRange(min=1), default=None,
                  help="Train the fields first on a local dask cluster of N workers.")
    @store_option
    @guarded
    def eval_all(scenes, quick, out_path, workers, store_path):
        """Every metric on the benchmark scenes; writes docs/RESULTS.md and prints its path."""
        from pipeline.evaluation import evaluate_all

        path = evaluate_all(store_path, scenes.split(",") if scenes else None, quick,
                            Path(out_path) if out_path else None, workers)
        click.echo(str(path))

    @main.command()
    @click.option("--scene", required=True)
    @click.option("--instruction", default=None)
    @click.option("--set", "overrides", multiple=True, metavar="STAGE.KEY=VALUE")
    @click.option("--out", "out_path", default=None, help="HTML file to write.")
    @store_option
    @graph_option
    @configs_option
    @guarded
    def report(scene, instruction, overrides, out_path, store_path, graph, configs_path):
        """Write a self-contained HTML report of the scene's run and print its path."""
        from pipeline.cli import _registry, _store
        from pipeline.config import load_config
        from pipeline.report import write_report
        from pipeline.runner import execute, resolve, run_records

        config = load_config(scene, overrides, instruction,
                             root=Path(configs_path) if configs_path else None)
        plan = resolve(_registry(graph), config)
        store = _store(store_path)
        out = Path(out_path) if out_path else None
        try:
            record = execute(plan, store)  # reuses everything a previous run computed
        except BladaError:
            # a failed run is reported too (what finished, and why the rest did not)
            record = run_records(store, config["scene"]["name"])[-1]
            click.echo(str(write_report(plan, record, store, out)))
            raise
        click.echo(str(write_report(plan, record, store, out)))

    @main.command()
    @click.argument("file", type=click.Path(exists=True, dir_okay=False))
    @click.option("--workers", type=int, default=None, help="Local dask cluster of N workers.")
    @click.option("--scheduler", default=None, help="Address of a dask.distributed scheduler.")
    @click.option("--out", "out_dir", default=None, help="Folder for summary.csv/json.")
    @click.option("--json", "as_json", is_flag=True)
    @store_option
    @graph_option
    @configs_option
    @guarded
    def batch(file, workers, scheduler, out_dir, as_json, store_path, graph, configs_path):
        """Run many (scene, instruction, overrides) rows; continue past failing rows."""
        from pipeline.batch import read_rows, run_batch, write_summary
        from pipeline.cli import _registry, _store

        store = _store(store_path)
        started = time.perf_counter()
        summary = run_batch(_registry(graph), read_rows(Path(file)), store,
                            configs=Path(configs_path) if configs_path else None,
                            scheduler=scheduler, workers=workers)
        out = Path(out_dir) if out_dir else store.root / "batches" / time.strftime("%Y%m%dT%H%M%S")
        json_path, csv_path = write_summary(summary, out)
        failed = [s for s in summary if s["status"] != "ok"]
        say(f"batch: {len(summary) - len(failed)}/{len(summary)} rows ok in "
            f"{time.perf_counter() - started:.1f} s; summary {csv_path}")
        for entry in failed:
            say(f"  failed: {entry['scene']} {entry.get('instruction')!r}: {entry.get('error')}")
        if as_json:
            emit_json({"rows": summary, "csv": str(csv_path), "json": str(json_path)})
        sys.exit(1 if failed and len(failed) == len(summary) else 0)


def _metric_command(name: str, module: str, func: str) -> click.Command:
    """`blada eval NAME`: forwards its arguments to the metric's own CLI function."""
    from pipeline.cli import emit_json, guarded, say

    @click.command(name=name, context_settings={"ignore_unknown_options": True})
    @click.option("--json", "as_json", is_flag=True)
    @click.option("--scenes", default=None, help="Comma-separated scenes (default: all).")
    @click.option("--quick", is_flag=True, help="Reduced benchmark (CI).")
    @click.option("--store", "store_path", default=None, envvar="BLADA_HOME")
    @click.option("--set", "overrides", multiple=True, metavar="STAGE.KEY=VALUE",
                  help="Config override for every run (lsr, fsr), e.g. query.text_prompts=canonical.")
    @guarded
    def command(as_json, scenes, quick, store_path, overrides):
        import importlib

        fn = getattr(importlib.import_module(module), func)
        result = fn(scenes=scenes.split(",") if scenes else None, quick=quick,
                    store_path=store_path, overrides=tuple(overrides))
        if as_json:
            emit_json(result)
        else:
            for line in result.get("lines", []):
                say(line)

    command.__doc__ = f"{name.upper()} metric on the benchmark scenes."
    return command
