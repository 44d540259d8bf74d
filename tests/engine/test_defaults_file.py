"""configs/defaults.yaml is the image of the stages' params dataclasses."""
from pathlib import Path

from pipeline.defaults import render_defaults
from pipeline.registry import load_registry


def test_the_committed_defaults_file_matches_the_dataclasses():
    committed = Path(__file__).resolve().parents[2] / "configs" / "defaults.yaml"
    assert committed.read_text() == render_defaults(load_registry("pipeline.graph:REGISTRY")), (
        "configs/defaults.yaml is out of date: run python -m pipeline.defaults --write")
