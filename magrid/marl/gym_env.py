"""A single-agent gymnasium view of a grid, with the safety cost in ``info`` (safe-RL convention).

``magrid.make_gym_env("ieee36")`` gives a ``gymnasium.Env`` whose action space is the union of the
per-substation action sets, ``Discrete(1 + sum(n_s))`` (0 = change nothing; the same joint actions the
central critic values), whose observation is the global state vector of
:class:`~magrid.marl.SubstationParallelEnv` (node and edge features, flattened), whose reward is the
normalised paper reward, and whose ``info`` carries ``cost``, ``cost_voltage``, ``cost_overload`` (the
convention that OmniSafe, FSRL and safety-gymnasium wrappers read) and the ``action_mask`` of the
joint actions legal now.  A masked-out action is refused (``info["refused"]``) rather than raised.

Two clocks, picked with ``decision_steps``:

* ``decision_steps=False`` (the default): one ``step`` is one grid step (5 minutes of the time series),
  as a Gymnasium or Stable-Baselines3 user expects: every observation is answered, ``reward`` is that
  step's reward, and an episode is as many steps as the time series (575 on ieee14, 864 on ieee36).
* ``decision_steps=True``: one ``step`` is one *decision step* of the ParallelEnv, as magrid's own
  training uses it: after the action, the environment plays the safe stretch that follows by itself
  (reconnecting lines, reverting to the reference topology) until the grid is in danger again (max
  loading at or above ``danger_rho``) or the episode ends; ``reward`` and ``cost`` are summed over
  those grid steps and ``info["grid_steps"]`` counts them.  One call may run hundreds of grid steps.

``skip_safe_steps=`` (the ParallelEnv's own name) is accepted as well and wins when given.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from magrid.config import GridConfig
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout


class GridGymEnv(gym.Env):
    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(
        self, grid: GridConfig | str, *, decision_steps: bool = False, **parallel_kwargs: Any
    ) -> None:
        parallel_kwargs.setdefault("skip_safe_steps", decision_steps)
        self.decision_steps = bool(parallel_kwargs["skip_safe_steps"])
        self.parallel = SubstationParallelEnv(grid, **parallel_kwargs)
        self.layout = ActionLayout.from_action_sets(self.parallel.action_sets)
        self.action_space = gym.spaces.Discrete(self.layout.n_joint)
        self.observation_space = self.parallel.state_space

    def action_mask(self) -> np.ndarray:
        """Which joint actions are legal now (0 = change nothing is always legal)."""
        masks = self.parallel.action_masks()
        parts = [masks[f"sub_{s}"][1:].astype(bool) for s in self.layout.sub_ids]
        return np.concatenate([[True], *parts])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.parallel.reset(seed=seed, options=options)
        return self.parallel.state(), {"action_mask": self.action_mask()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        joint = int(action)
        actions: dict[str, int] = {}
        if 0 < joint < self.layout.n_joint:
            agent, index = self.layout.joint_to_agent_action(joint)
            actions[f"sub_{self.layout.sub_ids[agent]}"] = index
        refused = (
            "" if 0 <= joint < self.layout.n_joint else f"action {joint} outside 0..{self.layout.n_joint - 1}"
        )
        _, rewards, terms, truncs, infos = self.parallel.step(actions)
        info = dict(next(iter(infos.values())))
        if actions:
            refused = refused or infos[next(iter(actions))]["refused"]
        info["refused"] = refused
        info["action_mask"] = self.action_mask()
        reward = float(next(iter(rewards.values())))
        return (
            self.parallel.state(),
            reward,
            bool(next(iter(terms.values()))),
            bool(next(iter(truncs.values()))),
            info,
        )

    def close(self) -> None:
        self.parallel.close()


def make_gym_env(
    grid: GridConfig | str = "ieee36", *, decision_steps: bool = False, **parallel_kwargs: Any
) -> GridGymEnv:
    """The single-agent gymnasium view of ``grid``: one grid step per ``step`` by default, or one
    decision step (the safe stretch after it played on its own) with ``decision_steps=True``; see the
    module docstring."""
    return GridGymEnv(grid, decision_steps=decision_steps, **parallel_kwargs)
