"""Teacher data: the fast expert's episodes on disk, resumed, loaded as expert transitions, taught."""

from __future__ import annotations

import numpy as np
import pytest

from magrid.algos.replay import SOURCES
from magrid.config import TeacherConfig, train_config
from magrid.errors import MagridInputError
from magrid.runs.teacher import RollIn, episode_path, imitation_targets, load_card, teach
from magrid.runs.trainer import Trainer


@pytest.fixture(scope="module")
def config():
    # a low danger threshold and short episodes: the expert decides often, the test stays quick
    return train_config(grid="ieee14", danger_rho=0.6, max_episode_steps=120, sac={"batch_size": 8})


@pytest.fixture(scope="module")
def teacher(config, tmp_path_factory):
    folder = tmp_path_factory.mktemp("teacher")
    teach(config, folder, episodes=2, seed=1000)
    return folder


def taught(config, teacher, steps: int, pretrain_updates: int, **sac):
    """``config`` starting from ``teacher``: ``pretrain_updates`` updates, behaviour cloning on, ``sac``
    overrides."""
    return config.model_copy(
        update={
            "steps": steps,
            "teacher": config.teacher.model_copy(
                update={"path": str(teacher), "pretrain_updates": pretrain_updates}
            ),
            "sac": config.sac.model_copy(update={"bc_weight": 1.0, **sac}),
        }
    )


def test_teacher_dataset_has_a_card_and_episodes_of_expert_decisions(teacher):
    card = load_card(teacher)
    assert card["grid"] == "ieee14" and card["episodes"] == 2 and card["danger_rho"] == 0.6
    with np.load(episode_path(teacher, 0)) as data:
        assert len(data["joint"]) > 0 and data["x"].dtype == np.float16
        # the expert changes the topology only where its simulation beats keep's
        changed = data["joint"] > 0
        assert (data["expert_max_rho"][changed] < data["keep_max_rho"][changed]).all()
    assert card["transitions"] == sum(len(np.load(episode_path(teacher, i))["joint"]) for i in range(2))
    # the code that made it: the same command on other code may give other data
    assert {"git_commit", "command", "magrid_version"} <= set(card["provenance"])


def test_teacher_data_teaches_only_runs_of_the_safe_mode_it_played(config, teacher, tmp_path):
    """The card records its safe mode (the grid's, ieee14's reconnects); a run that leaves cut lines
    out is refused that data with the two ways out, and a card from before the option counts as
    reconnecting (every safe mode then did)."""
    import yaml

    from magrid.runs.teacher import CARD, check_teacher

    card = load_card(teacher)
    assert card["safe_reconnect"] is True
    assert check_teacher(teacher, config)["episodes"] == 2
    out = config.model_copy(update={"safe_reconnect": False})
    with pytest.raises(
        MagridInputError, match="played with safe mode reconnecting lines, this run's leaving"
    ):
        check_teacher(teacher, out)
    old = tmp_path / "old"
    old.mkdir()
    (old / CARD).write_text(yaml.safe_dump({k: v for k, v in card.items() if k != "safe_reconnect"}))
    assert check_teacher(old, config)["episodes"] == 2
    with pytest.raises(MagridInputError, match="--set safe_reconnect=true"):
        check_teacher(old, out)


def test_all_candidates_records_every_legal_configuration_and_leaves_the_expert_alone(
    config, teacher, tmp_path
):
    """``--all-candidates``: each decision also holds every legal joint action's simulated max loading
    (keep first, NaN exactly where the masks refuse, the expert's choice at its own simulated value),
    and the episodes are the plain teacher's, field for field."""
    from magrid.marl.parallel_env import SubstationParallelEnv
    from magrid.nn.heads import ActionLayout
    from magrid.runs.teacher import CANDIDATE_FIELD

    folder = teach(config, tmp_path / "all", episodes=2, seed=1000, all_candidates=True)
    assert load_card(folder)["all_candidates"] is True and load_card(teacher)["all_candidates"] is False
    layout = ActionLayout.from_action_sets(SubstationParallelEnv.from_config(config).action_sets)
    for index in range(2):
        with np.load(episode_path(folder, index)) as data, np.load(episode_path(teacher, index)) as plain:
            for key in plain.files:
                np.testing.assert_array_equal(data[key], plain[key], err_msg=key)
            loadings = data[CANDIDATE_FIELD]
            assert loadings.shape == (len(data["joint"]), layout.n_joint)
            np.testing.assert_array_equal(loadings[:, 0], data["keep_max_rho"].astype(np.float32))
            legal = data["slot_mask"].astype(bool)[:, layout.joint_slot]
            np.testing.assert_array_equal(np.isnan(loadings[:, 1:]), ~legal)
            rows = np.flatnonzero(data["expert_joint"] > 0)
            assert len(rows) > 0
            np.testing.assert_allclose(
                loadings[rows, data["expert_joint"][rows]], data["expert_max_rho"][rows], rtol=1e-6
            )
    with pytest.raises(MagridInputError, match="other settings"):  # a resume keeps the recording
        teach(config, folder, episodes=3, seed=1000)


def test_teach_resumes_without_replaying_finished_episodes(config, teacher, monkeypatch):
    before = episode_path(teacher, 0).stat().st_mtime_ns
    teach(config, teacher, episodes=3, seed=1000)
    assert episode_path(teacher, 0).stat().st_mtime_ns == before
    assert load_card(teacher)["episodes"] == 3
    # a rerun that plays nothing keeps the provenance of the code that played the episodes
    played_by = load_card(teacher)["provenance"]
    monkeypatch.setattr("magrid.runs.teacher.provenance", lambda: {"git_commit": "other code"})
    teach(config, teacher, episodes=3, seed=1000)
    assert load_card(teacher)["provenance"] == played_by
    with pytest.raises(MagridInputError, match="other settings"):
        teach(config, teacher, episodes=3, seed=7)


def test_teacher_fills_the_buffer_with_expert_transitions_and_pretrains(config, teacher, tmp_path):
    trainer = Trainer(taught(config, teacher, steps=50, pretrain_updates=5), tmp_path / "run")
    n = load_card(teacher)["transitions"]
    sources = trainer.buffer.data["source"][: len(trainer.buffer)]
    assert len(trainer.buffer) == n and (sources == SOURCES.index("expert")).all()
    assert trainer.learner.updates == 5 and np.isfinite(trainer.last_losses["loss/bc"])
    trainer.close()


def test_imitate_rho_teaches_keep_where_doing_nothing_was_safe_and_the_change_elsewhere(
    config, teacher, tmp_path
):
    with np.load(episode_path(teacher, 0)) as data:
        keep_rho, joint = data["keep_max_rho"], data["joint"]
    threshold = float(np.median(keep_rho[joint > 0]))  # some changes on each side of it
    assert (keep_rho[joint > 0] < threshold).any() and (keep_rho[joint > 0] >= threshold).any()
    around = np.array([threshold - 0.01, threshold, np.inf])
    assert imitation_targets(around, threshold).tolist() == [0, -1, -1]
    assert imitation_targets(keep_rho, None).tolist() == [-1] * len(keep_rho)

    cfg = taught(config, teacher, steps=50, pretrain_updates=0)
    cfg = cfg.model_copy(update={"teacher": cfg.teacher.model_copy(update={"imitate_rho": threshold})})
    trainer = Trainer(cfg, tmp_path / "run")
    n = len(joint)  # episode 0's rows come first
    expected = np.where(keep_rho < threshold, 0, joint)  # the expert's choice, stored as it is
    np.testing.assert_array_equal(trainer.buffer.data["imitation"][:n], expected)
    batch_rows = trainer.buffer.sample(len(trainer.buffer), np.random.default_rng(0))
    taught_joint = dict(zip(batch_rows.index.tolist(), batch_rows.imitation.tolist(), strict=True))
    for row in range(n):
        if row in taught_joint:  # the critics still learn what ran; the actor, keep where keep was safe
            assert trainer.buffer.data["joint"][row] == joint[row]
            assert taught_joint[row] == (0 if keep_rho[row] < threshold else joint[row])
    trainer.close()


def test_the_experts_proposals_in_training_teach_keep_where_doing_nothing_was_safe(config, tmp_path):
    def online_rows(imitate_rho):
        cfg = config.model_copy(
            update={
                "steps": 120,
                "explore": config.explore.model_copy(update={"mode": "guided", "keep": 0.0, "expert": 1.0}),
                "sac": config.sac.model_copy(update={"learning_starts": 10_000}),  # the expert proposes
                "teacher": config.teacher.model_copy(update={"imitate_rho": imitate_rho}),
            }
        )
        trainer = Trainer(cfg, tmp_path / f"run-{imitate_rho}")
        trainer.run()
        d = {k: v[: len(trainer.buffer)].copy() for k, v in trainer.buffer.data.items()}
        trainer.close()
        return d, d["source"] == SOURCES.index("expert")

    rows, expert = online_rows(None)
    assert expert.any() and (rows["imitation"] == -1).all()  # every expert row teaches what ran
    # keep's forecast is below 1.9 wherever the game goes on: the actor is taught keep there
    rows, expert = online_rows(1.9)
    assert (rows["imitation"][~expert] == -1).all() and (rows["imitation"][expert] == 0).any()
    assert set(rows["imitation"][expert].tolist()) <= {0, -1}


def test_imitation_pretraining_clones_the_expert_through_the_encoder(config, teacher, tmp_path):
    import torch

    imitating = taught(config, teacher, steps=50, pretrain_updates=3)
    assert imitating.teacher.actor == "imitate"  # the default
    trainer = Trainer(imitating, tmp_path / "run")
    # the pre-training updates trained the critics and imitated; no SAC actor step
    assert trainer.learner.updates == 3 and "loss/bc" in trainer.last_losses
    assert "loss/actor" not in trainer.last_losses
    learner, model = trainer.learner, trainer.learner.model
    batch = trainer.buffer.sample(8, np.random.default_rng(0))
    assert float(batch.expert.sum()) == 8  # teacher rows are the expert's
    encoder = [p.detach().clone() for p in model.encoder.parameters()]
    critic = [p.detach().clone() for p in model.q1.parameters()]
    first = learner.imitate(batch)["loss/bc"]
    for _ in range(30):
        last = learner.imitate(batch)["loss/bc"]
    assert last < first  # behaviour cloning descends on the expert's decisions ...
    assert any(not torch.equal(a, b) for a, b in zip(encoder, model.encoder.parameters(), strict=True))
    # ... and leaves the critics alone
    assert all(torch.equal(a, b) for a, b in zip(critic, model.q1.parameters(), strict=True))
    trainer.close()
    as_before = imitating.model_copy(
        update={"teacher": imitating.teacher.model_copy(update={"actor": "sac"})}
    )
    trainer = Trainer(as_before, tmp_path / "sac")
    assert trainer.learner.updates == 3 and "loss/actor" in trainer.last_losses
    trainer.close()


def test_sac_imitate_keeps_cloning_the_expert_through_the_encoder_while_training(config, teacher, tmp_path):
    import torch

    def trained(imitate: bool):
        cfg = taught(config, teacher, steps=60, pretrain_updates=0, learning_starts=2, imitate=imitate)
        trainer = Trainer(cfg, tmp_path / f"imitate-{imitate}")
        trainer.run()
        updates = trainer.learner.updates
        encoder = [p.detach().clone() for p in trainer.learner.model.encoder.parameters()]
        trainer.close()
        return updates, encoder

    (updates, with_imitation), (same_updates, without) = trained(True), trained(False)
    assert updates == same_updates > 0  # the same run, the same updates ...
    # ... but the expert's rows moved the encoder in the imitating one
    assert any(not torch.equal(a, b) for a, b in zip(with_imitation, without, strict=True))


def test_a_resumed_imitating_run_ends_where_a_straight_run_ends(config, teacher, resumed_beside_straight):
    import torch

    cfg = taught(config, teacher, steps=80, pretrain_updates=3, learning_starts=2, imitate=True)
    straight, resumed = resumed_beside_straight(cfg, 40)
    assert 3 < resumed.learner.updates < straight.learner.updates  # imitating updates on both sides
    resumed.run()
    assert resumed.learner.updates == straight.learner.updates
    model, other = resumed.learner.model, straight.learner.model
    assert all(torch.equal(a, b) for a, b in zip(model.parameters(), other.parameters(), strict=True))


def test_a_policy_roll_in_runs_the_policy_on_its_share_and_teaches_the_experts_choice(
    config, teacher, tmp_path
):
    """DAgger (``teach --policy``): the run's policy decides about half the steps, the expert labels
    every one; the critics learn what ran, the actor what the expert chose; a roll-in is a setting of
    the data (a folder made without one refuses to go on with one)."""
    run = tmp_path / "run"
    Trainer(taught(config, teacher, steps=30, pretrain_updates=2), run).run()
    folder = tmp_path / "dagger"
    roll_in = RollIn(str(run), expert_share=0.5)
    teach(config, folder, episodes=2, seed=1000, roll_in=roll_in)
    card = load_card(folder)
    ran, joint, expert_joint = [], [], []
    for index in range(2):
        with np.load(episode_path(folder, index)) as data:
            ran.append(data["policy_ran"])
            joint.append(data["joint"])
            expert_joint.append(data["expert_joint"])
    ran, joint, expert_joint = (np.concatenate(v) for v in (ran, joint, expert_joint))
    assert card["roll_in"] == {**roll_in.record(), "decisions": int(ran.sum())}
    assert 0.25 < ran.mean() < 0.75  # about half the decisions, drawn from the episode's seed
    # where the expert decided, its choice is what ran (a choice the masks forbid is labelled keep)
    np.testing.assert_array_equal(joint[~ran], expert_joint[~ran])
    assert (joint[ran] != expert_joint[ran]).any()  # the policy did not always agree: its own states
    trainer = Trainer(taught(config, folder, steps=50, pretrain_updates=0), tmp_path / "taught")
    n = len(joint)
    np.testing.assert_array_equal(trainer.buffer.data["joint"][:n], joint)  # the critics: what ran
    np.testing.assert_array_equal(trainer.buffer.data["imitation"][:n], expert_joint)  # the actor: the expert
    trainer.close()
    with pytest.raises(MagridInputError, match="other settings"):
        teach(config, teacher, episodes=3, seed=1000, roll_in=roll_in)  # expert-only data goes on without one
    with pytest.raises(MagridInputError, match="other settings"):
        teach(config, folder, episodes=3, seed=1000)  # ... and roll-in data with its own roll-in only
    again = tmp_path / "again"
    teach(config, again, episodes=1, seed=1000, roll_in=roll_in)
    teach(config, again, episodes=2, seed=1000, roll_in=roll_in)  # resumed: one more episode
    assert load_card(again)["roll_in"] == card["roll_in"]
    for index in range(2):  # the same draws, whether resumed or not: repeatable
        with np.load(episode_path(folder, index)) as a, np.load(episode_path(again, index)) as b:
            np.testing.assert_array_equal(a["joint"], b["joint"])
            np.testing.assert_array_equal(a["policy_ran"], b["policy_ran"])


def test_several_teacher_folders_pool_their_transitions_in_order(config, teacher, tmp_path, caplog):
    """Aggregated DAgger (``--teacher A B``): every folder's transitions enter the buffer, in the
    order given, each folder's episodes apart from the others'; a buffer too small for them keeps the
    last ones and says how many it lost."""
    second = tmp_path / "second"
    teach(config, second, episodes=1, seed=2000)
    expected, rewards, first = [], [], 0  # (episode, step) of every pooled row, in order
    for folder in (teacher, second):
        for index in range(load_card(folder)["episodes"]):
            with np.load(episode_path(folder, index)) as data:
                expected += [(-1 - (first + index), step) for step in range(len(data["joint"]))]
                rewards.append(data["reward"])
        first += load_card(folder)["episodes"]
    pooled = config.model_copy(
        update={
            "steps": 50,
            "teacher": config.teacher.model_copy(update={"path": [str(teacher), str(second)]}),
        }
    )
    assert pooled.teacher.folders == [str(teacher), str(second)]
    trainer = Trainer(pooled, tmp_path / "run")
    n = len(expected)
    assert len(trainer.buffer) == n
    rows = trainer.buffer.data
    stored = list(zip(rows["episode"][:n].tolist(), rows["step"][:n].tolist(), strict=True))
    assert stored == expected
    np.testing.assert_allclose(trainer.buffer.data["reward"][:n], np.concatenate(rewards))
    trainer.close()
    capacity = n - 5
    small = pooled.model_copy(update={"sac": pooled.sac.model_copy(update={"buffer_size": capacity})})
    with caplog.at_level("WARNING", logger="magrid"):
        trainer = Trainer(small, tmp_path / "small")
    assert "the first 5 are not in the buffer" in caplog.text
    rows = trainer.buffer.data
    kept = set(zip(rows["episode"].tolist(), rows["step"].tolist(), strict=True))
    assert len(trainer.buffer) == capacity and kept == set(expected[5:])
    trainer.close()
    with pytest.raises(ValueError, match="non-empty list"):
        TeacherConfig(path=[])


def test_train_takes_a_methods_variant_as_compare_does(teacher, tmp_path, capsys):
    """``magrid train --method safety-sac+teacher``: configs/variants.yaml's settings, under --set."""
    from magrid.cli import main
    from magrid.runs.rundir import RunDir

    argv = ["train", "--env", "ieee14", "--method", "safety-sac+teacher", "--teacher", str(teacher)]
    argv += ["--steps", "4", "--danger-rho", "0.6", "--max-episode-steps", "120", "--eval-every", "0"]
    argv += ["--set", "teacher.pretrain_updates=1", "--set", "sac.bc_weight=0.5", "--out", str(tmp_path)]
    assert main(argv) == 0
    (run,) = (p for p in tmp_path.rglob("config.yaml"))
    config = RunDir(run.parent).config()
    assert config.method == "safety-sac" and config.teacher.path == str(teacher)
    assert config.explore.mode == "guided" and config.sac.imitate  # the variant's
    assert config.sac.bc_weight == 0.5  # --set wins over it
    # a flag given wins over the variant too
    assert main([*argv[:-1], str(tmp_path / "uniform"), "--explore", "uniform"]) == 0
    (run,) = (p for p in (tmp_path / "uniform").rglob("config.yaml"))
    assert RunDir(run.parent).config().explore.mode == "uniform"
