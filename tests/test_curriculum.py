"""Harder training episodes (config.curriculum): starts just before danger, failed episodes again by
priority; off by default, and a resumed run with them ends where a straight one ends."""

import numpy as np
import torch

from magrid.config import CurriculumConfig, train_config
from magrid.runs.trainer import Trainer


def config(steps: int, **curriculum):
    base = train_config(
        grid="ieee14", method="sac", steps=steps, seed=1, danger_rho=0.85, max_episode_steps=60,
        log_every=10, checkpoint_every=1000, threads=1, curriculum=CurriculumConfig(**curriculum),
    )  # fmt: skip
    sac = base.sac.model_copy(update={"learning_starts": 5, "batch_size": 8})
    model = base.model.model_copy(update={"hidden": 16, "heads": 2, "layers": 1, "head_hidden": 16})
    return base.model_copy(update={"sac": sac, "model": model})


def test_danger_starts_begin_lead_steps_before_danger(tmp_path):
    lead = 3
    trainer = Trainer(config(400, danger_starts=1.0, lead=lead), tmp_path / "run")
    plain = Trainer(config(400), tmp_path / "plain")
    trainer.run()
    plain.run()
    crossings = {k: v for k, v in trainer.curriculum["crossings"].items() if v[1]}
    assert crossings, "doing nothing never reached the danger threshold: the test grid is too calm"
    env = trainer.env
    for index, (first, steps) in sorted(crossings.items())[:3]:
        step = steps[0]
        start = max(first, step - lead)
        env.reset(options={"episode": index, "start": start})
        assert env.episode_spec.start == start
        # doing nothing from there reaches the danger threshold about when the pass did (a start
        # later in the series fast-forwards it: lines the pass lost earlier are back)
        grid, keep = env.env, env.env.action_space({})
        highest = 0.0
        for _ in range(step - start + 2):
            obs, _, done, _ = grid.step(keep)
            highest = max(highest, float(obs.rho.max()))
            if done:
                break
        assert highest >= 0.85
    # more decisions per grid step than the plain sequence: the point of starting near danger
    assert trainer.counters.decisions / trainer.counters.step > plain.counters.decisions / plain.counters.step


def test_priority_replays_failed_episodes_and_is_off_by_default(tmp_path):
    assert not train_config().curriculum.enabled
    trainer = Trainer(config(600, priority=1.0), tmp_path / "run")
    trainer.run()
    lost = trainer.curriculum["lost"]
    assert all(0 < share <= 1 for share in lost.values())
    # with priority 1 every episode after a failure is a failed one: the in-order index stalls
    assert trainer.curriculum["next"] <= trainer.counters.episodes + 1


def test_resumed_curriculum_run_ends_where_a_straight_run_ends(resumed_beside_straight):
    settings = {"danger_starts": 0.5, "lead": 2, "priority": 0.5}
    straight, resumed = resumed_beside_straight(config(300, **settings), 140)
    resumed.run()
    assert resumed.counters.step == straight.counters.step == 300
    assert resumed.curriculum == straight.curriculum
    np.testing.assert_array_equal(resumed.env.obs.rho, straight.env.obs.rho)
    for a, b in zip(resumed.learner.model.parameters(), straight.learner.model.parameters(), strict=True):
        assert torch.equal(a, b)
