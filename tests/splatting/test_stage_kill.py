"""The splat stage killed mid-training through the real CLI: nothing half-written is ever
published, and the next run trains and publishes it cleanly (the engine's guarantee, on the
stage that runs longest)."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SMALL = ("--set", "capture.views=8", "--set", "splat.iterations=400",
         "--set", "splat.max_gaussians=6000", "--set", "splat.n_threads=1")


def _cli(store: Path, *args: str, until: str = "splat") -> list[str]:
    return [sys.executable, "-m", "pipeline.cli", "run", "--scene", "drill", "--until", until,
            *SMALL, "--store", str(store), *args]


def _finished(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if not p.name.startswith(".tmp-")] if folder.exists() else []


@pytest.mark.slow
def test_killed_splat_training_leaves_no_artifact_and_reruns_cleanly(tmp_path):
    env = dict(os.environ, BLADA_HOME=str(tmp_path), OMP_NUM_THREADS="1")
    store = tmp_path
    upstream = subprocess.run(_cli(store, "--json", until="masks"), cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=900)
    assert upstream.returncode == 0, upstream.stderr[-2000:]

    proc = subprocess.Popen(_cli(store), cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    time.sleep(8.0)  # upstream is cached: by now the process is inside the training loop
    assert proc.poll() is None, "the splat run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    splat_dir = store / "artifacts" / "splat"
    assert _finished(splat_dir) == []

    rerun = subprocess.run(_cli(store, "--json"), cwd=REPO, env=env, capture_output=True,
                           text=True, timeout=900)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    record = json.loads(rerun.stdout)
    assert record["stages"]["splat"]["cached"] is False
    assert len(_finished(splat_dir)) == 1
    again = json.loads(subprocess.run(_cli(store, "--json"), cwd=REPO, env=env,
                                      capture_output=True, text=True, timeout=900).stdout)
    assert again["stages"]["splat"]["cached"] is True
    assert not any(p.name.startswith(".tmp-") for p in splat_dir.iterdir())
