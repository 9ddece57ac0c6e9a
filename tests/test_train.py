"""Training end to end on the shipped 14-bus data: determinism, resume, a run as an agent."""

import shutil

import numpy as np
import pytest
import torch
from grid2op.Runner import Runner

from magrid.config import EvalConfig, train_config
from magrid.errors import MagridInputError
from magrid.evaluation.runner import evaluate
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.runs.policy import load_policy_agent
from magrid.runs.rundir import RunDir
from magrid.runs.trainer import Trainer


def tiny(method: str = "safety-sac", steps: int = 60, **extra):
    settings = {
        "danger_rho": 0.01,  # every step is a decision step
        "max_episode_steps": 40,
        "log_every": 10,
        "checkpoint_every": 1000,
        "threads": 1,
        **extra,
    }
    config = train_config(grid="ieee14", method=method, steps=steps, seed=3, preset="cpu", **settings)
    sac = config.sac.model_copy(update={"learning_starts": 5, "batch_size": 8})
    model = config.model.model_copy(
        update={"hidden": 16, "heads": 2, "layers": 1, "head_hidden": 16, "action_dim": 8}
    )
    return config.model_copy(update={"sac": sac, "model": model})


def params(trainer: Trainer) -> torch.Tensor:
    return torch.cat([p.detach().flatten() for p in trainer.learner.model.parameters()])


@pytest.mark.parametrize("method", ["sac", "safety-sac"])
def test_same_seed_gives_same_actions_and_losses(tmp_path, method):
    a = Trainer(tiny(method), tmp_path / "a")
    b = Trainer(tiny(method), tmp_path / "b")
    row_a, row_b = a.run(), b.run()
    assert row_a["loss/reward_critic"] == row_b["loss/reward_critic"]
    assert row_a["loss/actor"] == row_b["loss/actor"]
    np.testing.assert_array_equal(a.buffer.data["proposals"], b.buffer.data["proposals"])
    assert torch.equal(params(a), params(b))
    assert a.counters.decisions == 60 and a.learner.updates > 0


def test_resumed_run_ends_where_a_straight_run_ends(tmp_path):
    straight = Trainer(tiny(steps=70), tmp_path / "straight")
    straight.run()
    half = Trainer(tiny(steps=70).model_copy(update={"steps": 33}), tmp_path / "half")
    half.run()  # stops mid-episode (episodes are 40 steps) and writes its checkpoint
    (tmp_path / "half" / "config.yaml").write_text((tmp_path / "straight" / "config.yaml").read_text())
    resumed = Trainer(RunDir(tmp_path / "half").config(), tmp_path / "half", resume=True)
    assert resumed.counters.step == 33
    resumed.run()
    assert resumed.counters.step == straight.counters.step == 70
    assert torch.equal(params(resumed), params(straight))
    np.testing.assert_array_equal(resumed.buffer.data["joint"], straight.buffer.data["joint"])
    assert resumed.learner.multiplier.value == straight.learner.multiplier.value


def test_noop_keep_training_stores_the_kept_slots_and_never_runs_them(tmp_path):
    """``noop_configs: keep``: every stored state carries the slots the coordinator maps to keep (legal
    ones, none executed), so the learner counts them as keep."""
    trainer = Trainer(tiny(steps=40, noop_configs="keep"), tmp_path / "keep")
    trainer.run()
    d, n = trainer.buffer.data, trainer.buffer.size
    kept, legal = d["kept_mask"][:n], d["slot_mask"][:n]
    assert kept.any() and not (kept & ~legal).any()  # the reference's own configurations, at least
    joint_slot = trainer.layout.joint_slot
    ran = d["joint"][:n]
    assert not any(kept[i, joint_slot[j - 1]] for i, j in enumerate(ran) if j > 0)  # kept never runs
    masked = Trainer(tiny(steps=40), tmp_path / "mask")
    masked.run()
    assert not masked.buffer.data["kept_mask"].any()  # the default mode has none
    trainer.close()
    masked.close()


def test_run_folder_holds_config_progress_tensorboard_checkpoint(tmp_path):
    trainer = Trainer(tiny(), tmp_path / "run")
    trainer.run()
    files = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"config.yaml", "progress.csv", "tb", "checkpoints"} <= files
    assert RunDir(tmp_path / "run").config() == trainer.config
    header = (tmp_path / "run" / "progress.csv").read_text().splitlines()[0]
    assert "Metrics/EpCost" in header and "Metrics/LagrangeMultiplier" in header and "loss/actor" in header
    assert any((tmp_path / "run" / "tb").iterdir())


def test_trained_run_is_an_agent_for_runner_and_evaluate(tmp_path):
    run = tmp_path / "run"
    Trainer(tiny(), run).run()
    env = make_env("ieee14")
    agent = load_policy_agent(run, env)
    runner = Runner(**env.get_params_for_runner(), agentClass=None, agentInstance=agent)
    results = runner.run(nb_episode=1, max_iter=15, env_seeds=[0], agent_seeds=[0])
    # an agent trained for 60 steps acts at every step (danger 0.01) and may split the grid into a game
    # over before step 15 (it did, once configurations equal to the current topology were masked):
    # what is tested is that both runners play it, and that its evaluation repeats exactly
    assert 1 <= results[0][3] <= 15
    # acting options override the run's own settings, never what it learned
    from magrid.runs.policy import PolicyOptions

    options = PolicyOptions(
        act_rho=0.7,
        shield=4,
        shield_act_rho=0.9,
        shield_screen=2,
        shield_unsafe=32,
        shield_choice="safety",
        shield_cost="metric",
    )
    shielded = load_policy_agent(run, env, options)
    grid_danger = resolve_grid("ieee14").danger_rho  # the shield's trigger where the run sets none
    assert (agent.danger_rho, agent.shield.k, agent.shield.act_rho, agent.shield_screen) == (
        0.01,
        0,
        grid_danger,
        0,
    )
    assert (agent.shield_unsafe, agent.shield.choice, shielded.shield.choice) == (0, "loading", "safety")
    assert (agent.shield.cost, shielded.shield.cost) == ("paper", "metric")
    assert (shielded.danger_rho, shielded.shield.k, shielded.shield.act_rho, shielded.shield_screen) == (
        0.7,
        4,
        0.9,
        2,
    )
    assert shielded.shield_unsafe == 32
    # an evaluation on the training windows says so (a setting chosen there is not a final number)
    on_train = evaluate(EvalConfig(grid="ieee14", agents=[str(run)], episodes=2, max_steps=5, split="train"))
    assert on_train["split"] == "train" and on_train["policy"]["act_rho"] is None
    # and how the run acted where the options left it its own: its danger threshold, gate and no shield
    acted = on_train["acted"][str(run)]
    assert (acted["act_rho"], acted["gate"], acted["shield"]) == (0.01, "reward", 0)
    assert [e["scenario"] for e in on_train["episodes"]] == ["0000@0", "0001@0"]
    config = EvalConfig(grid="ieee14", agents=[str(run)], episodes=1, seed=0, max_steps=15)
    first, again = evaluate(config), evaluate(config)
    assert 1 <= first["episodes"][0]["survival_steps"] <= 15
    assert first["episodes"][0]["survival_steps"] == again["episodes"][0]["survival_steps"]
    assert first["episodes"][0]["reward"] == again["episodes"][0]["reward"]


def test_shielded_training_ranks_the_policys_own_evaluation_and_is_repeatable(tmp_path):
    """shield = K > 0 in training: the shield decides from the evaluation the proposals came from (one
    encoder pass a decision), its decisions are stored as its own, and a seed repeats the run."""
    from magrid.algos.replay import SOURCES

    config = tiny(steps=40, shield=4, shield_act_rho=0.01)  # keep is never safe: the shield ranks always
    a = Trainer(config, tmp_path / "a")
    passes = []
    encode = a.learner.encode_state
    a.learner.encode_state = lambda *args: passes.append(1) or encode(*args)
    a.run()
    policy_decisions = int((a.buffer.data["source"][: a.buffer.size] == SOURCES.index("shield")).sum())
    assert policy_decisions == a.counters.decisions - 5  # every decision after learning_starts
    assert len(passes) == policy_decisions
    b = Trainer(config, tmp_path / "b")
    b.run()
    np.testing.assert_array_equal(a.buffer.data["joint"], b.buffer.data["joint"])
    assert torch.equal(params(a), params(b))
    a.close()
    b.close()


def test_lagrangian_gate_lets_the_safety_critic_veto_a_change_and_the_actor_gate_ignores_critics(tmp_path):
    """gate=lagrangian: a change the reward critic prefers to keep does not run when lambda_c Q_c
    makes it worse than keep; gate=actor: the actors' preference runs whatever the critics say;
    gate_margin: the reward critic's preference (1 over keep) runs under a margin of 0.5, not of 1
    (the values are set by hand: the gates' arithmetic is what is tested)."""
    import numpy as np

    from magrid.runs.policy import PolicyOptions

    run = tmp_path / "run"
    Trainer(tiny(steps=20), run).run()
    env = make_env("ieee14")
    obs = env.reset(seed=0)
    chosen = {}
    for gate, margin in (
        ("reward", 0.0),
        ("lagrangian", 0.0),
        ("actor", 0.0),
        ("reward", 0.5),
        ("reward", 1.0),
    ):
        agent = load_policy_agent(run, env, PolicyOptions(gate=gate, gate_margin=margin))
        layout, sets = agent.layout, agent.action_sets
        sub = next(s for s in layout.sub_ids if sets.legal_mask(obs, s)[1:].any())
        index = 1 + int(np.flatnonzero(sets.legal_mask(obs, sub)[1:])[0])
        log_pi = np.full(int(layout.slot_offsets[-1] + layout.sizes[-1]), -1e3)
        log_pi[layout.slot_offsets] = 0.0  # every agent keeps ...
        start = int(layout.slot_offsets[layout.sub_ids.index(sub)])
        log_pi[start] = -1e3
        log_pi[start + index] = 0.0  # ... but this one, which proposes a legal change
        joint = layout.joint_of(sub, index)
        q, qc = np.zeros(len(layout.joint_actions) + 1), np.zeros(len(layout.joint_actions) + 1)
        q[joint], qc[joint] = 1.0, 1.0  # the reward critic prefers it; the safety critic fears it
        agent.learner.multiplier.value = 2.0  # Q - lambda Qc: 1 - 2 < 0 = keep's
        agent.learner.evaluate_encoded = lambda *_, values=(log_pi, q, qc): values
        action = agent.act(obs, 0.0)
        assert agent.last_proposals[sub] == index  # the policy proposed the change either way
        chosen[gate, margin] = action.as_dict() != {}  # did it run?
    assert chosen == {
        ("reward", 0.0): True,
        ("lagrangian", 0.0): False,
        ("actor", 0.0): True,
        ("reward", 0.5): True,
        ("reward", 1.0): False,
    }


def test_safe_reconnect_false_leaves_a_disconnected_line_out_of_danger(tmp_path, monkeypatch):
    """Out of danger a trained run reconnects a line whose cooldown is over (the experts' safe mode);
    with ``safe_reconnect=False`` it leaves it out and does nothing.  A run records the safe mode it
    trained with (its grid's ``reconnect`` unless set) and acts so by default; a run from before the
    option (no value recorded) trained reconnecting, and resumes and acts so whatever its grid says now."""
    import yaml

    from magrid.config import known_grids
    from magrid.marl.parallel_env import SubstationParallelEnv
    from magrid.runs.policy import PolicyOptions

    runs = {}
    for trained in (None, False):
        runs[trained] = tmp_path / f"run-{trained}"
        trainer = Trainer(tiny(steps=20, safe_reconnect=trained), runs[trained])
        assert trainer.env.reconnect is (trained is None)  # ieee14 reconnects: GridConfig.reconnect
        trainer.run()
    recorded = {t: yaml.safe_load((r / "config.yaml").read_text())["safe_reconnect"] for t, r in runs.items()}
    assert recorded == {None: True, False: False}
    old = tmp_path / "run-old"  # as a run trained before the option: config.yaml without it
    shutil.copytree(runs[None], old)
    config = yaml.safe_load((old / "config.yaml").read_text())
    del config["safe_reconnect"]
    (old / "config.yaml").write_text(yaml.safe_dump(config))

    env = make_env("ieee14")
    env.reset(seed=0)
    obs, *_ = env.step(env.action_space({"set_line_status": [(3, -1)]}))
    while int(obs.time_before_cooldown_line[3]) > 0:
        obs, *_ = env.step(env.action_space({}))
    assert not obs.line_status[3] and float(obs.rho.max()) < 1.99

    def reconnects(run, reconnect: bool | None) -> bool:
        agent = load_policy_agent(run, env, PolicyOptions(act_rho=1.99, safe_reconnect=reconnect))
        ran = agent.act(obs, 0.0).as_dict()
        assert ran in ({}, {"set_line_status": ran.get("set_line_status")})
        return list(ran.get("set_line_status", {}).get("connected_id", [])) == [3]

    assert reconnects(runs[None], True) and not reconnects(runs[None], False)
    assert reconnects(runs[None], None) and not reconnects(runs[False], None)
    assert reconnects(runs[False], True)  # the option overrides the run's own

    # now the grid decides to leave cut lines out (as an unknown network's first use may)
    grid = known_grids()["ieee14"].model_copy(update={"reconnect": False})
    monkeypatch.setitem(known_grids(), "ieee14", grid)
    assert SubstationParallelEnv("ieee14").reconnect is False
    fresh = Trainer(tiny(steps=20), tmp_path / "fresh")  # a new run takes the grid's, and records it
    assert fresh.config.safe_reconnect is False and fresh.env.reconnect is False
    assert not bool(fresh.env._safe_mode(obs).as_dict())
    resumed = Trainer(tiny(steps=30), old, resume=True)  # the old run resumes as it trained: reconnecting
    assert resumed.config.safe_reconnect is True and resumed.env.reconnect is True
    assert bool(resumed.env._safe_mode(obs).as_dict())
    assert reconnects(old, None)
    with pytest.raises(
        MagridInputError, match=r"settings differ from the run's config\.yaml: safe_reconnect"
    ):
        Trainer(tiny(steps=30, safe_reconnect=False), old, resume=True)


def test_inspect_policy_reports_every_agent_and_a_state(tmp_path):
    import json
    import subprocess
    import sys

    run = tmp_path / "run"
    Trainer(tiny(), run).run()
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "magrid.cli",
            "inspect-policy",
            str(run),
            "--sub",
            "1",
            "--state",
            "0",
            "--max-steps",
            "20",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads((run / "inspect" / "policy.json").read_text())
    assert 1 <= report["decisions"] <= 20  # danger 0.01: every step it survives is a decision
    assert {r["sub"] for r in report["agents"]} == set(Trainer(tiny(), tmp_path / "again").layout.sub_ids)
    assert len(report["state"]["proposals"]) == len(report["agents"])
    assert sum(p["ran"] for p in report["state"]["proposals"]) <= 1
    assert (run / "inspect" / "activity.png").stat().st_size > 10_000 and (
        run / "inspect" / "sub_1.png"
    ).exists()
    bad = subprocess.run(
        [sys.executable, "-m", "magrid.cli", "inspect-policy", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert bad.returncode == 2 and "not a magrid run folder" in bad.stderr


def test_ctrl_c_writes_a_checkpoint_and_resume_continues(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "runs"
    cmd = [
        sys.executable,
        "-m",
        "magrid.cli",
        "train",
        "--env",
        "ieee14",
        "--method",
        "sac",
        "--steps",
        "100000",
        "--seed",
        "1",
        "--danger-rho",
        "0.01",
        "--max-episode-steps",
        "50",
        "--threads",
        "1",
        "--out",
        str(out),
    ]
    log = (tmp_path / "train.log").open("w")  # a file, not a pipe: a full pipe would block the child
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 300
    progress = None
    while time.time() < deadline:
        found = list(out.glob("sac-ieee14/seed-1-*/progress.csv"))
        if found and len(found[0].read_text().splitlines()) >= 3:
            progress = found[0]
            break
        time.sleep(1)
    assert progress is not None, "training did not start"
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=300)
    log.close()
    output = (tmp_path / "train.log").read_text()
    assert proc.returncode == 130, output
    assert "Traceback" not in output
    run = progress.parent
    state = torch.load(run / "checkpoints" / "last.pt", weights_only=False)
    stopped_at = state["counters"]["step"]
    assert stopped_at >= 100
    resumed = Trainer(RunDir(run).config().model_copy(update={"steps": stopped_at + 20}), run, resume=True)
    assert resumed.counters.step == stopped_at
    resumed.run()
    assert resumed.counters.step >= stopped_at + 20


def test_trained_encoder_loads_alone_and_applies_to_another_grid(tmp_path):
    from magrid.marl import SubstationParallelEnv
    from magrid.runs.rundir import load_encoder

    run = tmp_path / "run"
    trainer = Trainer(tiny(steps=20), run)
    trainer.run()
    encoder = load_encoder(run)
    for key, value in encoder.state_dict().items():
        assert torch.equal(value, trainer.learner.model.encoder.state_dict()[key])
    other = SubstationParallelEnv("ieee36", split="eval", skip_safe_steps=False)
    other.reset(seed=0)
    g = other.graph
    h, pooled = encoder(torch.from_numpy(g.x), torch.from_numpy(g.edge_index), torch.from_numpy(g.edge_attr))
    assert h.shape == (36, encoder.out_dim) and pooled.shape == (1, 2 * encoder.out_dim)
    assert torch.isfinite(h).all()
    other.close()


def test_python_api_mirrors_the_cli(tmp_path):
    import magrid

    run = magrid.train(tiny(steps=20), out=tmp_path)
    summary = magrid.evaluate(
        magrid.EvalConfig(grid="ieee14", agents=["do-nothing", str(run)], episodes=1, max_steps=10)
    )
    assert set(summary["results"]) == {"do-nothing", str(run)}
    assert isinstance(magrid.load_encoder(run), magrid.nn.GridEncoder)
    assert magrid.make_gym_env("ieee14", max_steps=5).action_space.n > 1


# -- exact resume at every stopping point ---------------------------------------------------------------
def same(a, b, where: str = "state") -> None:
    """Deep equality of two checkpoint states: tensors, arrays, NaN losses, RNG tuples."""
    if isinstance(a, dict):
        assert set(a) == set(b), f"{where}: keys {set(a) ^ set(b)}"
        for key in a:
            if key != "latency":  # the LLM's wall-clock seconds
                same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{where}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b), f"{where} differs"
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def stop_when(trainer: Trainer, target: object, name: str, when) -> None:
    """Send this process a real SIGINT from inside ``target.name`` when ``when(trainer)`` holds.

    The signal lands in the middle of a decision step (proposals drawn, the grid stepping, the
    learner updating, an episode resetting or a refinement round running), where a real Ctrl-C does.
    The target's class is swapped for a subclass rather than the method set on the instance: a
    twin forked from the environment copies its instance attributes, and a wrapped ``step`` carried
    into a twin would step the live environment instead of the twin.
    """
    import signal

    original = getattr(type(target), name)

    def wrapped(self, *args, **kwargs):
        if self is target and when(trainer):
            signal.raise_signal(signal.SIGINT)
        return original(self, *args, **kwargs)

    target.__class__ = type(f"Stopping{type(target).__name__}", (type(target),), {name: wrapped})


def run_in_pieces(config, folder, stops) -> Trainer:
    """Run ``config`` stopped by each of ``stops`` (Ctrl-C), resuming after each; the last piece ends."""
    trainer = Trainer(config, folder)
    for attach in stops:
        attach(trainer)
        with pytest.raises(KeyboardInterrupt):
            trainer.run()
        trainer.close()
        trainer = Trainer(RunDir(folder).config(), folder, resume=True)
    trainer.run()
    trainer.final = trainer.state_dict()  # now: the global RNGs are the process's, shared by trainers
    return trainer


def assert_same_run(resumed: Trainer, straight: Trainer) -> None:
    same(resumed.final, straight.final)
    assert resumed.counters.step == straight.config.steps  # honoured exactly
    np.testing.assert_array_equal(resumed.env.obs.rho, straight.env.obs.rho)
    assert resumed.env.obs.current_step == straight.env.obs.current_step

    def rows(trainer):
        text = (trainer.run_dir / "progress.csv").read_text().splitlines()
        return [
            ",".join(v for k, v in zip(text[0].split(","), r.split(","), strict=True) if k != "steps_per_s")
            for r in text
        ]

    assert rows(resumed) == rows(straight)


def test_resume_is_exact_wherever_ctrl_c_lands(tmp_path):
    # danger 0.8 on ieee14: decision steps of one and of several grid steps, game overs and truncations
    config = tiny(steps=120, danger_rho=0.8)
    # dropout draws from torch's global RNG in every update: its state must be carried too
    config = config.model_copy(update={"model": config.model.model_copy(update={"dropout": 0.1})})
    straight = Trainer(config, tmp_path / "straight")
    straight.run()
    straight.final = straight.state_dict()
    assert straight.learner.updates > 0 and straight.counters.episodes >= 2
    need = max(config.sac.learning_starts + 1, config.sac.batch_size)
    stops = [
        # before learning starts, with the grid mid-step (the proposals are drawn already)
        lambda t: stop_when(t, t.env, "step", lambda t: t.counters.decisions == 2),
        # after learning starts, in the middle of a gradient update
        lambda t: stop_when(t, t.learner, "update", lambda t: t.counters.decisions == need + 3),
        # at the next episode's end, while the following one resets
        lambda t: stop_when(t, t.env, "reset", lambda t: True),
        # mid-episode again, later
        lambda t: stop_when(t, t.env, "step", lambda t: t.counters.episode_decisions == 3),
    ]
    resumed = run_in_pieces(config, tmp_path / "pieces", stops)
    assert_same_run(resumed, straight)


def test_resume_is_exact_with_a_refiner_pool_and_mid_round(tmp_path, monkeypatch):
    # pgrl refines without an LLM; r_thr 1 pools every transition, so the pool is never empty
    config = tiny(steps=90, method="pgrl", danger_rho=0.8)
    refine = config.refine.model_copy(
        update={"every": 6, "r_thr": 1.0, "per_round": 2, "tries": 1, "pool_size": 5}
    )
    config = config.model_copy(update={"refine": refine})
    straight = Trainer(config, tmp_path / "straight")
    straight.run()
    straight.final = straight.state_dict()
    assert straight.refiner.stats["rounds"] >= 3 and straight.refiner.stats["examined"] >= 4
    stops = [
        # before the first round, with states in the pool
        lambda t: stop_when(t, t.env, "step", lambda t: t.counters.decisions == 4),
        # during a round, after its first transition: the rest is finished on resume
        lambda t: stop_when(t, t.refiner, "refine", lambda t: t.refiner.stats["rounds"] == 2),
        # just after an episode's end: the pool holds states of the finished episode (replayed)
        lambda t: stop_when(
            t, t.env, "step", lambda t: t.counters.episodes >= 1 and t.counters.episode_decisions == 1
        ),
    ]
    replays = []  # (the resume, the episode replayed): each episode once per resume
    replay = Trainer._replay

    def counted(self, log, fork_at=frozenset()):
        replays.append((self.counters.step, (log["base_seed"], log["index"], log.get("start"))))
        return replay(self, log, fork_at)

    monkeypatch.setattr(Trainer, "_replay", counted)
    resumed = run_in_pieces(config, tmp_path / "pieces", stops)
    assert_same_run(resumed, straight)
    assert len({resume for resume, _ in replays}) == len(stops) and len(set(replays)) == len(replays)

    def tries(trainer):  # the audit of every try, wall-clock fields aside
        import json

        lines = (trainer.run_dir / "refinements.jsonl").read_text().splitlines()
        return [
            {k: v for k, v in json.loads(line).items() if k not in ("seconds", "latency_s")} for line in lines
        ]

    assert tries(resumed) == tries(straight)


def test_a_budget_that_cuts_a_safe_stretch_resumes_exactly(tmp_path):
    # danger 0.8: decision steps of several grid steps; pgrl pools every transition, so the cut
    # decision's twin (its s_t, forked for the refiner) must be rebuilt on resume too
    config = tiny(steps=150, method="pgrl", danger_rho=0.8, max_episode_steps=None)
    refine = config.refine.model_copy(update={"every": 6, "r_thr": 1.0, "per_round": 2, "tries": 1})
    config = config.model_copy(update={"refine": refine})
    straight = Trainer(config, tmp_path / "straight")
    straight.run()
    straight.final = straight.state_dict()
    half = Trainer(config.model_copy(update={"steps": 47}), tmp_path / "half")
    half.run()
    # the budget ends inside a stretch: that decision is pending, stored nowhere yet
    assert half.counters.step == 47 and half._pending is not None and half._pending.refine
    assert half.state_dict()["pending"] is not None
    half.close()
    (tmp_path / "half" / "config.yaml").write_text((tmp_path / "straight" / "config.yaml").read_text())
    resumed = Trainer(RunDir(tmp_path / "half").config(), tmp_path / "half", resume=True)
    assert resumed._pending is not None and resumed._pending.twin is not None
    resumed.run()
    same(resumed.state_dict(), straight.final)
    np.testing.assert_array_equal(resumed.env.obs.rho, straight.env.obs.rho)


def test_a_run_in_a_pool_worker_whose_parent_is_gone_checkpoints_and_stops(tmp_path, monkeypatch):
    import magrid.runs.trainer as trainer_module
    from magrid.io import load_checkpoint

    trainer = Trainer(tiny(steps=60), tmp_path / "run")
    decisions = {"n": 0}
    step_once = trainer.step_once

    def counted():
        decisions["n"] += 1
        return step_once()

    trainer.step_once = counted
    monkeypatch.setattr(trainer_module, "orphaned", lambda: decisions["n"] >= 7)
    with pytest.raises(KeyboardInterrupt):
        trainer.run()
    assert trainer.checkpoint_on_stop and trainer.counters.decisions == 7  # stopped between decision steps
    saved = load_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt", "the stopped run")
    assert saved["counters"]["decisions"] == 7
    trainer.close()


def test_steps_are_honoured_exactly_and_a_run_too_short_says_it_trained_nothing(tmp_path, caplog):
    import json

    # danger 0.8: decision steps span several grid steps, so the last one is cut at the budget
    long = Trainer(tiny(steps=150, danger_rho=0.8, max_episode_steps=None), tmp_path / "long")
    long.run()
    assert long.counters.step == 150 and long.counters.decisions < 150
    short = Trainer(tiny(steps=6, danger_rho=0.8), tmp_path / "short")
    assert any("will train nothing" in note for note in short.start_notes())
    with caplog.at_level("WARNING", logger="magrid.runs.trainer"):
        short.run()
    assert short.counters.step == 6 and short.learner.updates == 0
    assert any("trained nothing" in r.getMessage() for r in caplog.records)
    summary = json.loads((tmp_path / "short" / "summary.json").read_text())
    assert summary["trained"] is False and summary["updates"] == 0 and summary["finished"] is True
    assert any("trained nothing" in w for w in summary["warnings"])
    assert json.loads((tmp_path / "long" / "summary.json").read_text())["trained"] is True
    pgrl = Trainer(tiny(steps=6, method="pgrl"), tmp_path / "pgrl")  # the first round is at decision 200
    assert any("will refine nothing" in note for note in pgrl.start_notes())
    pgrl.run()
    assert json.loads((tmp_path / "pgrl" / "summary.json").read_text())["refinement_rounds"] == 0


def test_evaluation_during_training_keeps_the_best_and_changes_nothing_learned(tmp_path):
    import csv

    from magrid.runs.rundir import RunDir

    plain = Trainer(tiny(steps=60, eval={"every": 0}), tmp_path / "plain")
    plain.run()
    evaluated = Trainer(tiny(steps=60, eval={"every": 20, "episodes": 1, "max_steps": 12}), tmp_path / "eval")
    evaluated.run()
    same(evaluated.learner.state_dict(), plain.learner.state_dict())
    same(evaluated.buffer.state_dict(), plain.buffer.state_dict())
    assert [e["step"] for e in evaluated.evaluations] == [20, 40, 60]
    # the default split plays training windows: ieee14's training split is its first two chronics
    assert evaluated.config.eval.split == "validation" and set(evaluated.validation_episodes) <= {0, 1}
    rows = list(csv.DictReader((tmp_path / "eval" / "evaluations.csv").open()))
    assert [float(r["step"]) for r in rows] == [20, 40, 60]
    assert all(0 < float(r["survival"]) <= 12 for r in rows)
    progress = list(csv.DictReader((tmp_path / "eval" / "progress.csv").open()))
    assert float(progress[-1]["eval/survival"]) == evaluated.evaluations[-1]["survival"]
    best = torch.load(RunDir(tmp_path / "eval").checkpoint("best"), weights_only=False)
    assert (best["eval"]["survival"], best["eval"]["return"]) == max(
        (e["survival"], e["return"]) for e in evaluated.evaluations
    )
    with pytest.raises(MagridInputError, match=r"no best\.pt"):
        RunDir(tmp_path / "plain").checkpoint("best")
    # a run is loaded from its best checkpoint where asked (evaluate / inspect-policy / export --checkpoint)
    from magrid.runs.policy import load_learner

    _, learner = load_learner(tmp_path / "eval", evaluated.env.env, checkpoint="best")
    same(learner.state_dict()["model"], best["learner"]["model"])
    with pytest.raises(MagridInputError, match=r"no best\.pt"):
        load_learner(tmp_path / "plain", plain.env.env, checkpoint="best")


def test_validation_windows_are_the_training_windows_doing_nothing_plays_worst():
    from magrid.marl.parallel_env import SubstationParallelEnv
    from magrid.runs.trainer import hardest_windows

    config = train_config(grid="ieee36", method="safety-sac", steps=10, seed=0, preset="cpu", danger_rho=0.85)
    env = SubstationParallelEnv.from_config(config, "validation")
    assert env.split == "train" and not env.grid.augment.enabled and env.split_size == 7
    chosen = hardest_windows(env, 2, 3, seed=1000)  # 3 of the 7 windows screened: 0, 3 and 6
    passes = {i: env.do_nothing_pass(i, 1000) for i in (0, 3, 6)}
    others = [i for i in passes if i not in chosen]
    assert len(chosen) == 2 and set(chosen) <= set(passes)
    assert max(passes[i].survived for i in chosen) <= min(passes[i].survived for i in others)
    assert passes[chosen[0]].survived < 864  # window 3 with seed 1000: doing nothing loses the grid
    assert hardest_windows(env, 5, 2, seed=1000) == sorted(  # fewer windows than asked: all screened
        [0, 6], key=lambda i: (passes[i].survived, -passes[i].danger_steps, i)
    )
    env.close()


def test_thread_count_is_recorded_and_checked_on_resume(tmp_path):
    run = tmp_path / "run"
    Trainer(tiny(steps=10), run).run()
    assert RunDir(run).config().threads == 1
    with pytest.raises(MagridInputError, match="trains with 1 torch threads, not 2"):
        Trainer(RunDir(run).config().model_copy(update={"threads": 2}), run, resume=True)
    Trainer(RunDir(run).config().model_copy(update={"steps": 20}), run, resume=True)  # steps may grow


def test_compare_gives_the_same_numbers_with_one_and_two_workers(tmp_path):
    import json

    from magrid.experiments.runner import compare

    settings = {
        "references": [],
        "episodes": 1,
        "eval_max_steps": 30,
        "danger_rho": 0.8,
        "overrides": {"sac.learning_starts": 5, "sac.batch_size": 8, "model.hidden": 16, "model.heads": 2},
    }
    numbers, learners = [], []
    for workers in (1, 2):
        out = compare(
            "ieee14", ["sac"], seeds=1, steps=120, out=tmp_path / f"w{workers}", workers=workers, **settings
        )
        result = json.loads((out / "eval" / "sac" / "seed-0" / "results.json").read_text())
        episodes = next(iter(result["results"].values()))["episodes"]
        keys = (
            "survival_steps",
            "reward",
            "overload_rate",
            "voltage_violation_rate",
            "safety_cost",
            "game_over",
        )
        numbers.append([{k: e[k] for k in keys} for e in episodes])  # decision times are wall clock
        run = out / "runs" / "sac" / "seed-0"
        assert RunDir(run).config().threads == 1  # the preset's, whatever the workers
        learners.append(torch.load(run / "checkpoints" / "last.pt", weights_only=False)["learner"])
    assert numbers[0] == numbers[1]
    same(learners[0], learners[1])


def test_evaluation_during_training_decides_as_magrid_evaluate_with_the_same_gate(tmp_path):
    survival = {}
    for gate in ("reward", "actor"):
        evaluation = {"every": 60, "episodes": 2, "max_steps": 30, "split": "eval", "seed": 0, "gate": gate}
        trainer = Trainer(tiny(steps=60, eval=evaluation), tmp_path / gate)
        trainer.run()
        trainer.close()
        survival[gate] = trainer.evaluations[-1]["survival"]
        # magrid evaluate plays the run with the gate it trained with, unless told one (then that one)
        for told in (None, gate):
            played = {"grid": "ieee14", "episodes": 2, "seed": 0, "max_steps": 30, "gate": told}
            agent = evaluate(EvalConfig(agents=[str(tmp_path / gate)], **played))
            assert survival[gate] == np.mean([e["survival_steps"] for e in agent["episodes"]])
    assert survival["reward"] != survival["actor"]  # the gate decided (this seed: 4 steps against 1)


def test_a_training_configs_augmentation_reaches_its_episodes_and_its_validation_its_own():
    """TrainConfig.augment perturbs the training episodes (it was accepted and ignored before);
    eval.augment, the validation windows; held-out episodes are never perturbed."""
    import numpy as np

    from magrid.config import AugmentConfig
    from magrid.marl.parallel_env import SubstationParallelEnv

    aug = AugmentConfig(enabled=True, scale=1.05, scale_jitter=0.05, noise=0.02)
    plain = tiny()
    config = plain.model_copy(update={"augment": aug, "eval": plain.eval.model_copy(update={"augment": aug})})

    def first_loads(cfg, split):
        env = SubstationParallelEnv.from_config(cfg, split)
        env.reset(seed=0)
        env.step({})
        loads = np.asarray(env.obs.load_p).copy()
        env.close()
        return loads, env.grid.augment.enabled

    for split in ("train", "validation"):
        (before, was), (after, now) = first_loads(plain, split), first_loads(config, split)
        assert not was and now and not np.allclose(before, after)
    only_training = plain.model_copy(update={"augment": aug})
    assert not first_loads(only_training, "validation")[1]  # validation keeps the windows as they are
    (held_out, _), (held_out_aug, _) = first_loads(plain, "eval"), first_loads(config, "eval")
    np.testing.assert_array_equal(held_out, held_out_aug)


def test_a_resume_refuses_evaluations_unlike_the_ones_best_pt_was_chosen_on(tmp_path):
    """Only eval.every may change on resume: other episodes, perturbations or triggers would make the
    evaluations incomparable with the best so far."""
    from magrid.config import AugmentConfig

    run = tmp_path / "run"
    config = tiny(steps=20)
    Trainer(config, run).run()
    longer = config.model_copy(update={"steps": 30})
    Trainer(longer.model_copy(update={"eval": config.eval.model_copy(update={"every": 5})}), run, resume=True)
    perturbed = config.eval.model_copy(update={"augment": AugmentConfig(enabled=True, noise=0.02)})
    with pytest.raises(MagridInputError, match=r"eval\.augment differ"):
        Trainer(longer.model_copy(update={"eval": perturbed}), run, resume=True)
    with pytest.raises(ValueError, match="validation windows only"):
        config.eval.model_copy(update={"split": "eval"}).model_validate(
            {**perturbed.model_dump(), "split": "eval"}
        )
