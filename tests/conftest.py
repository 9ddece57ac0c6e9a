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


@pytest.fixture
def resumed_beside_straight(tmp_path):
    """``make(config, half) -> (straight, resumed)``: ``straight`` trained for all of ``config``'s steps;
    ``resumed`` a run of the same config stopped after ``half`` grid steps and loaded again from its
    checkpoint with the straight run's config.yaml, not yet run on (for the tests of exact resume).
    Every trainer is closed after the test."""
    from magrid.runs.rundir import RunDir
    from magrid.runs.trainer import Trainer

    trainers = []

    def make(config, half: int):
        straight = Trainer(config, tmp_path / "straight")
        straight.run()
        stopped = Trainer(config.model_copy(update={"steps": half}), tmp_path / "half")
        stopped.run()
        (tmp_path / "half" / "config.yaml").write_text((tmp_path / "straight" / "config.yaml").read_text())
        resumed = Trainer(RunDir(tmp_path / "half").config(), tmp_path / "half", resume=True)
        trainers.extend((straight, stopped, resumed))
        return straight, resumed

    yield make
    for trainer in trainers:
        trainer.close()
