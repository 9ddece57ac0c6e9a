from pathlib import Path

import grid2op
import pytest

from magrid.config import EpisodeSpec, VoltageBand, known_grids
from magrid.errors import MagridInputError
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import chronic_id, episode_plan, reset_options


def test_named_grids_load_with_splits_and_bands():
    grids = known_grids()
    assert {"ieee14", "ieee36", "ieee36-neurips", "ieee118"} <= set(grids)
    assert grids["ieee36"].dataset == "l2rpn_wcci_2020"
    assert grids["ieee36"].episode_length == 864
    assert grids["ieee118"].dataset == "l2rpn_wcci_2022_dev"
    for grid in grids.values():
        assert grid.voltage_band.low < grid.voltage_band.high
        assert grid.splits.train and grid.splits.eval


def test_ieee36_train_and_eval_windows_do_not_overlap():
    splits = known_grids()["ieee36"].splits
    last_train_end = max(s.start for s in splits.train) + 864
    assert last_train_end <= min(s.start for s in splits.eval)


def test_unknown_grid_names_valid_ones():
    with pytest.raises(MagridInputError, match="unknown grid; valid: ieee14"):
        resolve_grid("ieee999")


def test_path_that_is_not_a_dataset(tmp_path):
    with pytest.raises(MagridInputError, match="not a Grid2Op dataset"):
        resolve_grid(str(tmp_path))


def test_dataset_path_resolves_like_a_name():
    path = Path(grid2op.__file__).parent / "data" / "l2rpn_case14_sandbox"
    grid = resolve_grid(str(path))
    assert grid.test is False and Path(grid.dataset) == path.resolve()


def test_voltage_band_must_be_ordered():
    with pytest.raises(ValueError):
        VoltageBand(low=1.1, high=0.9)


def test_episode_plan_cycles_eval_episodes_with_fresh_seeds(grid14, env14):
    plan = episode_plan(grid14, env14, 3, seed=7)
    assert [seed for _, seed in plan] == [7, 8, 9]
    assert all(spec.chronic == "0002" for spec, _ in plan)
    with pytest.raises(MagridInputError, match="--episodes 0"):
        episode_plan(grid14, env14, 0, seed=0)


def test_training_seeds_are_apart_from_eval_seeds(grid14, env14):
    train = episode_plan(grid14, env14, 2, seed=0, split="train")
    assert min(seed for _, seed in train) >= grid14.splits.train_seed_offset


def test_reset_options_cut_by_offset(env14):
    spec = EpisodeSpec(chronic="0001", start=10, length=20)
    assert reset_options(env14, spec) == {"time serie id": 1, "init ts": 10, "max step": 20}
    assert reset_options(env14, spec, max_steps=5)["max step"] == 5
    with pytest.raises(MagridInputError, match="not in this dataset"):
        chronic_id(env14, "nope")


def test_typed_defaults_are_the_cpu_preset():
    """One source of defaults: a ``TrainConfig()`` built in Python trains as ``magrid train`` does."""
    from magrid.config import TrainConfig, train_config

    assert TrainConfig() == train_config()
    assert train_config(preset="cpu") == train_config()


def test_every_preset_is_complete():
    """A preset sets every section it is about in full, so a later change of a typed default never
    changes what a committed preset trains."""
    from magrid.config import CONFIG_DIR, ModelConfig, SACConfig, load_yaml, train_config

    for path in sorted((CONFIG_DIR / "presets").glob("*.yaml")):
        raw = load_yaml(path)
        assert set(raw["model"]) == set(ModelConfig.model_fields), path.name
        missing = {"gamma", "tau", "batch_size", "buffer_size", "lr_actor", "lr_critic", "lr_encoder",
                   "learning_starts", "updates_per_step"} - set(raw["sac"])  # fmt: skip
        assert not missing and set(raw["sac"]) <= set(SACConfig.model_fields), path.name
        assert {"threads", "eval"} <= set(raw), path.name
        assert train_config(preset=path.stem).preset == path.stem


def test_train_set_overrides_any_field(tmp_path, capsys):
    """``magrid train --set a.b=v`` reaches the run's config.yaml; a bad path is one line, exit 2."""
    from magrid.cli import main
    from magrid.runs.rundir import RunDir

    argv = ["train", "--env", "ieee14", "--method", "sac", "--steps", "6", "--out", str(tmp_path)]
    code = main(
        [*argv, "--set", "sac.learning_starts=3", "--set", "model.hidden=16", "--set", "eval.every=0"]
    )
    assert code == 0
    run = RunDir(next(tmp_path.glob("sac-ieee14/seed-0-*")))
    config = run.config()
    assert (config.sac.learning_starts, config.model.hidden, config.eval.every) == (3, 16, 0)
    assert main([*argv, "--set", "sac.no_such_field=1"]) == 2
    assert "no_such_field" in capsys.readouterr().err
