"""Build reduced per-substation action sets by simulation in stressed states.

Small substations keep every configuration Grid2Op enumerates.  A substation with more than
``keep_all_below`` configurations (the 17-element one alone has 65,505) is reduced the way the top
L2RPN agents reduced theirs: find stressed states of the *training* episodes (do-nothing steps with
the highest line loading, spaced apart), simulate every candidate configuration of that substation in
each of them, and keep the ``max_configs`` configurations that most often rank among the best
(lowest resulting max line loading, no game over), ties broken by mean rank.

The result is written with :meth:`ActionSets.save` and shipped in ``magrid/data`` for the named grids;
``scripts/build_action_sets.py`` is the command that rebuilds them for any grid.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from magrid.config import EpisodeSpec, GridConfig
from magrid.grid.actions import ActionSets, SubstationActions
from magrid.grid.make import grid_splits, make_env, reset_episode, training_episodes
from magrid.grid.screening import simulate


@dataclass(frozen=True)
class StressedState:
    spec: EpisodeSpec
    seed: int
    step: int  # number of do-nothing steps after reset
    max_rho: float


def find_stressed_states(
    grid: GridConfig,
    env: Any,
    n_states: int,
    min_gap: int = 48,
    seeds: int = 2,
    observe: Callable[[Any], None] | None = None,
) -> list[StressedState]:
    """The ``n_states`` most loaded do-nothing states of the training split, ``min_gap`` steps apart.

    ``observe`` sees every observation of the do-nothing pass (and ``None`` when an episode ends), so
    that a caller can calibrate a voltage band on the same pass instead of playing the split twice.
    """
    splits = grid_splits(grid, env)
    found: list[StressedState] = []
    for spec, seed in training_episodes(grid, splits, seeds):
        obs = reset_episode(env, spec, seed)
        step, done = 0, False
        while not done:
            obs, _, done, _info = env.step(env.action_space())
            step += 1
            if not done:
                found.append(StressedState(spec, seed, step, float(obs.rho.max())))
                if observe is not None:
                    observe(obs)
        if observe is not None:
            observe(None)
    found.sort(key=lambda s: -s.max_rho)
    chosen: list[StressedState] = []
    for state in found:
        # overlapping windows reach the same moment of a time series: space states in absolute time
        if all(
            state.spec.chronic != c.spec.chronic
            or abs(state.spec.start + state.step - c.spec.start - c.step) >= min_gap
            for c in chosen
        ):
            chosen.append(state)
        if len(chosen) == n_states:
            break
    return chosen


def replay(env: Any, state: StressedState) -> Any:
    obs = reset_episode(env, state.spec, state.seed)
    for _ in range(state.step):
        obs, *_ = env.step(env.action_space())
    return obs


_WORKER: dict[str, Any] = {}


def _init_worker(grid: GridConfig) -> None:
    _WORKER.clear()
    _WORKER["env"] = make_env(grid)


def _replayed(state: StressedState) -> Any:
    """The observation of ``state`` in this process's environment, replayed once and then reused.

    ``obs.simulate`` leaves the environment where it is, so every chunk of every substation simulated in
    one state shares one replay; on a full dataset's long time series (thousands of do-nothing steps
    to reach a state) replaying per chunk would cost more than the simulations themselves.
    """
    if _WORKER.get("state") != state:
        _WORKER["obs"] = replay(_WORKER["env"], state)
        _WORKER["state"] = state
    return _WORKER["obs"]


def _score_chunk(args: tuple[StressedState, int, int, np.ndarray]) -> np.ndarray:
    """Max line loading after each configuration of a chunk (inf on game over or divergence)."""
    state, sub_id, start, configs = args
    env = _WORKER["env"]
    obs = _replayed(state)
    scores = np.full(len(configs), np.inf)
    for i, config in enumerate(configs):
        vector = config.astype(np.int32).copy()
        vector[np.asarray(obs.topo_vect[start : start + len(config)]) < 0] = 0
        action = env.action_space({"set_bus": {"substations_id": [(sub_id, vector)]}})
        sim_obs, _, done, info = simulate(obs, action)  # obs.simulate's numbers, without its copy
        if not done and not info.get("exception"):
            scores[i] = float(sim_obs.rho.max())
    return scores


def rank_configs(scores: np.ndarray, top: int) -> np.ndarray:
    """Order of configurations from most to least useful over states (rows: states).

    A configuration scores one point per state where it is among the ``top`` best; ties are broken
    by the mean rank over the states.
    """
    ranks = np.argsort(np.argsort(scores, axis=1, kind="stable"), axis=1)
    finite = np.isfinite(scores)
    hits = ((ranks < top) & finite).sum(axis=0)
    mean_rank = ranks.mean(axis=0)
    return np.lexsort((mean_rank, -hits))


def reduce_action_sets(
    grid: GridConfig,
    full: ActionSets,
    states: list[StressedState],
    *,
    keep_all_below: int,
    max_configs: int,
    workers: int = 1,
    progress: Any = None,
) -> ActionSets:
    """Reduce every substation with more than ``keep_all_below`` configurations to ``max_configs``."""
    reduced_meta: dict[str, Any] = {}
    subs: dict[int, SubstationActions] = {}
    big = [s for s, a in full.subs.items() if len(a.configs) > keep_all_below]
    ctx = mp.get_context("spawn")
    pool = ctx.Pool(workers, initializer=_init_worker, initargs=(grid,)) if workers > 1 else None
    if pool is None:
        _init_worker(grid)
    try:
        # states outside, substations inside: each process replays a state once (see _replayed)
        scores: dict[int, list[np.ndarray]] = {s: [] for s in big}
        seconds: dict[int, float] = dict.fromkeys(big, 0.0)
        for state in states:
            for sub_id in big:
                sub = full.subs[sub_id]
                t0 = time.time()
                chunks = np.array_split(sub.configs, max(workers * 4, 1))
                jobs = [(state, sub_id, sub.start, c) for c in chunks if len(c)]
                parts = pool.map(_score_chunk, jobs) if pool else [_score_chunk(j) for j in jobs]
                scores[sub_id].append(np.concatenate(parts))
                seconds[sub_id] += time.time() - t0
                if progress is not None:
                    progress(sub_id, len(sub.configs))
        for sub_id, sub in full.subs.items():
            if sub_id not in big:
                subs[sub_id] = sub
                continue
            order = rank_configs(np.stack(scores[sub_id]), top=max_configs)
            keep = np.sort(order[:max_configs])
            subs[sub_id] = SubstationActions(sub_id, sub.elements, sub.configs[keep], sub.start)
            reduced_meta[str(sub_id)] = {
                "from": len(sub.configs),
                "to": len(keep),
                "seconds": round(seconds[sub_id], 1),
            }
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    meta = {
        "reduced": reduced_meta,
        "keep_all_below": keep_all_below,
        "max_configs": max_configs,
        "states": [
            {"episode": s.spec.label, "seed": s.seed, "step": s.step, "max_rho": round(s.max_rho, 4)}
            for s in states
        ],
    }
    return ActionSets(full.grid_name, subs, full.env_cls, meta)
