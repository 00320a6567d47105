"""Shared fixtures: preset paths and small configurations."""
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

# one BLAS thread: the 2-core machine runs the tests next to numba kernels and worker
# processes, and multi-threaded BLAS on small products thrashed (34 ms vs 0.56 ms measured)
_BLAS = threadpool_limits(1)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


@pytest.fixture
def preset():
    """Path of a preset in config/ by its stem (``preset('modal_test')``)."""
    return lambda name: CONFIG / f"{name}.yaml"
