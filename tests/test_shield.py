"""The simulation shield does no harm, and configurations equal to the current topology never run."""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest

from magrid.config import ShieldCost
from magrid.grid.actions import KEEP, load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env, reset_episode
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import ForecastResult, ended, simulate
from magrid.marl.coordinator import Coordinator
from magrid.marl.shield import Shield, given, interleave, ranked_candidates, shared_ranking


@pytest.fixture(scope="module")
def tight14(grid14):
    """ieee14 with thermal limits cut to 60 %: keep's forecast overloads lines, so the shield acts."""
    env = make_env(grid14)
    env.set_thermal_limit(0.6 * np.asarray(env.get_thermal_limit()))
    sets = load_action_sets(env, "ieee14")
    yield env, sets, SafetyModel(env, grid14.voltage_band)
    env.close()


@pytest.fixture(scope="module")
def mild14(grid14):
    """ieee14 with thermal limits cut to 75 %: keep overloads, but some candidate gets every line under."""
    env = make_env(grid14)
    env.set_thermal_limit(0.75 * np.asarray(env.get_thermal_limit()))
    yield env, load_action_sets(env, "ieee14"), SafetyModel(env, grid14.voltage_band)
    env.close()


def _unsafe_states(env, grid, n=4):
    states = []
    obs = reset_episode(env, grid.splits.train[0], seed=0)
    done = False
    while not done and len(states) < n:
        if float(obs.rho.max()) > 1.0:
            states.append(obs.copy())
        obs, _, done, _ = env.step(env.action_space({}))
    return states


def _stepped(shield, obs, action):
    """``action``'s outcome by grid2op's step alone: the reference the shield's decisions are checked
    against, independent of ForecastGrid."""
    sim_obs, _, done, info = simulate(obs, action)
    return shield.outcome(None if ended(done, info) else ForecastResult.read(sim_obs))


def _legal(sets, obs):
    return [(s, int(i)) for s in sets.sub_ids for i in np.flatnonzero(sets.legal_mask(obs, s)) if i != KEEP]


def test_shield_never_runs_what_ends_the_game_or_raises_the_cost_when_keep_does_not(tight14, grid14):
    env, sets, safety = tight14
    shield = Shield(sets, safety, k=8)
    states = _unsafe_states(env, grid14)
    assert states, "the tightened grid has overloaded states"
    for obs in states:
        keep = _stepped(shield, obs, env.action_space({}))
        assert not keep.safe()
        candidates = _legal(sets, obs)
        outcomes = {c: _stepped(shield, obs, sets.to_action(env.action_space, *c, obs)) for c in candidates}
        # the policy's worst choice first, the rest in reverse physical order: the shield must not follow it
        worst = max(candidates, key=lambda c: outcomes[c].max_rho)
        ranked = sorted(candidates, key=lambda c: -outcomes[c].max_rho)
        decision = shield.decide(obs, env.action_space, {worst[0]: worst[1]}, given(ranked))
        if decision.executed:
            ran = outcomes[next(iter(decision.executed.items()))]
            if not keep.game_over:
                assert not ran.game_over
            assert ran.cost <= keep.cost
            assert ran.max_rho < keep.max_rho
        assert decision.simulations == 1 + min(8, len(candidates))
        if np.isfinite(outcomes[worst].max_rho) and outcomes[worst].max_rho >= keep.max_rho:
            assert decision.overridden


def test_the_reserve_is_simulated_only_while_the_best_candidate_still_overloads(tight14, grid14):
    env, sets, safety = tight14
    shield = Shield(sets, safety, k=2)
    by_safety = Shield(sets, safety, k=2, choice="safety")  # the reserve is for the search, not the choice
    widened = 0
    for obs in _unsafe_states(env, grid14):
        keep = _stepped(shield, obs, env.action_space({}))
        candidates = _legal(sets, obs)
        outcomes = {c: _stepped(shield, obs, sets.to_action(env.action_space, *c, obs)) for c in candidates}
        ranked = sorted(candidates, key=lambda c: -outcomes[c].max_rho)  # the worst first
        decision = shield.decide(obs, env.action_space, {}, given(ranked, ranked[::-1]))
        assert by_safety.decide(obs, env.action_space, {}, given(ranked, ranked[::-1])).simulations == (
            decision.simulations
        )
        qualifying = {c for c in candidates if not outcomes[c].game_over and outcomes[c].cost <= keep.cost}
        first = [outcomes[c].max_rho for c in ranked[:2] if c in qualifying]
        if first and min(first) < 1.0:
            assert decision.simulations == 3  # the K were enough: nothing more simulated
            continue
        widened += 1
        assert decision.simulations == 1 + len(candidates)  # the reserve, without repeating the K
        best = min((outcomes[c].max_rho for c in qualifying), default=np.inf)
        if decision.executed:
            assert outcomes[next(iter(decision.executed.items()))].max_rho == best
        else:
            assert not best < keep.max_rho
    assert widened, "some state's two worst candidates still overload a line"


def test_the_safety_choice_takes_the_lowest_cost_out_of_danger_then_the_lowest_loading(tight14, grid14):
    """``choice="safety"``: among the qualifying candidates, those below act_rho by simulated safety
    cost (ties by loading), else the lowest loading; ``loading`` (the default) the lowest loading."""
    env, sets, safety = tight14
    # keep loads the tightened grid up to 1.34: candidates below 1.3 still overload, at costs that differ
    act_rho = 1.3
    by_loading, by_safety = (
        Shield(sets, safety, 10_000, act_rho, choice) for choice in ("loading", "safety")
    )
    differed = 0
    assert Shield(sets, safety, 4).choice == "loading"  # the default: the greedy expert's rule
    for obs in _unsafe_states(env, grid14):
        keep = _stepped(by_loading, obs, env.action_space({}))
        if keep.safe(act_rho):
            continue
        candidates = _legal(sets, obs)
        outcomes = {
            c: _stepped(by_loading, obs, sets.to_action(env.action_space, *c, obs)) for c in candidates
        }
        qualifying = [
            c
            for c in candidates
            if not outcomes[c].game_over
            and outcomes[c].cost <= keep.cost
            and outcomes[c].max_rho < keep.max_rho
        ]
        out_of_danger = [c for c in qualifying if outcomes[c].max_rho < act_rho]
        ran = {}
        for shield in (by_loading, by_safety):
            decision = shield.decide(obs, env.action_space, {}, given(candidates))
            assert decision.simulations == 1 + len(candidates)  # the choice never changes what is simulated
            ran[shield.choice] = next(iter(decision.executed.items()), None)
        lowest_loading = min((outcomes[c].max_rho for c in qualifying), default=None)
        if lowest_loading is None:
            assert ran == {"loading": None, "safety": None}
            continue
        assert outcomes[ran["loading"]].max_rho == lowest_loading
        if out_of_danger:
            wanted = min((outcomes[c].cost, outcomes[c].max_rho) for c in out_of_danger)
            assert (outcomes[ran["safety"]].cost, outcomes[ran["safety"]].max_rho) == wanted
        else:
            assert outcomes[ran["safety"]].max_rho == lowest_loading
        differed += ran["loading"] != ran["safety"]
    assert differed, "on some state the lowest loading is not the lowest safety cost out of danger"
    with pytest.raises(ValueError, match="choice"):
        Shield(sets, safety, 4, choice="cheapest")


@pytest.mark.parametrize("choice", ["loading", "safety"])
def test_the_direct_look_ahead_changes_no_decision(tight14, grid14, choice):
    """The shield decides the same with its candidates through ForecastGrid as through grid2op's
    step alone (the reserve too: a K of 2 leaves the search overloaded, so the reserve is played)."""
    env, sets, safety = tight14
    for obs in _unsafe_states(env, grid14, n=4):
        ranked = _legal(sets, obs)
        decisions = [
            Shield(sets, safety, 2, choice=choice, cost=cost, direct=direct).decide(
                obs, env.action_space, {}, given(ranked[:2], ranked[2:])
            )
            for cost in ("paper", "metric")
            for direct in (True, False)
        ]
        assert decisions[0] == decisions[1] and decisions[2] == decisions[3]


def test_candidates_are_ranked_only_when_keep_is_unsafe(tight14, grid14, env14):
    env, sets, safety = tight14
    shield = Shield(sets, safety, k=3)
    calls = []

    def counted(ranked, reserve):
        def candidates():
            calls.append(1)
            return ranked, reserve

        return candidates

    for obs in _unsafe_states(env, grid14, n=2):  # keep unsafe: the ranking is asked for
        ranked = _legal(sets, obs)
        decision = shield.decide(obs, env.action_space, {}, counted(ranked, ranked[::-1]))
        assert decision.simulations > 1
    assert len(calls) == 2
    safe_obs = reset_episode(env14, grid14.splits.train[0], seed=0)  # keep safe: nothing ranked
    decision = Shield(sets, SafetyModel(env14, grid14.voltage_band), k=3).decide(
        safe_obs, env14.action_space, {}, counted(_legal(sets, safe_obs), [])
    )
    assert decision.reason == "keep is safe" and decision.simulations == 1 and len(calls) == 2
    obs = _unsafe_states(env, grid14, n=1)[0]
    ranked = _legal(sets, obs)
    repeated = [ranked[0], *ranked]  # a repeat takes no slot of the K
    once = shield.decide(obs, env.action_space, {}, given(ranked))
    assert shield.decide(obs, env.action_space, {}, given(repeated)) == once
    assert once.simulations == 4


def test_shield_keeps_when_keep_is_safe_and_pure_policy_at_k0(env14, grid14):
    sets = load_action_sets(env14, "ieee14")
    safety = SafetyModel(env14, grid14.voltage_band)
    obs = reset_episode(env14, grid14.splits.train[0], seed=0)
    assert float(obs.rho.max()) < 1.0
    choice = {_legal(sets, obs)[0][0]: _legal(sets, obs)[0][1]}
    decision = Shield(sets, safety, k=4).decide(obs, env14.action_space, choice, given(_legal(sets, obs)))
    assert decision.executed == {} and decision.overridden and decision.simulations == 1
    assert Shield(sets, safety, k=0).decide(obs, env14.action_space, choice, given([])).executed == choice


def test_ranked_candidates_order_by_value_then_actor_and_drop_disallowed():
    joint = [(1, 1), (1, 2), (2, 1), (2, 2)]
    value = np.array([0.5, 0.9, 0.9, 0.1])
    actor = np.array([0.0, -2.0, -1.0, 0.0])
    allowed = np.array([True, True, True, False])
    assert ranked_candidates(value, actor, joint, allowed) == [(2, 1), (1, 2), (1, 1)]


def test_interleave_shares_two_rankings_without_repeats():
    screen = [(1, 1), (2, 2), (3, 3)]
    critic = [(2, 2), (4, 4), (5, 5), (6, 6)]
    assert interleave(screen, critic) == [(1, 1), (2, 2), (4, 4), (3, 3), (5, 5), (6, 6)]
    assert interleave([], critic) == critic
    assert interleave(critic, screen[:1]) == [(2, 2), (1, 1), (4, 4), (5, 5), (6, 6)]  # the longer first


def test_shared_ranking_gives_the_screen_its_share_of_k():
    screen = [(0, i) for i in range(1, 9)]  # sub 0: the DC screen's, sub 1: the critics'
    critic = [(1, i) for i in range(1, 20)]
    for share in range(9):
        merged = shared_ranking(screen[:share], critic, k=8)
        assert sum(sub == 0 for sub, _ in merged[:8]) == share  # the screen's share of the first K
        assert merged[8:] == critic[8 - share :]  # then the critics' next ones
        in_turns = [c for pair in zip(screen, critic[:8], strict=True) for c in pair]
        turns = min(share, 8 - share)
        assert merged[: 2 * turns] == in_turns[: 2 * turns]  # in turns while both have a share
    # a repeat is simulated once and its place goes to the critics' next one
    merged = shared_ranking(screen[:4], [(0, 2), *critic], k=8)
    assert merged[:8] == [(0, 1), (0, 2), (1, 1), (0, 3), (1, 2), (0, 4), (1, 3), (1, 4)]
    # up to half of K the share is what taking turns with the whole critics' ranking gives
    assert shared_ranking(screen[:4], critic, k=8) == interleave(screen[:4], critic)


def test_configuration_equal_to_the_current_topology_is_masked_and_never_reaches_grid2op(env14, grid14):
    sets = load_action_sets(env14, "ieee14")
    obs = reset_episode(env14, grid14.splits.train[0], seed=0)
    sub_id = next(s for s in sets.sub_ids if sets.legal_mask(obs, s)[1:].any())
    # the merged (reference) configuration is the current topology at the start: masked, refused
    merged = next(i for i in range(1, sets.size(sub_id)) if (sets.subs[sub_id].config(i) == 1).all())
    mask = sets.legal_mask(obs, sub_id)
    assert not mask[merged]
    assert "current topology" in sets.legality(obs, sub_id, merged).reason
    coordinator = Coordinator(sets)
    masks = {s: sets.legal_mask(obs, s) for s in sets.sub_ids}
    resolution = coordinator.resolve(obs, {sub_id: merged}, masks)
    assert resolution.executed == {} and sub_id in resolution.refused
    # noop_configs: keep leaves it legal (proposable) and maps it to keep: it runs nothing either
    allowing = {s: sets.legal_mask(obs, s, allow_unchanged=True) for s in sets.sub_ids}
    assert allowing[sub_id][merged]
    kept = Coordinator(sets, unchanged_keeps=True).resolve(obs, {sub_id: merged}, allowing)
    assert kept.executed == {} and kept.refused == {} and kept.kept == {sub_id: merged}
    # after a split, the split configuration itself is the no-op and the merged one a real change
    split = next(i for i in np.flatnonzero(mask) if i != KEEP)
    obs, _, done, _ = env14.step(sets.to_action(env14.action_space, sub_id, int(split), obs))
    assert not done
    for _ in range(int(obs.time_before_cooldown_sub[sub_id])):
        obs, _, done, _ = env14.step(env14.action_space({}))
    mask = sets.legal_mask(obs, sub_id)
    assert not mask[split] and mask[merged]


def test_a_run_trained_with_a_shield_runs_the_shields_choices_after_learning_starts(tmp_path):
    from magrid.algos.replay import SOURCES
    from magrid.config import train_config
    from magrid.runs.trainer import Trainer

    config = train_config(
        grid="ieee14", method="safety-sac", steps=60, seed=3, danger_rho=0.3, max_episode_steps=40, shield=4,
        sac={"learning_starts": 5, "batch_size": 8},
        model={"hidden": 16, "heads": 2, "layers": 1, "head_hidden": 16, "action_dim": 8},
    )  # fmt: skip
    trainer = Trainer(config, tmp_path / "run")
    trainer.run()
    n = len(trainer.buffer)
    sources = [SOURCES[int(s)] for s in trainer.buffer.data["source"][:n]]
    steps = trainer.buffer.data["step"][:n]
    assert n > 10 and trainer.learner.updates > 0
    # before learning_starts the paper's exploration, afterwards only the shield's choices run
    assert sources[:5] == ["policy"] * 5 and set(sources[6:]) == {"shield"}, (sources, steps)
    # shield_act_rho unset: the shield acts from the grid's danger threshold (where the greedy expert
    # acts), not at the line limit, in training and evaluated
    danger = resolve_grid("ieee14").danger_rho
    assert config.shield_act_rho is None and danger < 1.0 and trainer._shield.act_rho == danger
    trainer.close()
    # evaluated, the agent ranks (the DC screen of every configuration) only where keep is unsafe
    from magrid.runs.policy import PolicyOptions, load_policy_agent

    env = make_env("ieee14")
    obs = env.reset(seed=0)
    assert load_policy_agent(tmp_path / "run", env, PolicyOptions(shield=4)).shield.act_rho == danger
    for shield_act_rho, rankings in ((1.99, 0), (1e-3, 1)):  # keep's forecast safe / unsafe
        options = PolicyOptions(act_rho=0.01, shield=4, shield_screen=2, shield_act_rho=shield_act_rho)
        agent = load_policy_agent(tmp_path / "run", env, options)
        rank, calls = agent.screen.rank, []
        agent.screen.rank = lambda *a, rank=rank, calls=calls: calls.append(1) or rank(*a)
        agent.act(obs, 0.0)
        assert len(calls) == rankings and agent.shield_log["danger_decisions"] == 1
    env.close()


def test_each_cost_rule_admits_what_it_says_and_paper_then_metric_relaxes_only_an_overload(
    tight14, mild14, grid14
):
    """``cost="metric"``: a candidate may not raise the step's share of the SafetyCost metric (0.9 for
    any overload, 0.1 for any bus out of band) over keep's; the paper's C (fractions of lines and buses)
    refuses more: a candidate that moves one more bus out of band where one already is.
    ``paper-then-metric``: the paper's C, and where every candidate it admits still overloads a line,
    what either admits.  ``none``: every candidate that does not end the game (the greedy expert's
    rule), also one that raises the metric's share."""
    admitted_only_by_metric = admitted_only_by_none = relaxed = kept_paper = 0
    for env, sets, safety in (tight14, mild14):
        shields = {cost: Shield(sets, safety, 10_000, cost=cost) for cost in get_args(ShieldCost)}
        for obs in _unsafe_states(env, grid14):
            keep = _stepped(shields["paper"], obs, env.action_space({}))
            candidates = _legal(sets, obs)
            outcomes = {
                c: _stepped(shields["paper"], obs, sets.to_action(env.action_space, *c, obs))
                for c in candidates
            }
            shares = {round(o.metric_cost, 9) for o in outcomes.values() if not o.game_over}
            assert shares <= {0.0, 0.1, 0.9, 1.0}

            def admitted(rules, candidates=candidates, outcomes=outcomes, keep=keep):
                return [c for c in candidates if any(Shield.admits(outcomes[c], keep, r) for r in rules)]

            paper_lowest = min((outcomes[c].max_rho for c in admitted(["paper"])), default=np.inf)
            relax = paper_lowest >= 1.0
            relaxed += relax
            kept_paper += not relax
            wanted = {
                "paper": admitted(["paper"]),
                "metric": admitted(["metric"]),
                "paper-then-metric": admitted(["paper", "metric"] if relax else ["paper"]),
                "none": [c for c in candidates if not outcomes[c].game_over],
            }
            assert admitted(["none"]) == wanted["none"]
            for cost, shield in shields.items():
                qualifying = [c for c in wanted[cost] if outcomes[c].max_rho < keep.max_rho]
                decision = shield.decide(obs, env.action_space, {}, given(candidates))
                if qualifying:
                    ran = next(iter(decision.executed.items()))
                    assert outcomes[ran].max_rho == min(outcomes[c].max_rho for c in qualifying), cost
                    assert ran in wanted[cost] and not outcomes[ran].game_over
                else:
                    assert not decision.executed, cost
            admitted_only_by_metric += len(set(admitted(["metric"])) - set(admitted(["paper"])))
            admitted_only_by_none += len(set(wanted["none"]) - set(admitted(["metric"])))
    assert admitted_only_by_metric, "some candidate raises the paper's C but not the metric's share"
    assert admitted_only_by_none, "some candidate that does not end the game raises the metric's share"
    assert relaxed and kept_paper, "the relaxation applies on some states (limits at 60 %), not all (75 %)"
    assert Shield(sets, safety, 4).cost == "paper"  # the default: every earlier result
    with pytest.raises(ValueError, match="cost"):
        Shield(sets, safety, 4, cost="cheapest")
