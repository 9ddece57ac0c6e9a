"""Reference agents: grid2op.Runner runs them unchanged, and the experts beat do-nothing."""

import numpy as np
import pytest
from grid2op.Runner import Runner

from magrid.agents.references import REFERENCE_AGENTS, make_reference_agent, safe_mode_action
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.actions import load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env, reset_episode
from magrid.grid.screening import best_reconnection, simulated_max_rho


@pytest.mark.parametrize("name", REFERENCE_AGENTS)
def test_grid2op_runner_runs_reference_agents(env14, name):
    sets = load_action_sets(env14, "ieee14")
    agent = make_reference_agent(name, env14, sets, danger_rho=0.5)  # low threshold: experts act
    runner = Runner(**env14.get_params_for_runner(), agentClass=None, agentInstance=agent)
    results = runner.run(nb_episode=1, max_iter=20, env_seeds=[0], agent_seeds=[0])
    assert results[0][3] == 20  # steps played


def _cut(env, grid, line_of):
    """The first held-out episode of ``grid`` with the line ``line_of(obs)`` cut, its cooldown over."""
    obs = reset_episode(env, grid.splits.eval[0], 0)
    line = line_of(obs)
    obs, *_ = env.step(env.action_space({"set_line_status": [(line, -1)]}))
    while obs.time_before_cooldown_line[line] > 0:
        obs, *_ = env.step(env.action_space({}))
    return obs, line


def test_safe_mode_runs_no_reconnection_its_simulation_says_puts_the_grid_in_danger(grid14):
    """Out of danger, a reconnection runs only where its forecast stays below the danger threshold
    or no higher than keep's (ieee118, 2026-12-25: a blind one forecast at 1.96 against keep's 0.86
    ended the game a step later).  The harmful case is made on real data by giving the cut line a
    thermal limit its returning flow exceeds by 30 % (under the hard-overflow trip, so it stays in and
    overloads); the helpful case cuts the most loaded line, which overloads the others until it is
    back.  The reconnect reference, grid2op's classic baseline, reconnects in both."""
    env = make_env(grid14)
    try:
        sets = load_action_sets(env, "ieee14")
        reconnect_agent = make_reference_agent("reconnect", env, sets, grid14.danger_rho)
        obs, _ = _cut(env, grid14, lambda o: int(np.argmax(o.rho)))
        found = best_reconnection(obs, env.action_space)
        keep = simulated_max_rho(obs, env.action_space({}))
        assert found is not None and keep > 1.0 and found[1] < keep
        assert safe_mode_action(obs, env.action_space, sets, grid14.danger_rho) == found[0]

        obs, line = _cut(env, grid14, lambda o: int(np.argsort(o.rho)[len(o.rho) // 2]))
        returning, *_ = obs.simulate(env.action_space({"set_line_status": [(line, 1)]}))
        limits = env.get_thermal_limit().copy()
        limits[line] = float(returning.a_or[line]) / 1.3
        env.set_thermal_limit(limits)
        obs, *_ = env.step(env.action_space({}))
        found = best_reconnection(obs, env.action_space)
        keep = simulated_max_rho(obs, env.action_space({}))
        assert found is not None and found[1] > 1.2 and keep < grid14.danger_rho
        assert safe_mode_action(obs, env.action_space, sets, grid14.danger_rho).as_dict() == {}
        assert reconnect_agent.act(obs, 0.0) == found[0]
    finally:
        env.close()


def test_unknown_reference_agent():
    with pytest.raises(ValueError, match="valid: do-nothing"):
        make_reference_agent("nope", None, None)


@pytest.mark.slow
def test_greedy_survives_longer_than_do_nothing_where_do_nothing_fails():
    grid = resolve_grid("ieee36")
    runner = EpisodeRunner(grid)
    spec = grid.splits.eval[0].model_copy(update={"length": grid.episode_length})
    seed = 0
    do_nothing = runner.play("do-nothing", spec, seed, keep_steps=False).metrics
    assert do_nothing["survival_steps"] < do_nothing["episode_length"], (
        "episode chosen because do-nothing fails"
    )
    greedy = runner.play("greedy", spec, seed, keep_steps=False).metrics
    assert greedy["survival_steps"] > do_nothing["survival_steps"]
