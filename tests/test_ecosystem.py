"""L2RPN conventions: an exported submission folder under grid2op.Runner, and grid2op's own score."""

from __future__ import annotations

import importlib.util
import shutil
import sys

import pytest

from magrid.config import train_config
from magrid.errors import MagridInputError
from magrid.runs.export import export_run
from magrid.runs.trainer import train


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    return train(train_config(grid="ieee14", method="sac", steps=150, seed=0, danger_rho=0.8), out=out)


def test_export_runs_under_the_grid2op_runner_without_its_run_folder(trained, tmp_path):
    from grid2op.Runner import Runner

    from magrid.grid.make import make_env

    exported = export_run(trained, tmp_path / "submission")
    moved = tmp_path / "elsewhere" / "submission"
    shutil.copytree(exported, moved)
    shutil.rmtree(exported)
    assert {p.name for p in moved.iterdir()} >= {"__init__.py", "config.yaml", "actions.npz", "checkpoints"}
    spec = importlib.util.spec_from_file_location(
        "submission", moved / "__init__.py", submodule_search_locations=[str(moved)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["submission"] = module
    spec.loader.exec_module(module)
    env = make_env("ieee14")
    agent = module.make_agent(env, str(moved))

    def play(agent):
        runner = Runner(**env.get_params_for_runner(), agentClass=None, agentInstance=agent)
        (result,) = runner.run(nb_episode=1, max_iter=60, env_seeds=[0], agent_seeds=[0])
        return result[2], result[3]  # cumulated reward, steps played

    from magrid.runs.policy import load_policy_agent

    exported_play = play(agent)
    assert exported_play[1] > 0
    assert exported_play == play(load_policy_agent(trained, env))  # the same agent as the run folder's
    env.close()
    with pytest.raises(MagridInputError, match="not empty"):
        export_run(trained, moved)


def test_l2rpn_score_comes_from_grid2op():
    from magrid.evaluation.scores import l2rpn_scores

    scores = l2rpn_scores("ieee14", ["do-nothing", "reconnect"], episodes=1)
    assert scores["do-nothing"]["scorer"] == "ScoreL2RPN2020"
    assert scores["do-nothing"]["score"] == pytest.approx(0.0, abs=1e-6)  # the 2020 scale's zero
    assert scores["reconnect"]["total"] == scores["do-nothing"]["total"]


def test_l2rpn_score_plays_trained_runs_as_the_evaluation_acts(trained):
    from magrid.config import PolicyOptions
    from magrid.evaluation.scores import l2rpn_scores

    agents = ["do-nothing", str(trained)]
    as_trained = l2rpn_scores("ieee14", agents, episodes=1)
    # the run acts from max loading 0.8 (its danger threshold) and so differs from doing nothing...
    assert as_trained[str(trained)]["per_scenario"] != as_trained["do-nothing"]["per_scenario"]
    # ...until the evaluation's acting options say it acts only above any loading the episode reaches
    never = l2rpn_scores("ieee14", agents, episodes=1, options=PolicyOptions(act_rho=1.99))
    assert never[str(trained)]["per_scenario"] == never["do-nothing"]["per_scenario"]
