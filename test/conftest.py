"""Shared fixtures: preset paths and small configurations."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


@pytest.fixture
def preset():
    """Path of a preset in config/ by its stem (``preset('modal_test')``)."""
    return lambda name: CONFIG / f"{name}.yaml"
