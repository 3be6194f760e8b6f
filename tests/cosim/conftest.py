"""Fixtures shared by the co-simulation tests."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session")
def model_cache(tmp_path_factory: pytest.TempPathFactory) -> str:
    """An ``awareness.cache_dir`` override in a temporary directory, shared by the session.

    Runs with awareness learn their models once here instead of in the repository's
    ``scenarios/.cosim-cache``. Under pytest-xdist every worker uses the same directory (the
    parent of the workers' temporary roots): the cache publishes a model set atomically and
    keeps the first one published, so workers share what the first one learned.
    """
    root = tmp_path_factory.getbasetemp()
    if "PYTEST_XDIST_WORKER" in os.environ:
        root = root.parent
    path = root / "model-cache"
    path.mkdir(exist_ok=True)
    return f"awareness.cache_dir={path}"
