"""The loading critic (``sac.loading_critic``): its targets and loss, learned from ``magrid teach
--all-candidates`` data beside the other heads, resumed exactly, and acted on by the loading gate
(also by a DAgger roll-in)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from magrid.algos.sac import TARGET_PARTS, Learner, loading_loss, loading_targets
from magrid.config import PolicyOptions, train_config
from magrid.errors import MagridInputError
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.nn.heads import ActionLayout
from magrid.runs.policy import load_learner, load_policy_agent, run_action_sets
from magrid.runs.teacher import RollIn, episode_path, load_card, teach
from magrid.runs.trainer import Trainer


@pytest.fixture(scope="module")
def config():
    # a low danger threshold and short episodes: the expert decides often, the test stays quick
    return train_config(grid="ieee14", danger_rho=0.6, max_episode_steps=120, sac={"batch_size": 8})


@pytest.fixture(scope="module")
def candidates(config, tmp_path_factory):
    return teach(config, tmp_path_factory.mktemp("candidates"), episodes=2, seed=1000, all_candidates=True)


def with_loading(config, teacher, steps: int = 40, **teacher_settings):
    """``config`` with a loading critic learned from ``teacher``."""
    settings = {"path": str(teacher), "pretrain_updates": 3, "loading_epochs": 2, **teacher_settings}
    return config.model_copy(
        update={
            "steps": steps,
            "teacher": config.teacher.model_copy(update=settings),
            "sac": config.sac.model_copy(update={"loading_critic": True, "learning_starts": 2}),
        }
    )


def test_targets_are_each_actions_change_of_the_max_loading_against_keep_capped_and_clipped():
    inf, nan = np.inf, np.nan
    rho = np.array([[0.9, 0.8, 1.5, inf, nan], [inf, 1.0, inf, 0.5, 2.5]])
    target = loading_targets(rho)
    np.testing.assert_allclose(target[0], [0.0, -0.1, 0.5, 0.5, nan], atol=1e-6)  # clipped at +0.5
    # keep's game over counts as loading 2: a drop to 1.0 is clipped at -0.3, another game over is 0
    np.testing.assert_allclose(target[1], [0.0, -0.3, 0.0, -0.3, 0.0], atol=1e-6)


def test_the_loss_is_lowest_for_the_right_ranking_and_ignores_refused_actions():
    target = torch.tensor([[0.0, -0.2, 0.1, float("nan")]])
    right = loading_loss(torch.tensor([[0.0, -0.2, 0.1, 5.0]]), target)
    same_but_refused = loading_loss(torch.tensor([[0.0, -0.2, 0.1, -5.0]]), target)
    reversed_ = loading_loss(torch.tensor([[0.0, 0.1, -0.2, 0.0]]), target)
    assert float(right) == pytest.approx(float(same_but_refused))  # the refused one plays no part
    assert float(right) < float(reversed_)


def test_the_loading_critic_learns_from_candidate_data_beside_the_other_heads(config, candidates, tmp_path):
    cfg = with_loading(config, candidates)
    trainer = Trainer(cfg, tmp_path / "run")
    assert trainer.candidates is not None and len(trainer.candidates) > 0
    assert np.isfinite(trainer.last_losses["loss/loading"]) and np.isfinite(trainer.last_losses["loss/bc"])
    learner, data = trainer.learner, trainer.candidates
    x, e, t = (torch.from_numpy(a[:8]) for a in (data.x, data.edge_attr, data.target))
    heads = [p.detach().clone() for p in learner.model.q1.parameters()]
    first = learner.learn_loading(x, e, t)["loss/loading"]
    for _ in range(30):
        last = learner.learn_loading(x, e, t)["loss/loading"]
    assert last < first  # it descends on the simulated loadings ...
    assert all(torch.equal(a, b) for a, b in zip(heads, learner.model.q1.parameters(), strict=True))  # alone
    trainer.run()  # and keeps learning after every update
    assert np.isfinite(trainer.last_losses["loss/loading"])
    trainer.close()


@pytest.fixture(scope="module")
def loading_learner(config, candidates, tmp_path_factory):
    """The learner of a short run with a loading critic (its trainer closed); tests that change its
    weights build their own ``Learner`` on a copy of its model."""
    trainer = Trainer(with_loading(config, candidates, steps=4), tmp_path_factory.mktemp("loading") / "run")
    trainer.close()
    return trainer.learner


def test_the_loading_critics_learning_rate_moves_its_own_step_only(loading_learner):
    """``sac.lr_loading`` sets the loading critic's step, head and encoder alike; unset, that step
    runs at the other critics' rates, and the other optimisers never take it."""
    sac = loading_learner.config.sac
    rates = [group["lr"] for group in loading_learner.loading_opt.param_groups]
    assert rates == [sac.lr_encoder, sac.lr_critic]
    faster = loading_learner.config.model_copy(update={"sac": sac.model_copy(update={"lr_loading": 1e-3})})
    learner = Learner(loading_learner.model, faster)
    assert [group["lr"] for group in learner.loading_opt.param_groups] == [1e-3, 1e-3]
    others = [*learner.critic_opt.param_groups, *learner.imitation_opt.param_groups]
    assert 1e-3 not in [group["lr"] for group in others]


def test_the_target_network_follows_only_the_parts_its_values_read(loading_learner):
    """The soft update moves the target's encoder and critics, never its unread actor or loading critic."""
    learner = Learner(copy.deepcopy(loading_learner.model), loading_learner.config)
    before = {name: p.clone() for name, p in learner.target.named_parameters()}
    with torch.no_grad():
        for p in learner.model.parameters():
            p.add_(1.0)
    learner._soft_update()
    for name, p in learner.target.named_parameters():
        assert (not torch.equal(p, before[name])) == (name.split(".")[0] in TARGET_PARTS), name
    assert {"actor", "loading"} <= {name.split(".")[0] for name in before}


def test_a_resumed_run_with_a_loading_critic_ends_where_a_straight_run_ends(
    config, candidates, resumed_beside_straight
):
    straight, resumed = resumed_beside_straight(with_loading(config, candidates, steps=80), 40)
    resumed.run()
    assert resumed.learner.updates == straight.learner.updates
    model, other = resumed.learner.model, straight.learner.model
    assert all(torch.equal(a, b) for a, b in zip(model.parameters(), other.parameters(), strict=True))


def test_the_loading_gate_runs_the_joint_action_the_critic_ranks_first_where_its_drop_beats_the_margin(
    config, candidates, tmp_path
):
    run = tmp_path / "run"
    Trainer(with_loading(config, candidates, steps=20), run).run()
    env = make_env("ieee14")
    obs = env.reset(seed=0)
    acted = {}
    for margin in (0.0, 0.5):
        agent = load_policy_agent(run, env, PolicyOptions(act_rho=0.01, gate="loading", gate_margin=margin))
        layout, sets = agent.layout, agent.action_sets
        legal = np.concatenate(
            [[True], np.concatenate([sets.legal_mask(obs, s) for s in layout.sub_ids])[layout.joint_slot]]
        )
        target = int(np.flatnonzero(legal[1:])[-1]) + 1  # the last legal change, far from any agent's first
        drop = np.where(legal, -0.1, 0.0)
        drop[0], drop[target] = 0.0, 0.3  # the critic says: this change lowers the max loading by 0.3
        drop[np.flatnonzero(~legal)[:1]] = 1.0  # a refused one it likes more never runs
        agent.learner.loading_drop = lambda _state, values=drop: values
        action = agent.act(obs, 0.0)
        sub_id, index = layout.joint_actions[target - 1]
        acted[margin] = action.as_dict() != {}
        if acted[margin]:
            assert agent.last_proposals[sub_id] == index
            assert action == sets.to_action(env.action_space, sub_id, index, obs)
    assert acted == {0.0: True, 0.5: False}  # 0.3 beats keep, not keep plus 0.5


def test_the_loading_critic_needs_candidate_data_and_the_gate_a_run_that_has_one(config, tmp_path):
    plain = teach(config, tmp_path / "plain", episodes=1, seed=1000)
    with pytest.raises(MagridInputError, match="made without --all-candidates"):
        Trainer(with_loading(config, plain), tmp_path / "refused")
    with pytest.raises(MagridInputError, match=r"sac\.loading_critic: learns from teacher data"):
        train_config(grid="ieee14", sac={"loading_critic": True})
    run = tmp_path / "no-critic"
    Trainer(config.model_copy(update={"steps": 10}), run).run()
    with pytest.raises(MagridInputError, match="gate loading needs a run with a loading critic"):
        load_policy_agent(run, make_env("ieee14"), PolicyOptions(gate="loading"))


def test_a_dagger_roll_in_acts_as_its_run_is_evaluated(config, candidates, tmp_path):
    """``teach --policy`` with a loading-critic run: where the policy decides, what runs is the joint
    action its loading critic ranks first (keep where none is predicted to lower the max loading), as
    ``magrid evaluate --shield 0 --gate loading`` acts; from ``act_rho`` on only (keep below it), and
    only what beats keep by ``gate_margin``."""
    run = tmp_path / "run"
    Trainer(with_loading(config, candidates, steps=30), run).run()
    by_loading = RollIn(str(run), expert_share=0.0, gate="loading")
    folder = teach(config, tmp_path / "loading", episodes=1, seed=1000, roll_in=by_loading)
    assert load_card(folder)["roll_in"]["gate"] == "loading"
    env = make_env("ieee14")
    sets = run_action_sets(run, env, resolve_grid("ieee14"))
    _, learner = load_learner(run, env, sets)
    layout = ActionLayout.from_action_sets(sets)
    with np.load(episode_path(folder, 0)) as data:
        assert data["policy_ran"].all() and len(data["joint"]) > 3
        assert (data["joint"] != 0).any()  # it acted somewhere: the check below is not only of keep
        for x, edge_attr, slot_mask, joint in zip(
            data["x"], data["edge_attr"], data["slot_mask"], data["joint"], strict=True
        ):
            drop = learner.loading_drop(learner.encode_state(x, edge_attr))
            legal = np.concatenate([[True], slot_mask[layout.joint_slot]])
            best = float(drop[legal].max())  # keep's own drop is 0
            # the state is stored in float16: its ranking read back may differ by rounding only
            assert drop[joint] >= best - 1e-2
            assert joint != 0 or best < 1e-2
    for name, keeps in {  # above any loading here; a drop no configuration reaches
        "act_rho": RollIn(str(run), expert_share=0.0, gate="loading", act_rho=1.9),
        "margin": RollIn(str(run), expert_share=0.0, gate="loading", gate_margin=5.0),
    }.items():
        quiet = teach(config, tmp_path / name, episodes=1, seed=1000, roll_in=keeps)
        with np.load(episode_path(quiet, 0)) as data:
            assert data["policy_ran"].all() and (data["joint"] == 0).all(), name  # it keeps
    with pytest.raises(MagridInputError, match="other settings"):  # the gate is a setting of the data
        teach(config, folder, episodes=2, seed=1000, roll_in=RollIn(str(run), expert_share=0.0))
