"""Fixtures shared by the co-simulation tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def model_cache(tmp_path_factory: pytest.TempPathFactory) -> str:
    """An ``awareness.cache_dir`` override in a temporary directory, shared by the session.

    Runs with awareness learn their models once here instead of in the repository's
    ``scenarios/.cosim-cache``.
    """
    return f"awareness.cache_dir={tmp_path_factory.mktemp('model-cache')}"
