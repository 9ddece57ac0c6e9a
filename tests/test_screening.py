"""The fast look-ahead: simulate() gives obs.simulate's numbers, ForecastGrid gives simulate's (or
leaves the candidate to it), the DC screen's closed form is exact."""

from __future__ import annotations

import numpy as np
import pytest

from magrid.agents.references import ExhaustiveGreedyAgent, GreedyExpertAgent
from magrid.config import ExpertConfig
from magrid.grid.actions import KEEP, load_action_sets
from magrid.grid.make import make_env, reset_episode
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import GAME_OVER, DCScreen, ForecastGrid, ended, simulate


@pytest.fixture(scope="module")
def state14(env14, grid14):
    sets = load_action_sets(env14, "ieee14")
    obs = reset_episode(env14, grid14.splits.train[0], seed=0)
    for _ in range(5):
        obs, *_ = env14.step(env14.action_space({}))
    return env14, sets, obs


def _some_actions(env, sets, obs, per_sub=3):
    for sub_id in sets.sub_ids:
        legal = [int(i) for i in np.flatnonzero(sets.legal_mask(obs, sub_id)) if i != KEEP]
        for index in legal[:per_sub]:
            yield sub_id, index, sets.to_action(env.action_space, sub_id, index, obs)


def test_simulate_gives_the_numbers_of_obs_simulate(state14):
    env, sets, obs = state14
    checked = 0
    for _, _, action in _some_actions(env, sets, obs):
        slow_obs, slow_reward, slow_done, _ = obs.simulate(action)
        fast_obs, fast_reward, fast_done, _ = simulate(obs, action)
        assert fast_done == slow_done and fast_reward == slow_reward
        if not slow_done:
            np.testing.assert_array_equal(fast_obs.rho, slow_obs.rho)
            np.testing.assert_array_equal(fast_obs.topo_vect, slow_obs.topo_vect)
        checked += 1
    assert checked > 10


@pytest.fixture(scope="module")
def tight14(grid14):
    """ieee14 with thermal limits cut to 60 %: doing nothing overloads lines, their protection
    counters run, some lines trip, and some candidates would trip more."""
    env = make_env(grid14)
    env.set_thermal_limit(0.6 * np.asarray(env.get_thermal_limit()))
    yield env, load_action_sets(env, "ieee14"), SafetyModel(env, grid14.voltage_band)
    env.close()


def _states(env, grid, steps):
    obs = reset_episode(env, grid.splits.train[0], seed=0)
    states = [obs.copy()]
    for _ in range(steps):
        obs, _, done, _ = env.step(env.action_space({}))
        if done:
            break
        states.append(obs.copy())
    return states


@pytest.mark.parametrize("grid_state", ["quiet", "tight"])
def test_forecast_grid_gives_simulates_numbers_to_the_bit_or_leaves_the_candidate_to_it(
    state14, tight14, grid14, grid_state
):
    """Every legal configuration of every substation: the direct power flow's loading, element
    voltages and safety indicators are grid2op's forecast step's, bit for bit; its game over is
    grid2op's game over; else it answers None, and it does wherever grid2op's step trips a line (the
    protection's second power flow), so the shield and the expert decide exactly as they did with
    grid2op's step alone.  ``outcome`` (the direct answer, else grid2op's step) is grid2op's answer, and
    so is ``candidate`` (the same by substation and index)."""
    if grid_state == "quiet":
        env, sets, obs = state14
        states, safety = [obs], SafetyModel(env, grid14.voltage_band)
    else:
        env, sets, safety = tight14
        states = _states(env, grid14, 40)  # overloads, their counters running, and keep's own trips
    answered = tripped = ended_ = game_overs = cascades = keep_trips = 0
    for obs in states:
        forecast = ForecastGrid(obs, env.action_space)
        sim_obs, _, done, info = simulate(obs, env.action_space({}))
        assert (forecast.keep is None) == ended(done, info)
        # keep's own step trips a line: the candidates start from keep's first power flow
        keep_trips += forecast.available and (np.asarray(info.get("disc_lines", [])) >= 0).any()
        if forecast.keep is not None:
            np.testing.assert_array_equal(forecast.keep.rho, sim_obs.rho)
        for sub_id in sets.sub_ids:
            for index in np.flatnonzero(sets.legal_mask(obs, sub_id)):
                if index == KEEP:
                    continue
                action = sets.to_action(env.action_space, sub_id, int(index), obs)
                fast = forecast.direct(action)
                outcome = forecast.outcome(action)
                sim_obs, _, done, info = simulate(obs, action)
                trips = not done and (np.asarray(info.get("disc_lines", [])) >= 0).any()
                tripped += bool(trips)
                ended_ += bool(done)
                by_index = forecast.candidate(sets, sub_id, int(index))  # no grid2op action built
                assert (outcome is None) == (by_index is None) == ended(done, info)
                if outcome is not None:
                    np.testing.assert_array_equal(outcome.rho, sim_obs.rho)
                    np.testing.assert_array_equal(outcome.topo_vect, sim_obs.topo_vect)
                    np.testing.assert_array_equal(by_index.rho, sim_obs.rho)
                    np.testing.assert_array_equal(by_index.topo_vect, sim_obs.topo_vect)
                if fast is None:
                    continue
                assert forecast.available
                if fast == GAME_OVER:
                    assert done
                    game_overs += 1
                    continue
                assert not done
                cascades += bool(trips)
                np.testing.assert_array_equal(fast.rho, sim_obs.rho)
                for name in ("load_v", "gen_v", "v_or", "v_ex", "topo_vect"):
                    np.testing.assert_array_equal(getattr(fast, name), getattr(sim_obs, name), err_msg=name)
                assert safety.indicators(fast) == safety.indicators(sim_obs)
                answered += 1
    assert answered > 30  # the fast path is taken, not always refused
    if grid_state == "tight":
        assert tripped > 0 and ended_ > 0  # the refusals were tried: candidates that trip and that end
        assert game_overs > 0  # and a failed power flow was answered as the game over it is
        assert cascades > 0  # and lines tripped by the protection, with the power flows after
        assert keep_trips > 0  # and a state whose keep trips a line (and here ends the game)


def test_forecast_grid_refuses_what_it_does_not_model(state14):
    env, sets, obs = state14
    forecast = ForecastGrid(obs, env.action_space)
    assert forecast.available
    line = int(np.flatnonzero(np.asarray(obs.line_status))[0])
    assert forecast.direct(env.action_space({"set_line_status": [(line, -1)]})) is None
    assert forecast.direct(env.action_space({"change_bus": {"lines_or_id": [line]}})) is None
    sub_id, index = next(
        (s, int(i)) for s in sets.sub_ids for i in np.flatnonzero(sets.legal_mask(obs, s)) if i
    )
    action = sets.to_action(env.action_space, sub_id, index, obs)
    assert forecast.direct(action) is not None
    other, other_index = next(
        (s, int(i)) for s in sets.sub_ids if s != sub_id for i in np.flatnonzero(sets.legal_mask(obs, s)) if i
    )
    both = np.asarray(action.set_bus) + np.asarray(
        sets.to_action(env.action_space, other, other_index, obs).set_bus
    )
    assert forecast.direct(env.action_space({"set_bus": both})) is None  # two substations: illegal here
    forecast.cooldown[sub_id] = 1  # as if the substation had just changed: grid2op refuses the action
    assert forecast.direct(action) is None


@pytest.mark.parametrize("start", ["merged", "split"])
def test_split_formula_equals_a_direct_dc_solve_of_the_split_network(state14, grid14, start):
    """The closed-form bus-split flows equal the DC power flow of the split topology, solved anew,
    from the merged grid and from one where a substation is already split (merging it is a change)."""
    env, sets, obs = state14
    if start == "split":
        obs = reset_episode(env, grid14.splits.train[0], seed=0)
        sub_id = next(s for s in sets.sub_ids if sets.legal_mask(obs, s)[1:].any())
        index = next(
            int(i)
            for i in np.flatnonzero(sets.legal_mask(obs, sub_id))
            if i != KEEP and not (sets.subs[sub_id].config(int(i)) == 1).all()
        )
        obs, _, done, _ = env.step(sets.to_action(env.action_space, sub_id, index, obs))
        for _ in range(int(obs.time_before_cooldown_sub[sub_id])):
            obs, _, done, _ = env.step(env.action_space({}))
        assert not done and (np.asarray(obs.topo_vect) == 2).any()
        merge = next(i for i in range(1, sets.size(sub_id)) if (sets.subs[sub_id].config(i) == 1).all())
        flows, no_op = DCScreen(env, sets).split_flows(obs, sub_id, sets.subs[sub_id].config(merge)[None])
        assert np.isfinite(flows).all() and not no_op[0]  # merging back is a real change, not an island
    screen = DCScreen(env, sets)
    assert screen.available
    topo = np.asarray(obs.topo_vect)
    compared = 0
    for sub_id in sets.sub_ids:
        sub = sets.subs[sub_id]
        legal = [int(i) for i in np.flatnonzero(sets.legal_mask(obs, sub_id)) if i != KEEP]
        if not legal:
            continue
        configs = np.stack([sub.config(i) for i in legal])
        flows, _ = screen.split_flows(obs, sub_id, configs)
        for row, index in enumerate(legal):
            split = topo.copy()
            part = split[sub.start : sub.start + len(sub.elements)]
            split[sub.start : sub.start + len(sub.elements)] = np.where(part > 0, sub.config(index), part)
            direct = screen.dc_state(obs, split).flow
            if np.isfinite(flows[row]).all():
                np.testing.assert_allclose(flows[row], direct, rtol=1e-6, atol=1e-6)
                compared += 1
    assert compared > 20


def test_screen_drops_configurations_equal_to_the_current_topology(state14):
    env, sets, obs = state14
    screen = DCScreen(env, sets)
    candidates = [(s, int(i)) for s in sets.sub_ids for i in range(1, sets.size(s))]
    ranked = screen.rank(obs, candidates)
    kept = {(s, i) for s, i, _ in ranked}
    for sub_id, index in candidates:
        sub = sets.subs[sub_id]
        part = np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)])
        same = (sub.config(index)[part > 0] == part[part > 0]).all()
        swapped = (3 - sub.config(index)[part > 0] == part[part > 0]).all()
        assert ((sub_id, index) in kept) != (same or swapped)
    estimates = [e for *_, e in ranked]
    assert estimates == sorted(estimates)


def test_fast_greedy_simulates_only_its_budget_and_keeps_the_best_of_it(state14):
    env, sets, obs = state14
    fast = GreedyExpertAgent(
        env.action_space, sets, 0.0, DCScreen(env, sets), ExpertConfig(top=5, top_unsafe=5)
    )
    exhaustive = ExhaustiveGreedyAgent(env.action_space, sets, 0.0)
    fast_ranked = fast.ranked_topologies(obs)
    full = {(s, i): rho for s, i, rho in exhaustive.ranked_topologies(obs)}
    assert len(fast_ranked) == 5
    for sub_id, index, rho in fast_ranked:
        assert rho == full[(sub_id, index)]  # the same simulation as the exhaustive search's
    assert [r for *_, r in fast_ranked] == sorted(r for *_, r in fast_ranked)
