"""Safety indicators of a grid state and the metrics built from them.

* ``C_v`` (paper eq. P_voltage): fraction of energised buses whose per-unit voltage lies outside the
  grid's band.  A *bus* is a (substation, busbar) pair with at least one connected element; its voltage
  is read from the elements on it (loads, generators, line ends), since Grid2Op observations carry
  element voltages in kV, and divided by the substation's nominal voltage.
* ``C_l`` (paper eq. P_overload): fraction of lines with ``rho > 1`` (flow above the thermal limit).
* ``C = a_v C_v + a_l C_l`` (paper eq. safety_cost).

The episode metrics (:class:`MetricAccumulator`) are the paper's: survival steps, summed reward,
overload rate (% of steps with at least one overloaded line), voltage-violation rate (% of steps with
at least one bus out of band) and ``SafetyCost = 0.9 overload + 0.1 voltage``.  This is the one
implementation of them; evaluation and training logs both use it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from magrid.config import SafetyConfig, VoltageBand

SAFETY_COST_WEIGHTS = (0.9, 0.1)  # (overload, voltage): the paper's metric, fixed on purpose


@dataclass(frozen=True)
class Indicators:
    """Safety indicators of one state."""

    cost_voltage: float  # C_v
    cost_overload: float  # C_l
    cost: float  # C = a_v C_v + a_l C_l
    any_overload: bool
    any_voltage_violation: bool
    max_rho: float

    @property
    def metric_cost(self) -> float:
        """This step's share of the SafetyCost metric: 0.9 if any line is overloaded, plus 0.1 if any bus
        is out of band.  The paper's ``cost`` is mostly voltage (a_v = 0.9), the metric mostly overloads."""
        w_overload, w_voltage = SAFETY_COST_WEIGHTS
        return w_overload * self.any_overload + w_voltage * self.any_voltage_violation


class SafetyModel:
    """Computes bus voltages and indicators for one grid, from observations.

    Nominal voltages are read once from the backend (they do not change with topology), so the
    per-step work is a few vectorised numpy operations.
    """

    def __init__(self, env: Any, band: VoltageBand, weights: SafetyConfig | None = None) -> None:
        self.band = band
        self.weights = weights or SafetyConfig()
        cls = type(env)
        self.n_sub = int(cls.n_sub)
        backend = env.backend
        sub_kv = np.zeros(self.n_sub)
        for to_sub, to_kv in (
            (cls.line_or_to_subid, backend.lines_or_pu_to_kv),
            (cls.line_ex_to_subid, backend.lines_ex_pu_to_kv),
            (cls.load_to_subid, backend.load_pu_to_kv),
            (cls.gen_to_subid, backend.prod_pu_to_kv),
        ):
            sub_kv[np.asarray(to_sub)] = np.asarray(to_kv, dtype=float)
        if np.any(sub_kv <= 0):
            raise ValueError("could not read the nominal voltage of every substation from the backend")
        self.sub_kv = sub_kv
        self._load_pos = np.asarray(cls.load_pos_topo_vect)
        self._gen_pos = np.asarray(cls.gen_pos_topo_vect)
        self._or_pos = np.asarray(cls.line_or_pos_topo_vect)
        self._ex_pos = np.asarray(cls.line_ex_pos_topo_vect)
        self._pos_sub = np.repeat(np.arange(self.n_sub), np.asarray(cls.sub_info))
        self._dim_topo = int(cls.dim_topo)
        self._last_obs: Any = None  # the graph builder and the indicators read the same step's voltages
        self._last_stamp: tuple[bytes, bytes] | None = None
        self._last_voltages: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0, dtype=int))
        self._last_bus_pu = np.zeros((self.n_sub, 2))

    def bus_voltages_pu(self, obs: Any) -> tuple[np.ndarray, np.ndarray]:
        """Per-unit voltage of every energised bus, and each bus's substation.

        Buses are indexed ``2 * sub + (busbar - 1)`` internally; only energised ones are returned.
        """
        # an observation object can be reused for another state (a simulation's result is the forecast
        # environment's own observation, overwritten by the next one), so identity alone is not enough
        stamp = (np.asarray(obs.v_or).tobytes(), np.asarray(obs.topo_vect).tobytes())
        if obs is self._last_obs and stamp == self._last_stamp:
            return self._last_voltages
        v_elem = np.full(self._dim_topo, np.nan)
        v_elem[self._load_pos] = obs.load_v
        v_elem[self._gen_pos] = obs.gen_v
        v_elem[self._or_pos] = obs.v_or
        v_elem[self._ex_pos] = obs.v_ex
        topo = np.asarray(obs.topo_vect)
        ok = (topo > 0) & np.isfinite(v_elem) & (v_elem > 0)
        bus = 2 * self._pos_sub[ok] + (topo[ok] - 1)
        v_bus = np.zeros(2 * self.n_sub)
        v_bus[bus] = v_elem[ok]  # elements of one bus share its voltage: any of them will do
        energised = np.flatnonzero(v_bus > 0)
        subs = energised // 2
        self._last_obs, self._last_stamp = obs, stamp
        self._last_voltages = (v_bus[energised] / self.sub_kv[subs], subs)
        self._last_bus_pu = v_bus.reshape(self.n_sub, 2) / self.sub_kv[:, None]
        return self._last_voltages

    @property
    def last_bus_pu(self) -> np.ndarray:
        """Per substation and bus (``(n_sub, 2)``), the per-unit voltage of the observation last read
        (0 where a bus is not energised): what the prompt lists, without reading the grid again."""
        return self._last_bus_pu

    def substation_voltage_range(self, obs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per substation: lowest and highest per-unit bus voltage (0 where not energised), bus count."""
        self.bus_voltages_pu(obs)
        per_bus = self._last_bus_pu
        on = per_bus > 0
        low = np.where(on, per_bus, np.inf).min(axis=1)
        high = per_bus.max(axis=1)
        count = on.sum(axis=1)
        low[count == 0] = 0.0
        return low, high, count

    def indicators(self, obs: Any) -> Indicators:
        v_pu, _ = self.bus_voltages_pu(obs)
        out_of_band = (v_pu < self.band.low) | (v_pu > self.band.high)
        cost_voltage = float(out_of_band.mean()) if v_pu.size else 0.0
        rho = np.asarray(obs.rho, dtype=float)
        overloaded = rho > 1.0
        cost_overload = float(overloaded.mean())
        cost = self.weights.a_v * cost_voltage + self.weights.a_l * cost_overload
        return Indicators(
            cost_voltage,
            cost_overload,
            float(cost),
            bool(overloaded.any()),
            bool(out_of_band.any()),
            float(rho.max()) if rho.size else 0.0,
        )

    def many_indicators(self, states: Sequence[Any]) -> list[Indicators]:
        """:meth:`indicators` of many states at once, the same numbers bit for bit: a search's
        candidates (the shield's 16 to 144 a decision) cost one pass of numpy over a stacked array
        instead of one pass each (0.13 ms each on ieee36-neurips here, most of it per-call overhead).
        Reads the states' arrays only; the last-read cache of :meth:`bus_voltages_pu` is left alone."""
        if not states:
            return []
        n = len(states)
        v_elem = np.full((n, self._dim_topo), np.nan)
        for pos, name in (
            (self._load_pos, "load_v"),
            (self._gen_pos, "gen_v"),
            (self._or_pos, "v_or"),
            (self._ex_pos, "v_ex"),
        ):
            v_elem[:, pos] = np.stack([np.asarray(getattr(state, name)) for state in states])
        topo = np.stack([np.asarray(state.topo_vect) for state in states])
        rows, positions = np.nonzero((topo > 0) & np.isfinite(v_elem) & (v_elem > 0))
        v_bus = np.zeros((n, 2 * self.n_sub))
        bus = 2 * self._pos_sub[positions] + (topo[rows, positions] - 1)
        v_bus[rows, bus] = v_elem[rows, positions]  # row by row in position order, as indicators does
        energised = v_bus > 0
        v_pu = v_bus / np.repeat(self.sub_kv, 2)[None, :]
        out_of_band = ((v_pu < self.band.low) | (v_pu > self.band.high)) & energised
        buses = energised.sum(axis=1)
        cost_voltage = np.where(buses > 0, out_of_band.sum(axis=1) / np.maximum(buses, 1), 0.0)
        rho = np.stack([np.asarray(state.rho, dtype=float) for state in states])
        overloaded = rho > 1.0
        cost_overload = overloaded.mean(axis=1)
        max_rho = rho.max(axis=1) if rho.shape[1] else np.zeros(n)
        return [
            Indicators(
                float(cost_voltage[i]),
                float(cost_overload[i]),
                float(self.weights.a_v * float(cost_voltage[i]) + self.weights.a_l * float(cost_overload[i])),
                bool(overloaded[i].any()),
                bool(out_of_band[i].any()),
                float(max_rho[i]),
            )
            for i in range(n)
        ]


def safety_cost_metric(overload_rate_pct: float, voltage_rate_pct: float) -> float:
    """The paper's SafetyCost = 0.9 OverloadRate + 0.1 ViolationRate (both in %)."""
    w_overload, w_voltage = SAFETY_COST_WEIGHTS
    return w_overload * overload_rate_pct + w_voltage * voltage_rate_pct


@dataclass
class MetricAccumulator:
    """Accumulates one episode's metrics step by step.

    ``survival_steps`` counts every ``env.step`` played, the one that ends in a game over included,
    as ``grid2op.Runner`` does.  The state reached by a game-over step carries no meaningful flows, so
    it adds to neither rate: rates are over the steps that reached a valid state.
    """

    episode_length: int
    steps: int = 0
    reward: float = 0.0
    overload_steps: int = 0
    voltage_steps: int = 0
    cost_sum: float = 0.0
    valid_steps: int = 0
    decision_seconds: float = 0.0
    game_over: bool = False

    def add(self, reward: float, indicators: Indicators | None, decision_seconds: float = 0.0) -> None:
        """Record one environment step; ``indicators=None`` for the game-over step."""
        self.steps += 1
        self.reward += float(reward)
        self.decision_seconds += decision_seconds
        if indicators is None:
            self.game_over = True
            return
        self.valid_steps += 1
        self.overload_steps += indicators.any_overload
        self.voltage_steps += indicators.any_voltage_violation
        self.cost_sum += indicators.cost

    def summary(self) -> dict[str, float]:
        steps = max(self.valid_steps, 1)
        overload = 100.0 * self.overload_steps / steps
        voltage = 100.0 * self.voltage_steps / steps
        return {
            "survival_steps": self.steps,
            "episode_length": self.episode_length,
            "reward": self.reward,
            "overload_rate": overload,
            "voltage_violation_rate": voltage,
            "safety_cost": safety_cost_metric(overload, voltage),
            "mean_cost": self.cost_sum / steps,
            "decision_ms": 1000.0 * self.decision_seconds / max(self.steps, 1),
        }
