"""Reference agents: grid2op.Runner runs them unchanged, and the experts beat do-nothing."""

import pytest
from grid2op.Runner import Runner

from magrid.agents.references import REFERENCE_AGENTS, make_reference_agent
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.actions import load_action_sets
from magrid.grid.datasets import resolve_grid


@pytest.mark.parametrize("name", REFERENCE_AGENTS)
def test_grid2op_runner_runs_reference_agents(env14, name):
    sets = load_action_sets(env14, "ieee14")
    agent = make_reference_agent(name, env14, sets, danger_rho=0.5)  # low threshold: experts act
    runner = Runner(**env14.get_params_for_runner(), agentClass=None, agentInstance=agent)
    results = runner.run(nb_episode=1, max_iter=20, env_seeds=[0], agent_seeds=[0])
    assert results[0][3] == 20  # steps played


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
