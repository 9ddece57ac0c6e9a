"""Cheap look-ahead for topology search: a faster ``obs.simulate``, a direct power flow per candidate
and a DC screen of bus splits.

Where the time of a one-step look-ahead goes (``scripts/bench_step.py``): on these CPUs
``obs.simulate`` spends about 70 % of its time deep-copying the simulated observation it returns,
and only the rest in grid2op's forecast step and lightsim2grid's power flow.  :func:`simulate` runs
the same forecast step on the observation's own forecast environment and returns that environment's
observation without the copy, so searches that read a few numbers per candidate pay for physics,
not for copies.  The numbers are the ones ``obs.simulate`` gives (``tests/test_screening.py``).
:class:`ForecastGrid` goes further for the many candidates of one decision: keep simulated once,
its forecast network copied, and each candidate that copy with its buses through lightsim2grid's
power flows as grid2op's forecast step runs them (the protection's cascade included): grid2op's
numbers to the bit, or no answer where grid2op's step must decide (the candidate is then simulated).

:class:`DCScreen` ranks candidate bus configurations *before* any simulation, from the linearised
(DC) network: splitting a substation node ``s`` by moving the branch set ``M`` and the injection
``P_m`` to a second busbar is, in the DC model, the opening of a zero-impedance coupler between the
two busbars, whose pre-opening flow is ``f_c = sum_{k in M} f_k - P_m``.  With ``X`` the inverse of the
reduced susceptance Laplacian of the current (merged) network and ``g = sum_{k in M} b_k (e_s - e_j(k))``,
the Sherman-Morrison identity for the rank-two change of the Laplacian gives the new flows in closed
form (what the literature calls bus-split distribution factors)::

    D      = g' X g - sum_{k in M} b_k
    df_l   = -b_l ((X g)_p(l) - (X g)_q(l)) f_c / D          for every branch l = (p, q)
    df_k  += b_k f_c / D                                      for the moved branches (s -> j)

so every configuration of every substation costs a few vector operations.  The estimated loading of a
line is its observed AC flow plus the DC change, over its thermal rating at the observed voltage.
``D = 0`` means the split islands the second busbar; such configurations rank last.  A substation that
is already split is first merged (its own DC base state), then split again.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any, Final, Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from threadpoolctl import ThreadpoolController

from magrid.grid.actions import KEEP, ActionSets

_ISLAND = 1e-9  # |D| below this (relative to sum b_k): the moved busbar is cut off from the grid


@cache
def _blas() -> ThreadpoolController:
    """The loaded BLAS libraries, found once: ``threadpool_limits`` looks for them at every call
    (0.8 ms here, a tenth of a screen of every configuration).  Those loaded at the first screen:
    numpy's, which the screen's inverses use, is loaded with numpy."""
    return ThreadpoolController()


def simulate(obs: Any, action: Any) -> tuple[Any, float, bool, dict[str, Any]]:
    """``obs.simulate(action)`` (one step ahead) without the deep copy of the returned observation.

    The returned observation belongs to the forecast environment and is overwritten by the next
    simulation: read what you need from it before simulating again.  Falls back to
    ``obs.simulate`` when the observation lacks grid2op's forecast internals (another grid2op
    version, an observation loaded from disk).
    """
    forecast_env = getattr(obs, "_obs_env", None)
    injections = getattr(obs, "_forecasted_inj", None)
    cache = getattr(obs, "_forecasted_grid_act", None)
    if forecast_env is None or not injections or cache is None or len(injections) < 2:
        return obs.simulate(action)
    if 1 not in cache:
        timestamp, forecast = injections[1]
        cache[1] = {"timestamp": timestamp, "inj_action": obs.action_helper(forecast)}
    forecast_env.init(cache[1]["inj_action"], time_stamp=cache[1]["timestamp"], obs=obs, time_step=1)
    return forecast_env.simulate(action)


def ended(done: bool, info: dict[str, Any]) -> bool:
    """A simulation that ends the episode or that grid2op refused (illegal, ambiguous): a look-ahead
    counts either as a game over (it cannot be run as asked)."""
    return bool(done or info.get("exception") or info.get("is_illegal") or info.get("is_ambiguous"))


def simulated_rho(obs: Any, action: Any) -> np.ndarray | None:
    """Every line's loading one step after ``action`` (None if it ends the episode or is refused)."""
    sim_obs, _, done, info = simulate(obs, action)
    if ended(done, info):
        return None
    return np.array(sim_obs.rho, dtype=np.float32)  # a copy: grid2op reuses the simulated observation


def keep_forecast(obs: Any, action_space: Any) -> np.ndarray:
    """Every line's loading one step after doing nothing, all NaN where that ends the game: what the
    learned loading forecast (``sac.forecast``) is taught, from teacher data and training."""
    rho = simulated_rho(obs, action_space({}))
    return lines_or_nan(rho, int(type(obs).n_line))


def lines_or_nan(rho: np.ndarray | None, n_line: int) -> np.ndarray:
    """A simulated loading as :func:`keep_forecast` gives it: a float32 copy, all NaN for a game over."""
    return np.full(n_line, np.nan, np.float32) if rho is None else np.array(rho, dtype=np.float32)


def forecast_max(rho: np.ndarray) -> float:
    """The max loading of a :func:`keep_forecast` (inf where it is NaN: keep ends the game), as
    :func:`simulated_max_rho` gives it."""
    return float("inf") if np.isnan(rho).any() else float(rho.max())


def simulated_max_rho(obs: Any, action: Any) -> float:
    """Max line loading one step after ``action`` (inf if it ends the episode or is refused)."""
    rho = simulated_rho(obs, action)
    return float("inf") if rho is None else float(rho.max())


def best_reconnection(obs: Any, action_space: Any) -> tuple[Any, float] | None:
    """The reconnection of a disconnected line (cooldown over) with the lowest simulated max loading."""
    candidates = np.flatnonzero(
        ~np.asarray(obs.line_status) & (np.asarray(obs.time_before_cooldown_line) == 0)
    )
    best: tuple[Any, float] | None = None
    for line_id in candidates:
        action = action_space({"set_line_status": [(int(line_id), 1)]})
        score = simulated_max_rho(obs, action)
        if np.isfinite(score) and (best is None or score < best[1]):
            best = (action, score)
    return best


def reconnection_is_safe(obs: Any, action_space: Any, simulated: float, danger_rho: float) -> bool:
    """May safe mode run a reconnection whose simulated max loading is ``simulated``?  Where it stays
    below the danger threshold, or is no higher than keep's own forecast (the grid goes into danger
    anyway, and the line helps).  A line back in service adds capacity, but not always where the flows
    are: on ieee118 a reconnection out of danger forecast at max loading 1.96 against keep's 0.86 ran
    unchecked until 2026-12-25 and ended the game a step later (docs/results/reconnect-check/)."""
    return simulated < danger_rho or simulated <= simulated_max_rho(obs, action_space({}))


def safe_reconnection(obs: Any, action_space: Any, danger_rho: float) -> Any | None:
    """Safe mode's reconnection: the best one (:func:`best_reconnection`) where its simulation says it
    is safe (:func:`reconnection_is_safe`), else None.  Every agent's safe mode runs it, and a dataset's
    first use plays it to decide whether safe mode reconnects there at all."""
    found = best_reconnection(obs, action_space)
    if found is not None and reconnection_is_safe(obs, action_space, found[1], danger_rho):
        return found[0]
    return None


@dataclass(frozen=True)
class ForecastResult:
    """What a search reads of a simulated observation -- the loading and the element voltages
    (:meth:`~magrid.grid.safety.SafetyModel.indicators` reads these attributes) -- as grid2op's
    forecast step sets them, from one AC power flow of :class:`ForecastGrid` or copied from grid2op's
    simulated observation."""

    rho: np.ndarray  # float32, grid2op's obs.rho
    load_v: np.ndarray
    gen_v: np.ndarray
    v_or: np.ndarray
    v_ex: np.ndarray
    topo_vect: np.ndarray

    @classmethod
    def read(cls, sim_obs: Any) -> ForecastResult:
        """Copies of a simulated observation's arrays (grid2op overwrites it at the next simulation)."""
        return cls(*(np.array(getattr(sim_obs, name)) for name in _RESULT_FIELDS))

    @property
    def max_rho(self) -> float:
        return float(self.rho.max()) if self.rho.size else 0.0


def result_max_rho(result: ForecastResult | None) -> float:
    """The max loading of a look-ahead's result, inf where it ends the game (None), as
    :func:`simulated_max_rho` gives it."""
    return float("inf") if result is None else result.max_rho


_RESULT_FIELDS = ("rho", "load_v", "gen_v", "v_or", "v_ex", "topo_vect")
GAME_OVER: Final = "game over"  # ForecastGrid.direct: the power flow fails, so grid2op's step ends the game


class ForecastGrid:
    """One decision's look-ahead: keep simulated once, every candidate by lightsim2grid's power flows
    on keep's forecast network where that gives grid2op's answer, by grid2op's step where it cannot.

    Where the time of :func:`simulate` goes on ieee36 (2.4-3.5 ms a candidate here): grid2op's forecast
    step -- the forecast environment's reset from the observation, the action's bookkeeping, the
    observation's update -- and only 0.3 ms in the power flow.  Between two candidates of one decision
    only the topology differs: the forecast injections, maintenance, redispatching and the protection
    counters are the same.  So keep is simulated once, through grid2op (:attr:`keep`, which the caller
    reads instead of simulating keep again); its network (``backend._grid``, after the forecast step's
    first power flow) is copied, and each candidate is that copy with the candidate's buses
    (``update_topo``) run through grid2op's forecast step as the backend runs it: a DC power flow from
    a flat start (``initdc``), the same AC solver, iterations and tolerance, the same checks after it,
    then ``Backend.next_grid_state``'s cascade -- lines over the protection's thresholds disconnected
    and the power flow run again, until none trips.  The loading and voltages are read back as
    LightSimBackend reads them, in the same float32 arithmetic, so they are grid2op's numbers to the
    bit (``tests/test_screening.py``; a backend without ``initdc`` starts from keep's solution where
    grid2op starts from the last simulation's: the same to the solver's tolerance).

    :meth:`outcome` (any action) and :meth:`candidate` (an action set's configuration, without building
    grid2op's action) are the entries: :meth:`direct`'s answer where it has one, else grid2op's step
    (:func:`simulate`), so the fast path never changes an answer, it only skips work.  :meth:`direct`
    answers :data:`GAME_OVER` where a power flow fails as grid2op's would (it diverges, a load or
    generator is cut off, an angle runs away: grid2op's step ends the game), and None where grid2op's
    step must decide: a set-bus action on a substation in cooldown, on more substations than a step
    may change, past the substation's busbars or on a disconnected element, any other kind of action,
    and, for a backend that starts from its last solution (no ``initdc``), a failure or a cascade.
    ``available`` is False (every candidate through grid2op's step) with ``direct=False`` (to time
    without it), when keep's first power flow fails, when the backend is not lightsim2grid or detaches
    islands itself, or when grid2op's internals are not the ones read here.
    """

    def __init__(self, obs: Any, action_space: Any, direct: bool = True) -> None:
        self.obs, self.action_space, self.available = obs, action_space, False
        sim_obs, _, done, info = simulate(obs, action_space({}))
        #: keep's simulated loading and voltages, None where keep ends the game
        self.keep = None if ended(done, info) else ForecastResult.read(sim_obs)
        forecast_env = getattr(obs, "_obs_env", None)
        backend = getattr(forecast_env, "backend", None)
        if not direct or not hasattr(getattr(backend, "_grid", None), "update_topo"):
            return
        if getattr(backend, "_automatically_disconnect", False) or getattr(backend, "_next_pf_fails", None):
            return  # islands detached by the backend, or a failure it was told to fake: grid2op decides
        try:
            cascade = np.asarray(backend._disconnected_during_cf)
            # the protection's counters as the forecast step starts them (its own are after the step)
            self._counters = np.asarray(obs.timestep_protection_engaged, dtype=np.int64).copy()
            self._max_counter = np.asarray(forecast_env._nb_ts_max_protection_counter).copy()
            self._hard = np.asarray(forecast_env._hard_overflow_threshold).copy()
            self._soft = np.asarray(forecast_env._parameters.SOFT_OVERFLOW_THRESHOLD).copy()
            self._no_protection = bool(forecast_env._no_overflow_disconnection)
            self._max_it, self._tol, self._initdc = (
                int(backend.max_it),
                float(backend.tol),
                bool(backend.initdc),
            )
            self._stop_if_load_cut = bool(backend._stop_if_load_disco)
            self._stop_if_gen_cut = bool(backend._stop_if_gen_disco)
            self._stop_if_storage_cut = bool(backend._stop_if_storage_disco)
            self._has_storage = int(type(backend).n_storage) > 0
            self._n_bus = int(backend.V.shape[0])
            self._max_subs_changed = int(forecast_env._parameters.MAX_SUB_CHANGED)
            self._busbars = int(getattr(type(obs), "n_busbar_per_sub", 2))
        except AttributeError:  # another grid2op / lightsim2grid: simulate everything
            return
        if (cascade >= 0).any():  # keep's step tripped a line: a candidate starts from before that,
            sim_obs, done, info = self._unprotected_keep(obs, action_space, forecast_env)  # keep's first pass
        elif self.keep is None:
            return  # keep's first power flow failed: the network holds no solved state to start from
        if ended(done, info):
            return
        self.network = backend._grid.copy()
        self._v_start = backend.V.copy()
        self.n_powerline = len(self.network.get_lines())
        self.thermal = np.asarray(backend.get_thermal_limit(), dtype=np.float32).copy()
        self.topo = np.asarray(sim_obs.topo_vect, dtype=np.int32).copy()
        self.cooldown = np.asarray(obs.time_before_cooldown_sub).copy()
        self.element_sub = np.repeat(np.arange(int(type(obs).n_sub)), np.asarray(type(obs).sub_info))
        self.line_or_pos = np.asarray(type(obs).line_or_pos_topo_vect)
        self.line_ex_pos = np.asarray(type(obs).line_ex_pos_topo_vect)
        self.available = self.topo.shape == self.element_sub.shape and self.thermal.shape == (
            int(obs.n_line),
        )

    @staticmethod
    def _unprotected_keep(obs: Any, action_space: Any, forecast_env: Any) -> tuple[Any, bool, dict]:
        """Keep's forecast step without the protection: its first power flow, the state every
        candidate's forecast step starts its own protection from."""
        protected = forecast_env._no_overflow_disconnection
        forecast_env._no_overflow_disconnection = True
        try:
            sim_obs, _, done, info = simulate(obs, action_space({}))
        finally:
            forecast_env._no_overflow_disconnection = protected
        return sim_obs, done, info

    def outcome(self, action: Any) -> ForecastResult | None:
        """``action``'s simulated loading and voltages, None where it ends the game or grid2op refuses
        it: by :meth:`direct` where that answers, else by grid2op's step."""
        answer = self.direct(action)
        if answer is None:
            sim_obs, _, done, info = simulate(self.obs, action)
            return None if ended(done, info) else ForecastResult.read(sim_obs)
        return None if answer == GAME_OVER else answer

    def _two_sides(self, line: Any, trafo: Any, field: int) -> np.ndarray:
        """One result field of every grid2op line (power lines, then transformers), as float32."""
        values = np.empty(self.thermal.shape[0], dtype=np.float32)
        values[: self.n_powerline] = line[field]
        values[self.n_powerline :] = trafo[field]
        return values

    def direct(self, action: Any) -> ForecastResult | Literal["game over"] | None:
        """``action``'s outcome by one power flow: its loading and voltages, :data:`GAME_OVER`, or None
        where grid2op's step must decide (see the class docstring)."""
        if not self.available:
            return None
        injection, voltage, _, line, redispatch, storage, curtailment = action.get_types()
        if injection or voltage or line or redispatch or storage or curtailment:
            return None  # not a pure bus change
        if np.asarray(action.change_bus).any():
            return None  # read here as set-bus only
        return self._solve(np.asarray(action.set_bus))

    def candidate(self, sets: ActionSets, sub_id: int, index: int) -> ForecastResult | None:
        """:meth:`outcome` of configuration ``index`` of substation ``sub_id``
        (:meth:`ActionSets.to_action`), without building grid2op's action unless grid2op's step must
        decide: a search's many candidates skip the action's bookkeeping."""
        answer = None
        if self.available and index != KEEP:
            sub = sets.subs[sub_id]
            set_bus = np.zeros(self.topo.shape[0], dtype=np.int32)
            set_bus[sub.start : sub.start + len(sub.elements)] = sets.set_bus_vector(sub_id, index, self.obs)
            answer = self._solve(set_bus)
        if answer is None:
            return self.outcome(sets.to_action(self.action_space, sub_id, index, self.obs))
        return None if answer == GAME_OVER else answer

    def _solve(self, set_bus: np.ndarray) -> ForecastResult | Literal["game over"] | None:
        """:meth:`direct` of a set-bus vector (0: leave the element alone): grid2op's forecast step
        (``Backend.next_grid_state``) on a copy of keep's network -- a power flow, then while the
        protection trips lines, their disconnection and another power flow."""
        moved = set_bus != 0
        if (set_bus[moved] < 0).any() or (self.topo[moved] < 0).any():
            return None  # a disconnection or a disconnected element: grid2op's line bookkeeping
        if (set_bus[moved] > self._busbars).any():
            return None  # ambiguous: grid2op refuses it
        touched = np.unique(self.element_sub[moved])
        if (self.cooldown[touched] > 0).any() or touched.size > self._max_subs_changed:
            return None  # illegal: grid2op refuses it
        topo = self.topo.copy()
        topo[moved] = set_bus[moved]
        network = self.network.copy()
        network.update_topo(moved, topo)
        flows = self._power_flow(network)
        if flows is None:
            # grid2op's game over only from the start grid2op takes (initdc); from keep's solution
            # (no initdc) it might be the start's fault, so grid2op's step decides
            return GAME_OVER if self._initdc else None
        if not self._no_protection:
            counters = self._counters.copy()
            counted = np.zeros(counters.shape, dtype=bool)  # a line's counter runs once a step
            while True:  # Backend.next_grid_state's cascade
                a_or, status = flows[0], flows[5]
                trip = (a_or > self._hard * self.thermal) & status
                soft = (a_or > self._soft * self.thermal) & status & ~counted
                counters[soft] += 1
                counted |= soft
                trip |= (counters > self._max_counter) & status
                if not trip.any():
                    break
                if not self._initdc:
                    return None  # grid2op's next power flow starts from this one's solution
                for line in np.flatnonzero(trip):
                    if line < self.n_powerline:
                        network.deactivate_powerline(int(line))
                    else:
                        network.deactivate_trafo(int(line) - self.n_powerline)
                topo[self.line_or_pos[trip]] = -1
                topo[self.line_ex_pos[trip]] = -1
                flows = self._power_flow(network)
                if flows is None:
                    return GAME_OVER
        a_or, v_or, v_ex, load_v, gen_v, _ = flows
        return ForecastResult(np.divide(a_or, self.thermal), load_v, gen_v, v_or, v_ex, topo)

    def _power_flow(self, network: Any) -> tuple[np.ndarray, ...] | None:
        """LightSimBackend.runpf on ``network``: the start it takes, its solver and the checks after it,
        read back as ``_fetch_grid_data`` reads them (float32): ``(a_or, v_or, v_ex, load_v, gen_v,
        line status)``, or None where grid2op's power flow fails (the step's game over)."""
        if self._initdc:  # a DC start from a flat voltage profile
            network.deactivate_result_computation()
            start = network.dc_pf(np.ones(self._n_bus, dtype=complex), self._max_it, self._tol)
            network.reactivate_result_computation()
            if start.shape[0] == 0:
                return None
        else:
            start = self._v_start.copy()
        if network.ac_pf(start, self._max_it, self._tol).shape[0] == 0:
            return None
        lines_1, trafos_1 = network.get_line_res1_full(), network.get_trafo_res1_full()
        lines_2, trafos_2 = network.get_line_res2_full(), network.get_trafo_res2_full()
        a_or = self._two_sides(lines_1, trafos_1, 3)
        a_or *= 1000.0  # kA in lightsim2grid, A in grid2op (the backend's own float32 product)
        v_or, v_ex = self._two_sides(lines_1, trafos_1, 2), self._two_sides(lines_2, trafos_2, 2)
        for values in (a_or, v_or, v_ex):
            values[~np.isfinite(values)] = 0.0
        load_v = np.asarray(network.get_loads_res_full()[2], dtype=np.float32)
        gen_v = np.asarray(network.get_gen_res_full()[2], dtype=np.float32)
        if self._stop_if_load_cut and ((~np.isfinite(load_v)) | (load_v <= 0)).any():
            return None
        if self._stop_if_gen_cut and ((~np.isfinite(gen_v)) | (gen_v <= 0)).any():
            return None
        if self._has_storage and self._stop_if_storage_cut:
            storage_v = np.asarray(network.get_storages_res_full()[2], dtype=np.float32)
            storage_v[storage_v == -1.0] = 0.0
            active = np.abs(network.get_storage_target_p()) > 0.0
            if (((~np.isfinite(storage_v)) | (storage_v <= 0)) & active).any():
                return None
        theta = [self._two_sides(lines_1, trafos_1, 4), self._two_sides(lines_2, trafos_2, 4)]
        if any((np.abs(t) >= 1e6).any() for t in theta):
            return None
        status = np.concatenate([network.get_lines_status(), network.get_trafo_status()]).astype(bool)
        return a_or, v_or, v_ex, load_v, gen_v, status


def branch_susceptances(env: Any) -> np.ndarray | None:
    """DC susceptance of every grid2op line (lines then transformers, as lightsim2grid orders them).

    ``None`` when the backend is not lightsim2grid: the screen is then unavailable and searches
    simulate every candidate.
    """
    model = getattr(getattr(env, "backend", None), "_grid", None)
    if model is None or not hasattr(model, "get_lines"):
        return None
    lines, trafos = model.get_lines(), model.get_trafos()
    values = [lines[i].ydc_12 for i in range(len(lines))] + [trafos[i].ydc_12 for i in range(len(trafos))]
    susceptance = -np.real(np.asarray(values, dtype=complex))
    if susceptance.shape != (int(env.n_line),):
        return None
    return np.where(np.abs(susceptance) > 0, np.abs(susceptance), 1e-6)


@dataclass(frozen=True)
class _DCState:
    """The DC network of one topology: node of each line end, ``X`` and the flows it gives."""

    node_or: np.ndarray  # (n_line,) node index of each origin end, -1 when the line is out
    node_ex: np.ndarray
    x_matrix: np.ndarray  # (n_node, n_node) inverse reduced Laplacian (slack row/column zero)
    flow: np.ndarray  # (n_line,) DC flow origin -> extremity (0 for lines out)


class DCScreen:
    """Estimated max loading of every candidate configuration, from the linearised network."""

    def __init__(self, env: Any, action_sets: ActionSets, susceptance: np.ndarray | None = None) -> None:
        cls = type(env)
        self.sets = action_sets
        self.n_sub = int(cls.n_sub)
        self.susceptance = branch_susceptances(env) if susceptance is None else susceptance
        self.load_pos = np.asarray(cls.load_pos_topo_vect)
        self.gen_pos = np.asarray(cls.gen_pos_topo_vect)
        self.storage_pos = np.asarray(cls.storage_pos_topo_vect)
        self.load_sub = np.asarray(cls.load_to_subid)
        self.gen_sub = np.asarray(cls.gen_to_subid)
        self.storage_sub = np.asarray(cls.storage_to_subid)
        self.line_or_pos = np.asarray(cls.line_or_pos_topo_vect)
        self.line_ex_pos = np.asarray(cls.line_ex_pos_topo_vect)
        self.line_or_sub = np.asarray(cls.line_or_to_subid)
        self.line_ex_sub = np.asarray(cls.line_ex_to_subid)

    @property
    def available(self) -> bool:
        return self.susceptance is not None

    # -- the DC network of a topology vector ---------------------------------------------------------
    def _node(self, sub: np.ndarray, bus: np.ndarray) -> np.ndarray:
        return np.where(bus > 0, sub + (bus - 1) * self.n_sub, -1)

    @staticmethod
    def _element_powers(obs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Injections of generators, loads and storage units (MW), balanced.

        The AC losses are spread over the generators in proportion to their output, so the DC
        network needs no slack node and its flows do not depend on which node would have been one.
        """
        gen = np.asarray(obs.gen_p, dtype=float)
        load = -np.asarray(obs.load_p, dtype=float)
        storage = -np.asarray(obs.storage_power, dtype=float)
        produced = gen.clip(min=0).sum()
        if produced > 0:
            gen = gen - (gen.sum() + load.sum() + storage.sum()) * gen.clip(min=0) / produced
        return gen, load, storage

    def _injections(self, obs: Any, topo: np.ndarray, n_node: int) -> np.ndarray:
        injection = np.zeros(n_node)
        for pos, sub, power in zip(
            (self.gen_pos, self.load_pos, self.storage_pos),
            (self.gen_sub, self.load_sub, self.storage_sub),
            self._element_powers(obs),
            strict=True,
        ):
            if len(pos) == 0:
                continue
            node = self._node(sub, topo[pos])
            on = node >= 0
            np.add.at(injection, node[on], power[on])
        return injection

    def dc_state(self, obs: Any, topo: np.ndarray) -> _DCState:
        """X and the DC flows of ``topo`` (a topology vector) with the injections of ``obs``."""
        n_node = 2 * self.n_sub
        node_or = self._node(self.line_or_sub, topo[self.line_or_pos])
        node_ex = self._node(self.line_ex_sub, topo[self.line_ex_pos])
        on = (node_or >= 0) & (node_ex >= 0)
        node_or, node_ex = np.where(on, node_or, -1), np.where(on, node_ex, -1)
        b = self.susceptance
        laplacian = np.zeros((n_node, n_node))
        np.add.at(laplacian, (node_or[on], node_or[on]), b[on])
        np.add.at(laplacian, (node_ex[on], node_ex[on]), b[on])
        np.add.at(laplacian, (node_or[on], node_ex[on]), -b[on])
        np.add.at(laplacian, (node_ex[on], node_or[on]), -b[on])
        injection = self._injections(obs, topo, n_node)
        component = self._main_component(laplacian)
        slack = component[int(np.argmax(np.diag(laplacian)[component]))]
        keep = component[component != slack]
        x_matrix = np.zeros((n_node, n_node))
        if keep.size:
            x_matrix[np.ix_(keep, keep)] = np.linalg.inv(laplacian[np.ix_(keep, keep)])
        inside = np.zeros(n_node, dtype=bool)
        inside[component] = True
        injection[~inside] = 0.0
        injection[slack] -= injection.sum()  # only an island's injections are left to balance
        theta = x_matrix @ injection
        live = on & inside[np.maximum(node_or, 0)] & inside[np.maximum(node_ex, 0)]
        flow = np.where(live, b * (theta[np.maximum(node_or, 0)] - theta[np.maximum(node_ex, 0)]), 0.0)
        node_or, node_ex = np.where(live, node_or, -1), np.where(live, node_ex, -1)
        return _DCState(node_or, node_ex, x_matrix, flow)

    @staticmethod
    def _main_component(laplacian: np.ndarray) -> np.ndarray:
        """Nodes of the largest connected component (by node count)."""
        adjacent = (laplacian != 0) & ~np.eye(len(laplacian), dtype=bool)
        _, label = connected_components(csr_matrix(adjacent), directed=False)
        used = adjacent.any(axis=1)
        sizes = np.bincount(label[used], minlength=label.max() + 1)
        return np.flatnonzero(used & (label == int(np.argmax(sizes))))

    # -- flows after each configuration of one substation --------------------------------------------
    def split_flows(
        self, obs: Any, sub_id: int, configs: np.ndarray, state: _DCState | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """DC flows ``(n_configs, n_line)`` after each configuration of ``sub_id``, and the no-op rows.

        ``configs`` are busbar vectors (1 or 2 per element, grid2op order); disconnected elements are
        left where they are.  A row is a no-op when the configuration equals the current topology
        of the substation up to the busbar swap.
        """
        sub = self.sets.subs[sub_id]
        topo = np.asarray(obs.topo_vect).copy()
        part = topo[sub.start : sub.start + len(sub.elements)]
        connected = part > 0
        moved = (configs == 2) & connected
        current = part == 2
        no_op = ActionSets.unchanged_configs(obs, sub, configs)
        # the merged substation: the state every configuration starts from
        merged = state if state is not None and not current.any() else None
        if merged is None:
            topo[sub.start : sub.start + len(sub.elements)] = np.where(connected, 1, part)
            merged = self.dc_state(obs, topo)
        s = sub_id  # node of busbar 1
        lines = [(i, e) for i, e in enumerate(sub.elements) if e.is_line]
        flows = np.repeat(merged.flow[None], len(configs), axis=0)
        if not lines:
            return flows, no_op
        slot = np.array([i for i, _ in lines])
        line_id = np.array([e.index for _, e in lines])
        sign = np.array([1.0 if e.kind == "line_or" else -1.0 for _, e in lines])
        far = np.where(sign > 0, merged.node_ex[line_id], merged.node_or[line_id])
        alive = far >= 0
        b = self.susceptance[line_id] * alive
        x = merged.x_matrix
        weights = b[:, None] * (x[s][None, :] - x[np.maximum(far, 0)])  # (n_lines_at_s, n_node)
        moved_lines = moved[:, slot] & alive[None, :]
        xg = moved_lines.astype(float) @ weights  # (n_cfg, n_node)
        g_x_g = (moved_lines * b[None, :] * (xg[:, [s]] - xg[:, np.maximum(far, 0)])).sum(axis=1)
        beta = (moved_lines * b[None, :]).sum(axis=1)
        out_flow = sign * merged.flow[line_id]  # from s towards the far end
        injection = self._sub_injections(obs, sub)
        moved_injections = (moved & ~_line_mask(sub)).astype(float)
        coupler = (moved_lines * out_flow[None, :]).sum(axis=1) - moved_injections @ injection
        denominator = g_x_g - beta
        # nothing moved to busbar 2, or everything (the swap): the merged substation itself, no split
        merged_rows = ~moved.any(axis=1) | (moved == connected[None, :]).all(axis=1)
        islanded = (np.abs(denominator) <= _ISLAND * np.maximum(beta, 1e-12)) & ~merged_rows
        unsplit = islanded | merged_rows
        factor = np.where(unsplit, 0.0, coupler / np.where(unsplit, 1.0, denominator))
        node_or, node_ex = np.maximum(merged.node_or, 0), np.maximum(merged.node_ex, 0)
        live = (merged.node_or >= 0).astype(float)
        delta = -(xg[:, node_or] - xg[:, node_ex]) * (self.susceptance * live)[None, :] * factor[:, None]
        delta[:, line_id] += moved_lines * (sign * b)[None, :] * factor[:, None]
        flows = flows + delta
        flows[islanded & ~no_op] = np.inf
        return flows, no_op

    def _sub_injections(self, obs: Any, sub: Any) -> np.ndarray:
        """Power injected into the node by each element of ``sub`` (0 for lines), MW, balanced."""
        powers = dict(zip(("gen", "load", "storage"), self._element_powers(obs), strict=True))
        values = np.zeros(len(sub.elements))
        for i, element in enumerate(sub.elements):
            if element.kind in powers:
                values[i] = float(powers[element.kind][element.index])
        return values

    # -- ranking ---------------------------------------------------------------------------------------
    def estimated_max_rho(self, obs: Any, candidates: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
        """Estimated max loading after each ``(sub_id, index)`` candidate (inf: islands a busbar), and
        whether each equals the current topology.

        BLAS is held to one thread: these are small matrices, and on a busy machine multi-threaded
        OpenBLAS turned a 0.8 ms inverse into 120 ms.
        """
        with _blas().limit(limits=1, user_api="blas"):
            return self._estimate(obs, candidates)

    def _estimate(self, obs: Any, candidates: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
        estimate = np.full(len(candidates), np.inf)
        unchanged = np.zeros(len(candidates), dtype=bool)
        if not candidates:
            return estimate, unchanged
        topo = np.asarray(obs.topo_vect)
        current = self.dc_state(obs, topo)
        p_or, q_or = np.asarray(obs.p_or, dtype=float), np.asarray(obs.q_or, dtype=float)
        rating = np.sqrt(3.0) * np.asarray(obs.v_or, dtype=float) * np.asarray(obs.thermal_limit) / 1000.0
        rho = np.asarray(obs.rho, dtype=float)
        on = rating > 0
        by_sub: dict[int, list[tuple[int, int]]] = {}
        for position, (sub_id, index) in enumerate(candidates):
            by_sub.setdefault(sub_id, []).append((position, index))
        for sub_id, rows in by_sub.items():
            positions = [p for p, _ in rows]
            indices = [i for _, i in rows]
            configs = np.stack([self.sets.subs[sub_id].config(i) for i in indices])
            flows, no_op = self.split_flows(obs, sub_id, configs, current)
            change = flows - current.flow[None, :]
            loading = np.sqrt((p_or[None, :] + change) ** 2 + q_or[None, :] ** 2)
            est = np.where(on[None, :], loading / np.where(on, rating, 1.0)[None, :], rho[None, :])
            best = np.max(np.where(np.isfinite(est), est, np.inf), axis=1)
            best[no_op] = float(rho.max())
            estimate[positions] = best
            unchanged[positions] = no_op
        return estimate, unchanged

    def rank(self, obs: Any, candidates: list[tuple[int, int]]) -> list[tuple[int, int, float]]:
        """``candidates`` as ``(sub_id, index, estimated max rho)``, most promising first.

        Configurations equal to the current topology are dropped (they change nothing).  Ties keep
        the candidates' order, so the ranking is deterministic.
        """
        estimate, unchanged = self.estimated_max_rho(obs, candidates)
        order = np.argsort(estimate, kind="stable")
        changes = np.array([index != KEEP for _, index in candidates], dtype=bool) & ~unchanged
        ranked = zip(order.tolist(), estimate[order].tolist(), strict=True)
        return [(*candidates[i], value) for i, value in ranked if changes[i]]


def _line_mask(sub: Any) -> np.ndarray:
    return np.array([e.is_line for e in sub.elements])
