"""Evaluation against plain grid2op, on the data shipped in the grid2op package."""

from pathlib import Path

import grid2op
import pytest
from lightsim2grid import LightSimBackend

from magrid.config import EvalConfig
from magrid.evaluation.runner import evaluate
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import chronic_id


def plain_grid2op_survival(
    dataset: str, test: bool, chronic: str, start: int, length: int | None, seed: int
) -> int:
    """Do-nothing survival the grid2op way: env.seed(seed), then reset on that time series."""
    env = grid2op.make(dataset, test=test, backend=LightSimBackend())
    env.set_id(chronic_id(env, chronic))
    env.seed(seed)
    options = {}
    if start:
        options["init ts"] = start
    if length:
        options["max step"] = length
    env.reset(options=options)
    steps, done = 0, False
    while not done:
        _, _, done, _ = env.step(env.action_space({}))
        steps += 1
    env.close()
    return steps


@pytest.mark.parametrize("grid_name", ["ieee36-neurips", "ieee118"])
def test_do_nothing_survival_equals_plain_grid2op(grid_name):
    grid = resolve_grid(grid_name)
    summary = evaluate(EvalConfig(grid=grid_name, agents=["do-nothing"], episodes=3, seed=0))
    spec = grid.splits.eval[0]
    survivals = []
    for episode in summary["episodes"]:
        expected = plain_grid2op_survival(
            grid.dataset, True, spec.chronic, spec.start, grid.episode_length, episode["seed"]
        )
        assert episode["survival_steps"] == expected
        survivals.append(expected)
    assert all(e["episode_length"] == (grid.episode_length or 288) for e in summary["episodes"])


def test_do_nothing_survival_equals_plain_grid2op_with_a_dataset_path():
    path = Path(grid2op.__file__).parent / "data" / "l2rpn_case14_sandbox"
    summary = evaluate(EvalConfig(grid=str(path), agents=["do-nothing"], episodes=1, seed=3, max_steps=200))
    episode = summary["episodes"][0]
    assert episode["scenario"] == "0002@0"  # the last fifth of the time series evaluates
    assert episode["survival_steps"] == plain_grid2op_survival(str(path), False, "0002", 0, 200, 3)


def test_results_have_the_documented_keys_and_files(tmp_path):
    summary = evaluate(
        EvalConfig(grid="ieee14", agents=["do-nothing"], episodes=2, seed=0, max_steps=30, out=str(tmp_path))
    )
    keys = {
        "survival_steps",
        "episode_length",
        "reward",
        "overload_rate",
        "voltage_violation_rate",
        "safety_cost",
        "decision_ms",
    }
    assert keys <= set(summary["mean"])
    for episode in summary["episodes"]:
        assert keys | {"scenario", "seed"} <= set(episode)
    assert {p.name for p in tmp_path.iterdir()} == {"results.json", "metrics.md", "steps.csv"}
    lines = (tmp_path / "steps.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * 30


def test_workers_do_not_change_results():
    config = {
        "grid": "ieee36-neurips",
        "agents": ["do-nothing", "reconnect"],
        "episodes": 2,
        "seed": 5,
        "max_steps": 120,
    }
    one = evaluate(EvalConfig(**config, workers=1))
    two = evaluate(EvalConfig(**config, workers=2))
    for agent in ("do-nothing", "reconnect"):
        strip = [
            {k: v for k, v in e.items() if k != "decision_ms"} for e in one["results"][agent]["episodes"]
        ]
        again = [
            {k: v for k, v in e.items() if k != "decision_ms"} for e in two["results"][agent]["episodes"]
        ]
        assert strip == again


def test_pandapower_backend_plays_the_same_episode():
    config = {"grid": "ieee14", "agents": ["do-nothing"], "episodes": 1, "seed": 0, "max_steps": 25}
    light = evaluate(EvalConfig(**config))["episodes"][0]
    panda = evaluate(EvalConfig(**config, backend="pandapower"))["episodes"][0]
    assert panda["survival_steps"] == light["survival_steps"] == 25
    assert panda["reward"] == pytest.approx(light["reward"], rel=1e-3)
