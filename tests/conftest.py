"""Shared fixtures: real Grid2Op environments on the data shipped inside the grid2op package."""

from __future__ import annotations

import pytest

import magrid  # noqa: F401  (quiet grid2op import first)
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env


@pytest.fixture(scope="session")
def grid14():
    return resolve_grid("ieee14")


@pytest.fixture(scope="session")
def env14(grid14):
    env = make_env(grid14)
    yield env
    env.close()


@pytest.fixture(scope="session")
def env36():
    env = make_env("ieee36")
    yield env
    env.close()


@pytest.fixture(scope="session", autouse=True)
def fresh_response_cache(tmp_path_factory):
    """LLM answers are cached per test session, so every session makes real LLM calls (the
    dequantised embedded model stays in the user cache: converting it again would only cost time)."""
    import os

    os.environ["MAGRID_RESPONSE_CACHE"] = str(tmp_path_factory.mktemp("responses"))


@pytest.fixture(scope="session")
def embedded():
    from magrid.llm.backends import EmbeddedBackend

    backend = EmbeddedBackend()
    backend.load()
    return backend


@pytest.fixture(autouse=True)
def nothing_announced(monkeypatch):
    """Each test starts as a fresh process tree would: what an earlier test's dataset resolution
    announced (``$MAGRID_ANNOUNCED``) does not silence this one's, nor its subprocesses'."""
    from magrid.grid.datasets import ANNOUNCED_ENV

    monkeypatch.delenv(ANNOUNCED_ENV, raising=False)
