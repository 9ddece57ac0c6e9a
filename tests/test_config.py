from pathlib import Path

import grid2op
import pytest

from magrid.config import EpisodeSpec, VoltageBand, known_grids
from magrid.errors import MagridInputError
from magrid.grid.make import chronic_id, episode_plan, reset_options, resolve_grid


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
