"""The learned loading forecast (``sac.forecast``): its head, its targets, its training, its trigger."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from magrid.agents.references import make_reference_agent, safe_mode_action
from magrid.algos.replay import SOURCES
from magrid.config import train_config
from magrid.errors import MagridInputError
from magrid.grid.actions import load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.graph import GraphBuilder
from magrid.grid.make import make_env
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import forecast_max, keep_forecast, simulated_max_rho
from magrid.nn.heads import LineLoadingHead
from magrid.runs.policy import PolicyOptions, load_policy_agent
from magrid.runs.teacher import episode_path, teach
from magrid.runs.trainer import Trainer


@pytest.fixture(scope="module")
def config():
    # a low danger threshold and short episodes: many decisions, a quick test
    return train_config(
        grid="ieee14", danger_rho=0.6, max_episode_steps=120, sac={"batch_size": 8, "forecast": True}
    )


@pytest.fixture(scope="module")
def teacher(config, tmp_path_factory):
    folder = tmp_path_factory.mktemp("teacher")
    teach(config, folder, episodes=1, seed=1000)
    return folder


def test_the_head_adds_its_change_to_the_newest_frames_loading():
    edge_index = np.array([[0, 1, 1, 2], [1, 2, 0, 1]])  # two lines, both directions
    head = LineLoadingHead(node_dim=3, edge_dim=4, edge_index=edge_index, rho_column=2)
    with torch.no_grad():
        head.phi[-1].weight.zero_()
        head.phi[-1].bias.fill_(0.1)
    edge_attr = torch.arange(16, dtype=torch.float32).view(1, 4, 4)  # frame 2's rho is column 2
    out = head(torch.randn(1, 3, 3), edge_attr)
    assert out.shape == (1, 2)
    torch.testing.assert_close(out, torch.tensor([[2.1, 6.1]]))


def test_keeps_forecast_is_a_copy_per_state_and_nan_where_keep_ends_the_game():
    env = make_env("ieee14")
    obs = env.reset()
    first = keep_forecast(obs, env.action_space)
    obs, *_ = env.step(env.action_space({}))
    second = keep_forecast(obs, env.action_space)
    assert first.shape == (env.n_line,) and np.isfinite(first).all()
    # grid2op reuses its simulated observation: a view would have turned the first into the second
    assert not np.array_equal(first, second)
    np.testing.assert_allclose(second, obs.simulate(env.action_space({}))[0].rho, rtol=1e-6)


def test_the_experts_one_simulation_of_keep_is_keeps_forecast():
    """topology_choice hands back keep's per-line simulation (teacher data and training record it as
    the forecast's target) instead of simulating keep a second time."""
    env = make_env("ieee14")
    obs = env.reset(seed=0)
    expert = make_reference_agent("greedy", env, load_action_sets(env, "ieee14"), danger_rho=0.5)
    choice, chosen, keep_lines = expert.topology_choice(obs)
    np.testing.assert_array_equal(keep_lines, keep_forecast(obs, env.action_space))
    keep = simulated_max_rho(obs, env.action_space({}))
    assert forecast_max(keep_lines) == pytest.approx(keep)
    assert (chosen < keep) if choice is not None else (chosen == pytest.approx(keep))
    assert forecast_max(np.full(3, np.nan, np.float32)) == float("inf")  # keep ends the game


def test_teacher_rows_carry_every_lines_loading_under_keep(teacher):
    with np.load(episode_path(teacher, 0)) as data:
        keep_rho, keep_max = data["keep_rho"], data["keep_max_rho"]
    finite = np.isfinite(keep_rho).all(1)
    assert finite.any() and keep_rho.shape[1] == 20  # ieee14's lines
    np.testing.assert_allclose(keep_rho[finite].max(1), keep_max[finite], rtol=1e-5)
    assert np.isinf(keep_max[~finite]).all()  # a simulated game over: no loadings to learn
    assert len({row.tobytes() for row in keep_rho[finite]}) == finite.sum()  # one per state


def test_the_forecast_learns_keeps_loading_through_the_encoder_and_resumes(config, teacher, tmp_path):
    cfg = config.model_copy(
        update={
            "steps": 60,
            "teacher": config.teacher.model_copy(update={"path": str(teacher), "pretrain_updates": 0}),
        }
    )
    trainer = Trainer(cfg, tmp_path / "run")
    learner, model = trainer.learner, trainer.learner.model
    batch = trainer.buffer.sample(len(trainer.buffer), np.random.default_rng(0))
    assert torch.isfinite(batch.keep_rho).all()  # every teacher row teaches it

    def error() -> float:
        with torch.no_grad():
            h, _ = model.encode_nodes(batch.x, batch.edge_attr)
            return float(((model.forecast(h, batch.edge_attr) - batch.keep_rho) ** 2).mean())

    encoder = [p.detach().clone() for p in model.encoder.parameters()]
    before, rng = error(), np.random.default_rng(0)
    for _ in range(60):
        losses = learner.update(trainer.buffer.sample(8, rng))
    assert "loss/forecast" in losses and error() < before / 2
    assert any(not torch.equal(a, b) for a, b in zip(encoder, model.encoder.parameters(), strict=True))
    # the forecast's optimiser is part of the learner's state: a resumed learner steps exactly as it
    twin = Trainer(cfg, tmp_path / "twin")
    twin.learner.load_state_dict(copy.deepcopy(learner.state_dict()))  # as through a checkpoint file
    same = trainer.buffer.sample(8, np.random.default_rng(1))
    learner.update(same)
    twin.learner.update(same)
    pairs = zip(model.forecast.parameters(), twin.learner.model.forecast.parameters(), strict=True)
    assert all(torch.equal(a, b) for a, b in pairs)
    twin.close()
    trainer.run()  # online decisions record keep's simulation too
    rows = trainer.buffer.data
    online = rows["keep_rho"][: len(trainer.buffer)][
        rows["source"][: len(trainer.buffer)] != SOURCES.index("expert")
    ]
    assert np.isfinite(online).all(1).any()
    trainer.close()


def test_acting_on_the_forecast_keeps_below_it_and_needs_a_forecasting_run(config, tmp_path):
    run = tmp_path / "run"
    Trainer(config.model_copy(update={"steps": 60}), run).run()
    env = make_env("ieee14")
    obs = env.reset()
    never = load_policy_agent(run, env, PolicyOptions(act_rho=0.01, act_forecast=50.0))
    always = load_policy_agent(run, env, PolicyOptions(act_rho=0.01, act_forecast=1e-6))
    plain = load_policy_agent(run, env, PolicyOptions(act_rho=0.01))
    safety = SafetyModel(env, resolve_grid(config.grid).voltage_band, config.safety)
    graphs = GraphBuilder(env, safety, config.model.frame_stack)
    encoded = []
    encode_state = always.learner.encode_state
    always.learner.encode_state = lambda *a: encoded.append(1) or encode_state(*a)
    for step in range(10):
        # in danger (act_rho 0.01), but keep's forecast is safe: what the agent does out of danger
        assert never.act(obs, 0.0) == safe_mode_action(obs, env.action_space, never.action_sets, 0.01)
        assert never.last_proposals == {}
        encoded.clear()
        assert always.act(obs, 0.0) == plain.act(obs, 0.0)  # above it: the policy decides as without
        assert len(encoded) == 1  # the trigger and the decision read one pass of the encoder
        graph = graphs.push(obs) if step else graphs.reset(obs)  # the state the agent saw
        mask = np.concatenate([always.action_sets.legal_mask(obs, s) for s in always.layout.sub_ids])
        one_pass = always.learner.evaluate_encoded(always.last_encoded, mask)
        for a, b in zip(one_pass, always.learner.evaluate_state(graph.x, graph.edge_attr, mask), strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(
            always.learner.forecast_encoded(always.last_encoded),
            always.learner.forecast_loading(graph.x, graph.edge_attr),
        )
        model = always.learner.model
        with torch.no_grad():  # the embeddings the model's own batch encoding gives
            h, g = model.encode(torch.from_numpy(graph.x[None]), torch.from_numpy(graph.edge_attr[None]))
        np.testing.assert_array_equal(always.last_encoded.nodes[:, model.agent_nodes].numpy(), h.numpy())
        np.testing.assert_array_equal(always.last_encoded.graph.numpy(), g.numpy())
        obs, _, done, _ = env.step(env.action_space({}))
        assert not done
    without = tmp_path / "plain"
    Trainer(
        config.model_copy(update={"steps": 20, "sac": config.sac.model_copy(update={"forecast": False})}),
        without,
    ).run()
    with pytest.raises(MagridInputError, match="no loading forecast"):
        load_policy_agent(without, env, PolicyOptions(act_forecast=1.0))


def test_inspecting_a_forecasting_run_shows_the_lines_it_expects_most_loaded(config, tmp_path):
    from magrid.inspect.policy import FORECAST_LINES, collect, write_report

    run = tmp_path / "run"
    Trainer(config.model_copy(update={"steps": 30}), run).run()
    inspection, agent = collect(run, episodes=1, max_steps=30)
    report = write_report(inspection, agent, tmp_path / "inspect", state=0)
    lines = report["state"]["keep_forecast"]
    assert len(lines) == FORECAST_LINES
    forecast = [line["rho_forecast"] for line in lines]
    assert forecast == sorted(forecast, reverse=True) and all(np.isfinite(forecast))
    assert {line["name"] for line in lines} <= set(agent.action_sets.env_cls.name_line)


def test_the_training_evaluation_acts_only_where_its_trigger_says(config, tmp_path):
    """eval.act_forecast / eval.act_rho: best.pt is chosen for the policy as it will act (the pure
    policy's triggers); below the trigger the evaluated policy is not even asked."""
    base = config.model_copy(update={"steps": 10})
    held_out = base.eval.model_copy(update={"every": 0, "episodes": 1, "max_steps": 40, "split": "eval"})
    asked = []

    def evaluation(name, **trigger):
        trainer = Trainer(
            base.model_copy(update={"eval": held_out.model_copy(update=trigger)}), tmp_path / name
        )
        evaluate, encode = trainer.learner.evaluate_encoded, trainer.learner.encode_state
        calls, passes = [], []
        trainer.learner.evaluate_encoded = lambda *a, **k: calls.append(1) or evaluate(*a, **k)
        trainer.learner.encode_state = lambda *a, **k: passes.append(1) or encode(*a, **k)
        row = trainer.evaluate_now()
        trainer.close()
        asked.append(len(calls))
        if calls:  # one encoder pass per decision, the trigger's and the decision's together
            assert len(passes) == len(calls)
        return {k: v for k, v in row.items() if k in ("survival", "return", "cost")}

    plain, always = evaluation("plain"), evaluation("always", act_forecast=1e-6)
    never, never_rho = evaluation("never", act_forecast=50.0), evaluation("never-rho", act_rho=4.0)
    assert asked[0] > 0 and asked[1] == asked[0] and asked[2] == asked[3] == 0
    assert always == plain and never == never_rho
    without = base.model_copy(update={"sac": base.sac.model_copy(update={"forecast": False})})
    with pytest.raises(MagridInputError, match=r"eval\.act_forecast"):
        Trainer(
            without.model_copy(update={"eval": held_out.model_copy(update={"act_forecast": 1.0})}),
            tmp_path / "x",
        )
