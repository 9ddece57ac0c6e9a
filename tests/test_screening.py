"""The fast look-ahead: simulate() gives obs.simulate's numbers, the DC screen's closed form is exact."""

from __future__ import annotations

import numpy as np
import pytest

from magrid.agents.references import ExhaustiveGreedyAgent, GreedyExpertAgent
from magrid.config import ExpertConfig
from magrid.grid.actions import KEEP, load_action_sets
from magrid.grid.make import reset_episode
from magrid.grid.screening import DCScreen, simulate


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
