"""blada batch: rows share tasks, a bad row is reported and spares the others."""
import json
import subprocess
import sys

from tests.engine.test_engine import toy  # noqa: F401  (fixture)


def test_batch_continues_past_a_bad_row(toy, tmp_path):
    rows = tmp_path / "rows.csv"
    rows.write_text("scene,instruction,overrides\n"
                    "toy,,scaled.factor=3.0\n"
                    "toy,,source.fail=true\n"
                    "toy,,scaled.factor=3.0;total.mode=mean\n")
    cmd = [sys.executable, "-m", "pipeline.cli", "batch", str(rows), "--json",
           "--graph", "toypkg.graph:REGISTRY", "--out", str(tmp_path / "out")]
    proc = subprocess.run(cmd, env=toy.env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout)
    status = [row["status"] for row in result["rows"]]
    assert status == ["ok", "failed", "ok"]
    assert "source: asked to fail" in result["rows"][1]["error"]
    assert "failed: toy" in proc.stderr and "asked to fail" in proc.stderr
    # rows 1 and 3 share source and scaled: one task each, computed once between them
    assert result["rows"][0]["computed"] == ["scaled", "side", "source", "total"]
    artifacts = toy.store / "artifacts"
    assert len(list((artifacts / "scaled").iterdir())) == 1
    assert len(list((artifacts / "total").iterdir())) == 2
    assert (tmp_path / "out" / "summary.csv").read_text().count("\n") == 4


def _last_json_line(toy, code: str):
    """Run python code in the toy project's environment; the JSON of its last stdout line."""
    proc = subprocess.run([sys.executable, "-c", code], env=toy.env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_batch_targets_stop_each_row_at_the_named_stage(toy):
    # what `blada eval all --workers N` does first: every row's fields only, shared tasks once
    code = ("import json; from pipeline.batch import Row, run_batch; "
            "from pipeline.store import Store, default_root; from toypkg.graph import REGISTRY; "
            "rows = [Row('toy', None, ('scaled.factor=3.0',)), Row('toy', None, ())]; "
            "out = run_batch(REGISTRY, rows, Store(default_root()), progress=False, "
            "targets=['scaled']); print(json.dumps([r['computed'] for r in out]))")
    computed = _last_json_line(toy, code)
    assert computed == [["scaled", "source"], ["scaled", "source"]]
    artifacts = toy.store / "artifacts"
    assert len(list((artifacts / "source").iterdir())) == 1     # one shared task
    assert len(list((artifacts / "scaled").iterdir())) == 2
    assert not (artifacts / "total").exists() and not (artifacts / "side").exists()


def test_batch_with_every_artifact_stored_starts_no_cluster(toy):
    # a re-run of `blada eval all --workers N` finds every field: it looks them up in
    # process (a LocalCluster here would raise)
    code = ("import json, distributed; from pipeline.batch import Row, run_batch; "
            "from pipeline.store import Store, default_root; from toypkg.graph import REGISTRY; "
            "rows = [Row('toy', None, ())]; store = Store(default_root()); "
            "first = run_batch(REGISTRY, rows, store, progress=False, targets=['scaled']); "
            "distributed.LocalCluster = None; "
            "again = run_batch(REGISTRY, rows, store, progress=False, targets=['scaled'], "
            "workers=2); print(json.dumps([first[0]['computed'], again[0]['computed'], "
            "again[0]['status']]))")
    first, again, status = _last_json_line(toy, code)
    assert first == ["scaled", "source"] and again == [] and status == "ok"
