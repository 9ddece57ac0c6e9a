"""Evaluation episodes saved in grid2op's own format (``EpisodeData``), for grid2op's replay tools.

``magrid evaluate --save-episodes DIR`` writes, per agent, the folder that ``grid2op.Runner.run(
path_save=...)`` writes: the action, observation, opponent and environment-modification spaces as
``dict_*_space.json`` at its top, and one sub-folder per episode with the actions, observations,
rewards, times and meta data, so ``EpisodeData.from_disk(DIR/<agent>, <episode>)`` and grid2op's
``EpisodeReplay`` / grid2viz open them.  The recording mirrors grid2op's own runner loop
(``grid2op.Runner.aux_fun._aux_run_one_episode``) step by step; it is not a second run of the
episode, so the saved episode is exactly the one whose metrics the table shows.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np


def agent_folder_name(agent: str) -> str:
    """A folder name for an agent: reference names as they are, run folders as ``<method-grid>_<run>``."""
    path = Path(agent)
    if len(path.parts) == 1:
        return agent
    parent = path.resolve().parent.name
    return f"{parent}_{path.resolve().name}" if parent else path.resolve().name


def episode_folder_name(chronic: str, start: int, seed: int) -> str:
    """One folder per (time series, start, seed): two seeds of one window never overwrite each other."""
    return f"{chronic}_{start}_seed{seed}"


class EpisodeRecorder:
    """Builds one grid2op ``EpisodeData`` while magrid's own loop plays the episode.

    Create it right after the reset (``obs`` is the first observation), call :meth:`add` after every
    ``env.step`` and :meth:`finish` at the end; ``finish`` writes the episode to disk.
    """

    def __init__(
        self, env: Any, obs: Any, agent_dir: Path, name: str, env_seed: int, agent_seed: int
    ) -> None:
        from grid2op.dtypes import dt_bool, dt_float
        from grid2op.Episode import EpisodeData
        from grid2op.Runner.basic_logger import DoNothingLog

        self.env, self.env_seed, self.agent_seed = env, env_seed, agent_seed
        agent_dir.mkdir(parents=True, exist_ok=True)  # grid2op makes only the last level
        n = max(int(env.chronics_handler.max_timestep()), 0)
        self.efficient = n > 0  # grid2op's "efficient storing": arrays sized for the whole episode

        def full(shape: tuple[int, ...], value: float, dtype: Any) -> np.ndarray:
            return np.full(shape if self.efficient else (0, *shape[1:]), fill_value=value, dtype=dtype)

        observations = full((n + 1, env.observation_space.n), np.nan, dt_float)
        first = obs.to_vect()
        if self.efficient:
            observations[0, :] = first
        else:
            observations = np.concatenate((observations, first.reshape(1, -1)))
        self.episode = EpisodeData(
            actions=full((n, env.action_space.n), np.nan, dt_float),
            env_actions=full((n, env._helper_action_env.n), np.nan, dt_float),
            observations=observations,
            rewards=full((n,), np.nan, dt_float),
            disc_lines=full((n, env.backend.n_line), np.nan, dt_bool),
            times=full((n,), np.nan, dt_float),
            observation_space=env.observation_space,
            action_space=env.action_space,
            helper_action_env=env._helper_action_env,
            path_save=str(agent_dir),
            disc_lines_templ=np.full((1, env.backend.n_line), fill_value=False, dtype=dt_bool),
            attack_templ=np.full((1, env._oppSpace.action_space.size()), fill_value=0.0, dtype=dt_float),
            attack=full((n, env._opponent_action_space.n), 0.0, dt_float),
            attack_space=env._opponent_action_space,
            logger=DoNothingLog(),
            name=name,
            force_detail=False,
            other_rewards=[],
            legal=full((n,), True, dt_bool),
            ambiguous=full((n,), False, dt_bool),
            has_legal_ambiguous=True,
        )
        # as grid2op's runner does: the first observation is not built from the vector on its own
        self.episode.observations.objects[0] = self.episode.observations.helper.from_vect(first)
        self.episode.set_parameters(env)
        self.steps = 0
        self.cum_reward = 0.0
        self.time_act = 0.0
        self.began = time.perf_counter()

    def add(self, action: Any, obs: Any, reward: float, info: dict[str, Any], decision_s: float) -> None:
        """Record one grid step: the agent's action and what the environment answered."""
        self.steps += 1
        self.cum_reward += float(reward)
        self.time_act += decision_s
        self.episode.incr_store(
            self.efficient,
            self.steps,
            decision_s,
            float(reward),
            self.env._env_modification,
            action,
            obs,
            self.env._oppSpace.last_attack,
            info,
        )

    def finish(self) -> None:
        """Close the episode (game-over step, meta data, times) and write it to disk."""
        ended = time.perf_counter()
        self.episode.set_game_over(self.steps)
        self.episode.set_meta(self.env, self.steps, float(self.cum_reward), self.env_seed, self.agent_seed)
        self.episode.set_episode_times(self.env, self.time_act, self.began, ended)
        self.episode.to_disk()
