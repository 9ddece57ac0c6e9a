"""Facts about the named grids and dataset paths, for ``magrid envs``."""

from __future__ import annotations

from typing import Any

from magrid.config import GridConfig, known_grids
from magrid.grid.actions import ActionSets, load_action_sets, shipped_path
from magrid.grid.make import chronic_names, grid_splits, make_env


def all_configurations(sets: ActionSets) -> int:
    """Configurations before reduction: those kept plus those the builder dropped."""
    reduced = sets.meta.get("reduced", {})
    return sets.total_configs + sum(r["from"] - r["to"] for r in reduced.values())


def grid_facts(grid: GridConfig) -> dict[str, Any]:
    env = make_env(grid)
    cls = type(env)
    sets = load_action_sets(env, grid.action_sets or grid.name)
    splits = grid_splits(grid, env)
    length = grid.episode_length or int(env.chronics_handler.max_timestep())
    facts = {
        "grid": grid.name,
        "dataset": grid.dataset,
        "substations": int(cls.n_sub),
        "lines": int(cls.n_line),
        "generators": int(cls.n_gen),
        "loads": int(cls.n_load),
        "storage": int(cls.n_storage),
        "scenarios": len(chronic_names(env)),
        "episode_length": length,
        "train_episodes": len(splits.train),
        "eval_episodes": len(splits.eval),
        "agents": len(sets.subs),
        "actions": sets.total_configs,
        "all_configurations": all_configurations(sets),
        "voltage_band": f"{grid.voltage_band.low:.3f}-{grid.voltage_band.high:.3f}",
    }
    if grid.fingerprint is not None:  # a dataset path: what it resolved to, and from where
        facts.update(
            fingerprint=grid.fingerprint,
            recognised=grid.recognised or "none (sets and band built for it, cached)",
            action_sets=str(shipped_path(grid.action_sets or grid.name)),
            split=grid.split_file or "chronics sorted, the last fifth evaluates",
            danger_rho=grid.danger_rho,
            reconnect=grid.reconnect,
        )
    env.close()
    return facts


def grid_table() -> list[dict[str, Any]]:
    return [grid_facts(grid) for grid in known_grids().values()]
