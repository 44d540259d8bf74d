"""`blada eval lsr|fsr --set`: the overrides reach every run; `eval parts` refuses them."""
from click.testing import CliRunner

import pipeline.evaluation as evaluation
from pipeline.cli import main


class _Run:
    error = "stopped here"   # no artifacts: the table only counts the failed runs
    records: dict = {}
    stages: dict = {}


def test_lsr_overrides_are_passed_before_each_variants_own(monkeypatch):
    seen = []
    monkeypatch.setattr(evaluation, "benchmark_tasks",
                        lambda scenes: [("drill", {"tool": "drill", "kappa": "press"})])
    monkeypatch.setattr(evaluation, "run_task",
                        lambda store, scene, task, overrides, until, *a: seen.append(overrides) or _Run())
    out = evaluation.eval_lsr(None, None, False, ("query.text_prompts=canonical",))
    assert set(out) == set(evaluation._evaluation().lsr_variants())
    assert all(o[0] == "query.text_prompts=canonical" for o in seen)
    assert ("query.text_prompts=canonical", "masks.features=baseline") in seen
    # a run that stopped early is a failure of its intent, not a task left out of it
    assert out["ours"]["per_intent"] == {"press": 0.0}
    assert out["ours"]["mean_over_all_tasks"] == 0.0


def test_eval_parts_refuses_set_with_a_usage_error():
    res = CliRunner().invoke(main, ["eval", "parts", "--set", "query.threshold=0.5"])
    assert res.exit_code == 2
    assert "--set does not apply" in res.output


def _git(repo, *args):
    import subprocess
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)


def test_source_revision_names_the_commit_and_marks_uncommitted_changes(tmp_path, monkeypatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))  # no enclosing repo
    assert evaluation.source_revision(tmp_path) == ""        # not a git checkout
    _git(tmp_path, "init", "-q")
    (tmp_path / "a.txt").write_text("1\n")
    _git(tmp_path, "add", "a.txt")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    clean = evaluation.source_revision(tmp_path)
    assert len(clean) == 7 and all(c in "0123456789abcdef" for c in clean)
    (tmp_path / "b.txt").write_text("untracked files do not count\n")
    assert evaluation.source_revision(tmp_path) == clean
    (tmp_path / "a.txt").write_text("2\n")
    assert evaluation.source_revision(tmp_path) == clean + " + uncommitted changes"


def test_prefetch_trains_each_scenes_fields_for_every_variant_up_to_splat(monkeypatch):
    import pipeline.batch as batch
    seen = {}
    monkeypatch.setattr(batch, "run_batch", lambda registry, rows, store, **kw:
                        seen.update(rows=rows, **kw) or [])
    evaluation.prefetch_fields(None, ["drill", "valve"], False, 2)
    assert seen["workers"] == 2 and seen["targets"] == ["splat"]
    variants = {tuple(v) for v in evaluation._evaluation().lsr_variants().values()}
    assert [(r.scene, r.overrides) for r in seen["rows"]] == [
        (scene, extra) for scene in ("drill", "valve") for extra in sorted(variants)]
    assert any("masks.features=baseline" in r.overrides for r in seen["rows"])
