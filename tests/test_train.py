"""Training end to end on the shipped 14-bus data: determinism, resume, a run as an agent."""

import numpy as np
import pytest
import torch
from grid2op.Runner import Runner

from magrid.agents.policy import load_policy_agent
from magrid.config import EvalConfig, train_config
from magrid.evaluation import evaluate
from magrid.grid.make import make_env
from magrid.training import Trainer, load_run_config


def tiny(method: str = "safety-sac", steps: int = 60, **extra):
    config = train_config(
        grid="ieee14",
        method=method,
        steps=steps,
        seed=3,
        preset="cpu",
        danger_rho=0.0,
        max_episode_steps=40,
        log_every=10,
        checkpoint_every=1000,
        threads=1,
        **extra,
    )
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
    resumed = Trainer(load_run_config(tmp_path / "half"), tmp_path / "half", resume=True)
    assert resumed.counters.step == 33
    resumed.run()
    assert resumed.counters.step == straight.counters.step == 70
    assert torch.equal(params(resumed), params(straight))
    np.testing.assert_array_equal(resumed.buffer.data["joint"], straight.buffer.data["joint"])
    assert resumed.learner.multiplier.value == straight.learner.multiplier.value


def test_run_folder_holds_config_progress_tensorboard_checkpoint(tmp_path):
    trainer = Trainer(tiny(), tmp_path / "run")
    trainer.run()
    files = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"config.yaml", "progress.csv", "tb", "checkpoints"} <= files
    assert load_run_config(tmp_path / "run") == trainer.config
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
    assert results[0][3] == 15
    summary = evaluate(EvalConfig(grid="ieee14", agents=[str(run)], episodes=1, seed=0, max_steps=15))
    assert summary["episodes"][0]["survival_steps"] == 15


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
    assert report["decisions"] == 20  # danger_rho 0: every step is a decision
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
    assert bad.returncode == 2 and "not a trained run folder" in bad.stderr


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
        "0",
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
    resumed = Trainer(load_run_config(run).model_copy(update={"steps": stopped_at + 20}), run, resume=True)
    assert resumed.counters.step == stopped_at
    resumed.run()
    assert resumed.counters.step >= stopped_at + 20


def test_trained_encoder_loads_alone_and_applies_to_another_grid(tmp_path):
    from magrid.marl import SubstationParallelEnv
    from magrid.nn import load_encoder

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
    assert isinstance(magrid.nn.load_encoder(run), magrid.nn.GridEncoder)
    assert magrid.make_gym_env("ieee14", max_steps=5).action_space.n > 1
