"""Grid2Op environments from a grid name or a dataset directory; episodes and seeding.

A *grid* is a :class:`~magrid.config.GridConfig`: either one of the named grids of
``configs/grids.yaml`` (backed by the small datasets shipped inside the grid2op package) or any Grid2Op
dataset directory given as a path, which is how users bring the full competition datasets.

Seeding: :func:`reset_episode` calls ``env.reset(seed=..., options=...)``, which seeds the environment
(time-series sampling, maintenance, opponent, action-space sampling) exactly as
``env.seed(seed); env.reset(options=...)`` does in plain grid2op, so a magrid episode can be replayed
with grid2op alone.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from magrid.config import (
    AugmentConfig,
    Backend,
    EpisodeSpec,
    GridConfig,
    SplitConfig,
    known_grids,
)
from magrid.errors import MagridInputError


def make_backend(backend: Backend = "lightsim2grid") -> Any:
    if backend == "lightsim2grid":
        from lightsim2grid import LightSimBackend

        return LightSimBackend()
    if backend == "pandapower":
        from grid2op.Backend import PandaPowerBackend

        return PandaPowerBackend()
    raise MagridInputError(f"--backend {backend}: unknown backend; valid: lightsim2grid, pandapower")


def make_env(grid: GridConfig | str, backend: Backend = "lightsim2grid", **kwargs: Any) -> Any:
    """A grid2op environment for ``grid`` (lightsim2grid by default): a resolved grid, or the name of
    a known one (a dataset path: :func:`magrid.grid.datasets.resolve_grid` first)."""
    if isinstance(grid, str):
        grids = known_grids()
        if grid not in grids:
            raise MagridInputError(
                f"--env {grid}: unknown grid; valid: {', '.join(grids)} (a dataset path: resolve_grid first)"
            )
        grid = grids[grid]
    import grid2op

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return grid2op.make(grid.dataset, test=grid.test, backend=make_backend(backend), **kwargs)


def chronic_names(env: Any) -> list[str]:
    """Names of the time series (chronics) of ``env``, in grid2op's id order."""
    return [Path(p).name for p in env.chronics_handler.real_data.subpaths]


def chronic_id(env: Any, chronic: str) -> int:
    names = chronic_names(env)
    if chronic in names:
        return names.index(chronic)
    if chronic.isdigit() and int(chronic) < len(names):
        return int(chronic)
    raise MagridInputError(f"episode chronic {chronic!r}: not in this dataset; valid: {', '.join(names)}")


def default_splits(env: Any, episode_length: int | None) -> SplitConfig:
    """Splits for a dataset path: its time series sorted by name, the last fifth evaluate, the rest train."""
    names = sorted(chronic_names(env))
    n_eval = max(1, len(names) // 5)
    specs = [EpisodeSpec(chronic=n, length=episode_length) for n in names]
    train = specs[:-n_eval] or specs
    return SplitConfig(train=train, eval=specs[-n_eval:])


def grid_splits(grid: GridConfig, env: Any) -> SplitConfig:
    return grid.splits or default_splits(env, grid.episode_length)


def sized(spec: EpisodeSpec, grid: GridConfig) -> EpisodeSpec:
    """``spec`` with the grid's episode length when it sets none (the 864-step ieee36 windows)."""
    if spec.length is None and grid.episode_length is not None:
        return spec.model_copy(update={"length": grid.episode_length})
    return spec


def episode_plan(
    grid: GridConfig, env: Any, n_episodes: int, seed: int, split: str = "eval"
) -> list[tuple[EpisodeSpec, int]]:
    """The ``n_episodes`` (episode, seed) pairs of an evaluation (or training) run.

    Episode ``i`` plays the split's episode ``i mod len(split)`` with seed ``seed + i``, so a larger
    count cycles the episodes with fresh seeds (opponent and maintenance draws differ).
    """
    if n_episodes <= 0:
        raise MagridInputError(f"--episodes {n_episodes}: must be a positive integer")
    splits = grid_splits(grid, env)
    specs = splits.eval if split == "eval" else splits.train
    offset = 0 if split == "eval" else splits.train_seed_offset
    plan = []
    for i in range(n_episodes):
        plan.append((sized(specs[i % len(specs)], grid), seed + offset + i))
    return plan


def do_nothing_observations(env: Any, spec: EpisodeSpec, seed: int) -> Iterator[Any]:
    """Every observation doing nothing meets on ``spec`` played with ``seed``, to the episode's end
    (a game over's last observation, which describes no grid, is not given): the do-nothing passes of
    an unknown network's calibration and of ``scripts/calibrate_voltage_bands.py``."""
    reset_episode(env, spec, seed)
    done = False
    while not done:
        obs, _, done, info = env.step(env.action_space())
        if done and info.get("exception"):
            return
        yield obs


def hardest_first(passes: Mapping[int, tuple[float, int]], n: int) -> list[int]:
    """The ``n`` episodes of ``passes`` (episode -> how much of it doing nothing survives, in steps or
    as a share where lengths differ, and its danger steps) where doing nothing survives least, then is
    most often in danger, then the earliest.  Episodes that doing nothing plays safely tell two
    policies or settings apart by nothing; these are where a decision matters (the training runs'
    validation windows, ``magrid choose --screen``)."""
    return sorted(passes, key=lambda i: (passes[i][0], -passes[i][1], i))[:n]


def training_episodes(grid: GridConfig, splits: SplitConfig, seeds: int) -> list[tuple[EpisodeSpec, int]]:
    """Every training episode of ``splits`` with each of its first ``seeds`` training seeds, episode by
    episode: what the do-nothing passes of an unknown network's first use play."""
    first = splits.train_seed_offset
    return [(sized(spec, grid), seed) for spec in splits.train for seed in range(first, first + seeds)]


def reset_options(env: Any, spec: EpisodeSpec, max_steps: int | None = None) -> dict[str, int]:
    """grid2op ``reset`` options that play ``spec``: time series, start offset, length."""
    options = {"time serie id": chronic_id(env, spec.chronic)}
    if spec.start:
        options["init ts"] = spec.start
    length = spec.length
    if max_steps is not None:
        length = min(length, max_steps) if length is not None else max_steps
    if length is not None:
        options["max step"] = length
    return options


def reset_episode(env: Any, spec: EpisodeSpec, seed: int, max_steps: int | None = None) -> Any:
    """Reset ``env`` onto ``spec`` with ``seed``; returns the first observation."""
    return env.reset(seed=seed, options=reset_options(env, spec, max_steps))


def episode_length(env: Any) -> int:
    """Steps in the episode that ``env`` is playing (after :func:`reset_episode`)."""
    return int(env.max_episode_duration())


def series_length(env: Any, chronic: str) -> int | None:
    """Rows in the whole time series ``chronic`` (one reset onto it the first time, then cached);
    None where the chronics cannot tell (handlers reading in chunks without a max step).

    grid2op holds only what the current episode reads (up to its ``max step``, or a chunk when the
    chronics are read in chunks), so the data loaded says little about the series; the chronics'
    ``max_timestep`` after a reset without a max step counts the whole series as grid2op does (the
    rows of its maintenance file, else hazards, else the injections), capped by an
    ``env.set_max_iter`` if one was set (magrid sets none).  The probing reset changes nothing that
    matters: the episode's own reset follows, with its seed.
    """
    lengths = env.__dict__.setdefault("_magrid_series_lengths", {})
    index = chronic_id(env, chronic)
    if index not in lengths:
        env.reset(options={"time serie id": index})  # no "max step": the whole series
        last = int(env.chronics_handler.max_timestep())  # the initial state is row 0
        lengths[index] = last + 1 if last >= 0 else None
    return lengths[index]


def augmented_spec(spec: EpisodeSpec, augment: AugmentConfig, rng: Any, env: Any) -> EpisodeSpec:
    """``spec`` with its start moved by up to ``augment.offset_jitter`` steps (kept inside the series;
    never later than planned where the series' length is unknown)."""
    if not augment.enabled or augment.offset_jitter == 0:
        return spec
    start = spec.start + int(rng.integers(-augment.offset_jitter, augment.offset_jitter + 1))
    rows = series_length(env, spec.chronic)
    # grid2op reads length + 1 rows
    longest = spec.start if rows is None else rows - (spec.length or 1) - 1
    return spec.model_copy(update={"start": int(min(max(start, 0), max(longest, 0)))})


def reset_augmented_episode(
    env: Any, spec: EpisodeSpec, seed: int, max_steps: int | None, augment: AugmentConfig | None
) -> tuple[Any, EpisodeSpec]:
    """Reset ``env`` onto ``spec`` perturbed by ``augment`` (None or disabled: as it is); returns the
    first observation and the episode actually played (its start moved by the offset jitter).

    The draws come from ``seed`` in one order (the start, then the factor and the noise), so the
    ParallelEnv's training episodes and ``magrid evaluate``'s perturbed training episodes are the same.
    """
    if augment is None or not augment.enabled:
        return reset_episode(env, spec, seed, max_steps), spec
    rng = np.random.default_rng(seed)
    spec = augmented_spec(spec, augment, rng, env)
    obs = reset_episode(env, spec, seed, max_steps)
    augment_time_series(env, augment, rng)
    return obs, spec


def augment_time_series(env: Any, augment: AugmentConfig, rng: Any) -> None:
    """Scale and perturb the loads and productions of the episode ``env`` just reset onto.

    Loads and generators get the same per-episode factor (``scale`` times a draw in ``1 +- scale_jitter``)
    so that the balance holds, plus independent multiplicative noise of std ``noise``; productions stay
    within ``[0, Pmax]``.  Forecasts (used by ``obs.simulate``) get the factor, not the noise.  Only the
    steps still to come change; the first observation is the unperturbed one.
    """
    if not augment.enabled:
        return
    data = env.chronics_handler.real_data.data
    start = int(getattr(data, "current_index", 0))
    factor = augment.scale * (1.0 + rng.uniform(-augment.scale_jitter, augment.scale_jitter))
    pmax = np.asarray(type(env).gen_pmax, dtype=float)
    for name, cap in (("load_p", None), ("load_q", None), ("prod_p", pmax)):
        values = getattr(data, name, None)
        if values is None:
            continue
        rest = values[start:]
        noise = 1.0 + augment.noise * rng.standard_normal(rest.shape) if augment.noise else 1.0
        perturbed = rest * factor * noise
        if cap is not None:
            perturbed = np.clip(perturbed, 0.0, cap)
        values[start:] = perturbed.astype(values.dtype)
        forecast = getattr(data, f"{name}_forecast", None)
        if forecast is not None and forecast.shape == values.shape:
            forecast[start:] = (forecast[start:] * factor).astype(forecast.dtype)
