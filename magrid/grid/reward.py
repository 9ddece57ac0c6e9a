"""The paper's reward (eq. ``reward``), raw and normalised to [0, 1].

The paper writes

    r_t = - sum_{p in E} L_{p,t} / P_{p,t}  -  penalty * dt * (P_{p,t} - P^ref_{p,t})^2

with ``E`` the set of lines (the same index as its current-limit constraint).  We read ``L_p / P_p``
as line ``p``'s flow over its capacity, i.e. Grid2Op's ``rho_p`` (the text calls it a load to
generation ratio, but summed over lines that is the loading ratio), and the second term as the
generators' deviation from their scheduled set-points ``P^ref`` (the time series plus redispatch):
with topology actions alone it is the share of the slack, small but not zero.

Raw values are negative and scale with the grid size, so ``r_thr = 0.3`` cannot mean anything for
them.  The normalised reward used for learning keeps the two terms and maps them to [0, 1]:

    loading_t  = (mean_p rho_p^k)^(1/k)               (power mean of the line loadings, k = 8)
    tracking_t = mean_g ((P_g - P^ref_g) / Pmax_g)^2
    r_t        = clip(1 - min(loading_t, rho_cap) / rho_cap - penalty * dt_h * tracking_t, 0, 1)

The power mean is a smooth maximum: still a sum over every line, as in the paper, but dominated by the
most loaded ones, so the reward falls as lines approach their limits (a grid whose every line sits at
30 % scores 0.7).  ``r_t = 0`` on a game over.  The order ``k`` was chosen by measurement: with
``k = 8`` the do-nothing agent gets ``r < 0.3`` on 0.7 % (ieee36), 3.0 % (ieee118) and 3.2 % (ieee14)
of its steps, the stressed minority that the LLM refiner's trigger ``r_thr = 0.3`` is meant for
(``k = 2`` flags none, the plain max flags 75-100 %).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from grid2op.Reward import BaseReward

from magrid.config import RewardConfig


def loading_term(rho: np.ndarray, order: float = 8.0) -> float:
    """Power mean ``(mean rho^k)^(1/k)`` of the line loadings: a smooth maximum (0 for no lines)."""
    rho = np.clip(np.asarray(rho, dtype=float), 0.0, None)
    if rho.size == 0:
        return 0.0
    return float(np.mean(rho**order) ** (1.0 / order))


def tracking_term(gen_p: np.ndarray, gen_p_ref: np.ndarray, gen_pmax: np.ndarray) -> float:
    """Mean squared deviation of the generators from their set-points, in units of their Pmax."""
    pmax = np.maximum(np.asarray(gen_pmax, dtype=float), 1e-6)
    return float(np.mean(((np.asarray(gen_p) - np.asarray(gen_p_ref)) / pmax) ** 2))


def normalised_reward(
    rho: np.ndarray,
    gen_p: np.ndarray,
    gen_p_ref: np.ndarray,
    gen_pmax: np.ndarray,
    dt_hours: float,
    config: RewardConfig,
) -> float:
    loading = min(loading_term(rho, config.loading_order), config.rho_cap) / config.rho_cap
    tracking = config.tracking_penalty * dt_hours * tracking_term(gen_p, gen_p_ref, gen_pmax)
    return float(np.clip(1.0 - loading - tracking, 0.0, 1.0))


def raw_reward(
    rho: np.ndarray, gen_p: np.ndarray, gen_p_ref: np.ndarray, dt_hours: float, penalty: float
) -> float:
    """The paper's eq. ``reward`` literally: ``-sum rho - penalty dt sum (P - P_ref)^2`` (MW^2)."""
    deviation = np.asarray(gen_p, dtype=float) - np.asarray(gen_p_ref, dtype=float)
    return float(-np.sum(np.clip(rho, 0, None)) - penalty * dt_hours * np.sum(deviation**2))


class PaperReward(BaseReward):
    """Grid2Op reward class for the paper's reward, normalised to [0, 1] by default.

    Use it as ``grid2op.make(..., reward_class=PaperReward)``; ``normalised=False`` gives the raw
    paper value.  It reads the backend's state after the step (no extra power flow).
    """

    def __init__(self, logger: Any = None, normalised: bool = True, config: RewardConfig | None = None):
        super().__init__(logger=logger)
        self.normalised = normalised
        self.config = config or RewardConfig()
        self.reward_min = 0.0 if normalised else -np.inf
        self.reward_max = 1.0 if normalised else 0.0

    def __call__(
        self, action: Any, env: Any, has_error: bool, is_done: bool, is_illegal: bool, is_ambiguous: bool
    ) -> float:
        if has_error:
            return float(self.reward_min) if self.normalised else -1e6
        rho = env.backend.get_relative_flow()
        gen_p, *_ = env.backend.generators_info()
        gen_p_ref = env._gen_activeprod_t_redisp  # scheduled set-points (time series + redispatch)
        dt_hours = env.delta_time_seconds / 3600.0
        if self.normalised:
            return normalised_reward(rho, gen_p, gen_p_ref, type(env).gen_pmax, dt_hours, self.config)
        return raw_reward(rho, gen_p, gen_p_ref, dt_hours, self.config.tracking_penalty)


def configured_reward_class(config: RewardConfig | None = None, normalised: bool = True) -> type[PaperReward]:
    """A :class:`PaperReward` subclass bound to ``config``: grid2op builds reward classes itself."""
    bound = config or RewardConfig()

    class ConfiguredPaperReward(PaperReward):
        def __init__(self, logger: Any = None) -> None:
            super().__init__(logger=logger, normalised=normalised, config=bound)

    return ConfiguredPaperReward
