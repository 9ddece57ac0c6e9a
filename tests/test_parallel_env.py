"""The PettingZoo ParallelEnv: API and seed tests, masks, coordinator, decision steps, graphs."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from magrid.grid.actions import KEEP
from magrid.grid.graph import batch_graphs, to_pyg
from magrid.marl import Coordinator, SubstationParallelEnv


@pytest.fixture(scope="module")
def penv14():
    env = SubstationParallelEnv("ieee14", max_steps=120)
    yield env
    env.close()


def test_passes_pettingzoo_parallel_api_test(penv14):
    parallel_api_test(penv14, num_cycles=300)


def test_passes_pettingzoo_parallel_seed_test():
    parallel_seed_test(
        lambda: SubstationParallelEnv("ieee14", max_steps=60, skip_safe_steps=False), num_cycles=40
    )


def test_agents_spaces_and_state(penv14):
    obs, _infos = penv14.reset(seed=0)
    assert penv14.agents == [f"sub_{s}" for s in penv14.action_sets.sub_ids]
    for agent in penv14.agents:
        sub_id = penv14.agent_node(agent)
        assert penv14.action_space(agent).n == penv14.action_sets.size(sub_id)
        assert obs[agent]["action_mask"].shape == (penv14.action_sets.size(sub_id),)
        assert obs[agent]["action_mask"][KEEP] == 1
        assert penv14.observation_space(agent).contains(obs[agent])
    assert penv14.state_space.contains(penv14.state())
    assert penv14.graph.x.shape[0] == penv14.env.n_sub


def test_masked_out_proposal_is_refused_not_raised(penv14):
    penv14.reset(seed=0)
    agent = penv14.agents[0]
    size = penv14.action_space(agent).n
    _, _, _, _, infos = penv14.step({agent: size + 5})
    assert "outside" in infos[agent]["refused"]
    assert infos[agent]["executed"] == KEEP and not infos[agent]["illegal_reached_grid2op"]


def test_coordinator_runs_one_substation_and_defers_the_rest():
    penv14 = SubstationParallelEnv("ieee14", max_steps=50, skip_safe_steps=False)
    penv14.reset(seed=0)
    legal = {a: int(np.flatnonzero(o["action_mask"])[-1]) for a, o in penv14._observations().items()}
    legal = {a: i for a, i in legal.items() if i != KEEP}
    assert len(legal) >= 2
    _, _, _, _, infos = penv14.step(legal)
    executed = [a for a in legal if infos[a]["executed"] != KEEP]
    deferred = [a for a in legal if infos[a]["deferred"]]
    assert len(executed) == 1 and len(deferred) == len(legal) - 1
    assert not infos[executed[0]]["illegal_reached_grid2op"]
    # acting put that substation into cooldown: its mask is now keep only
    obs = penv14._observations()[executed[0]]
    if penv14.env.parameters.NB_TIMESTEP_COOLDOWN_SUB > 0:
        assert obs["action_mask"].sum() == 1
    penv14.close()


def test_rule_picks_the_substation_with_the_most_loaded_line(penv14):
    penv14.reset(seed=0)
    coord = penv14.coordinator
    proposals = [(s, 1) for s in penv14.action_sets.sub_ids]
    ranked = coord.rank(penv14.obs, proposals)
    rho = np.asarray(penv14.obs.rho)
    top = ranked[0][0]
    lines = np.flatnonzero((penv14.action_sets.line_or_sub == top) | (penv14.action_sets.line_ex_sub == top))
    assert np.isclose(
        rho[lines].max(),
        max(
            rho[
                np.flatnonzero((penv14.action_sets.line_or_sub == s) | (penv14.action_sets.line_ex_sub == s))
            ].max()
            for s, _ in proposals
        ),
    )


def test_scorer_overrides_the_rule(penv14):
    penv14.reset(seed=0)
    last = penv14.action_sets.sub_ids[-1]
    coord = Coordinator(
        penv14.action_sets, 1, scorer=lambda obs, props: np.array([p[0] == last for p in props])
    )
    masks = {s: np.ones(penv14.action_sets.size(s), bool) for s in penv14.action_sets.sub_ids}
    resolution = coord.resolve(penv14.obs, {s: 1 for s in penv14.action_sets.sub_ids}, masks)
    assert list(resolution.executed) == [last]


def test_safe_steps_are_skipped_and_counted():
    env = SubstationParallelEnv("ieee14", max_steps=200, danger_rho=0.95)
    env.reset(seed=0)
    total_grid, decisions = 0, 0
    while env.agents:
        _, _rewards, terms, truncs, infos = env.step({})
        info = next(iter(infos.values()))
        total_grid += info["grid_steps"]
        decisions += 1
        assert info["decision_steps"] == decisions
    assert total_grid == 200 and decisions < 200
    assert not any(terms.values()) and all(truncs.values())
    env.close()


def test_a_cut_stretch_continued_goes_where_the_uncut_step_goes():
    # the training budget cuts a decision step's safe stretch; a resumed run plays the rest of it
    straight, cut = (
        SubstationParallelEnv("ieee14", max_steps=200, danger_rho=0.95, frame_stack=2) for _ in "ab"
    )
    straight.reset(seed=0)
    cut.reset(seed=0)
    with pytest.raises(RuntimeError, match="not cut"):
        cut.continue_stretch()
    pieces = 0
    while straight.agents:
        straight.step({})
        cut.step({}, max_grid_steps=2)
        while cut.last_step.cut:  # one grid step a call: the stretch cut at every step it can be
            assert not cut.last_step.terminated and not cut.last_step.truncated
            cut.continue_stretch(max_grid_steps=1)
            pieces += 1
        assert cut.last_step == straight.last_step
        assert cut.decision_steps == straight.decision_steps and cut.grid_steps == straight.grid_steps
        np.testing.assert_array_equal(cut.graph.x, straight.graph.x)
        np.testing.assert_array_equal(cut.obs.rho, straight.obs.rho)
    assert pieces > 10 and not cut.agents  # long stretches were cut, and the episodes end together
    straight.close()
    # a game over in the continued part has no next state: the graph stays the decision's own, as
    # an uncut step leaves it
    cut.reset(seed=0)
    while True:
        start = cut.graph
        cut.step({}, max_grid_steps=1)
        if cut.last_step.cut:
            break
    cut.env.set_thermal_limit(cut.env.get_thermal_limit() * 0.3)  # lines trip at once, the grid falls apart
    cut.continue_stretch()
    assert cut.last_step.terminated and cut.graph is start
    cut.close()


def test_without_skipping_every_grid_step_is_a_decision():
    env = SubstationParallelEnv("ieee14", max_steps=30, skip_safe_steps=False)
    env.reset(seed=0)
    n = 0
    while env.agents:
        _, _, _, truncs, infos = env.step({})
        n += 1
        assert next(iter(infos.values()))["grid_steps"] == 1
    assert n == 30 and all(truncs.values())
    env.close()


def test_cached_masks_follow_the_topology_a_change_leaves():
    """After a split and its cooldown the split configuration is the no-op (masked) and the merged one
    a real change: the cached masks (the environment's, and ``ActionSets.legal_masks`` in either no-op
    mode) must say what the uncached rule says, every step."""
    env = SubstationParallelEnv("ieee14", max_steps=60, skip_safe_steps=False, revert_to_reference=False)
    obs, _ = env.reset(seed=0)
    sets = env.action_sets
    agent = next(a for a, o in obs.items() if o["action_mask"][1:].any())
    sub_id = env.sub_of[agent]
    split = int(np.flatnonzero(obs[agent]["action_mask"])[-1])
    _, _, _, _, infos = env.step({agent: split})
    assert infos[agent]["executed"] == split
    checked = 0
    while env.agents and checked < 20:
        truth = {s: sets.legal_mask(env.obs, s).astype(np.int8) for s in sets.sub_ids}
        masks = env.all_masks()
        unchanged_allowed = sets.legal_masks(env.obs, allow_unchanged=True)  # the shared cache's other key
        for s in sets.sub_ids:
            np.testing.assert_array_equal(masks[s], truth[s], err_msg=f"substation {s}, step {checked}")
            np.testing.assert_array_equal(unchanged_allowed[s], sets.legal_mask(env.obs, s, True))
            assert not unchanged_allowed[s].flags.writeable  # shared by every caller: read-only
        env.step({})
        checked += 1
    assert checked == 20 and int(env.obs.time_before_cooldown_sub[sub_id]) == 0
    assert not env.all_masks()[sub_id][split]  # the split is where the substation is now
    env.close()


def _split_and_cooled(noop_configs: str):
    """An ieee14 environment whose first substation with a legal change has run its last change (a
    split) and is off cooldown again: proposing that split once more is the no-op.  Returns the
    environment, the agent, its substation, the split and the first step's infos."""
    env = SubstationParallelEnv(
        "ieee14", max_steps=60, skip_safe_steps=False, revert_to_reference=False, noop_configs=noop_configs
    )
    obs, _ = env.reset(seed=0)
    agent = next(a for a, o in obs.items() if o["action_mask"][1:].any())
    sub_id = env.sub_of[agent]
    split = int(np.flatnonzero(obs[agent]["action_mask"])[-1])
    _, _, _, _, infos = env.step({agent: split})
    while int(env.obs.time_before_cooldown_sub[sub_id]) > 0:
        env.step({})
    return env, agent, sub_id, split, infos


def _record_grid2op_actions(env: SubstationParallelEnv) -> list:
    """Every action the environment hands Grid2Op from now on."""
    sent: list = []
    grid_step = env.env.step
    env.env.step = lambda action: sent.append(action) or grid_step(action)
    return sent


def test_unmasked_action_space_lets_the_current_topology_run_as_a_no_op():
    """``noop_configs="allow"`` (the +unmasked ablation): the configuration a substation is in stays
    legal and runs, changing no bus, as before the masking (ieee14 has no cooldown to spend)."""
    env, agent, sub_id, split, _ = _split_and_cooled("allow")
    sets = env.action_sets
    assert env.all_masks()[sub_id][split] and not sets.legal_mask(env.obs, sub_id)[split]
    np.testing.assert_array_equal(env.all_masks()[sub_id], sets.legal_mask(env.obs, sub_id, True))
    buses = np.asarray(env.obs.topo_vect).copy()
    sent = _record_grid2op_actions(env)
    _, _, _, _, infos = env.step({agent: split})
    assert infos[agent]["executed"] == split and infos[agent]["refused"] == ""
    assert sent[0] != env.env.action_space({})  # the unchanged set_bus itself reached Grid2Op
    np.testing.assert_array_equal(np.asarray(env.obs.topo_vect), buses)
    assert not env.kept_mask().any()  # an unmasked no-op runs: nothing is kept for the learner
    env.close()
    with pytest.raises(ValueError, match="noop_configs"):
        SubstationParallelEnv("ieee14", noop_configs="bogus")


def test_noop_keep_maps_the_current_topology_to_keep():
    """``noop_configs="keep"`` (the +noop-keep ablation): the configuration a substation is in may be
    proposed (the mask allows it) but is kept: no action reaches Grid2Op, a real change still runs."""
    env, agent, sub_id, split, first = _split_and_cooled("keep")
    sets = env.action_sets
    assert first[agent]["executed"] == split and not first[agent]["kept"]  # a real change runs
    assert env.all_masks()[sub_id][split]  # proposable, as unmasked
    # ... and marked kept for the learner: exactly the legal slots the strict mask refuses
    strict = np.concatenate([sets.legal_mask(env.obs, s) for s in sets.sub_ids])
    np.testing.assert_array_equal(env.kept_mask(), env.slot_mask() & ~strict)
    offset = int(np.cumsum([0] + [sets.size(s) for s in sets.sub_ids])[sets.sub_ids.index(sub_id)])
    assert env.kept_mask()[offset + split]
    sent = _record_grid2op_actions(env)
    _, _, _, _, infos = env.step({agent: split})
    assert infos[agent]["kept"] and infos[agent]["executed"] == 0 and infos[agent]["refused"] == ""
    assert sent == [env.env.action_space({})]  # Grid2Op got do-nothing, not the unchanged set_bus
    env.close()


@pytest.mark.parametrize("grid", ["ieee14", "ieee36", "ieee118"])
def test_random_masked_policy_never_sends_an_illegal_action(grid):
    env = SubstationParallelEnv(grid, max_steps=150 if grid != "ieee14" else 300, skip_safe_steps=False)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        actions = {}
        for agent, o in obs.items():
            legal = np.flatnonzero(o["action_mask"])
            actions[agent] = int(rng.choice(legal)) if rng.random() < 0.3 else KEEP
        obs, _, _terms, _truncs, infos = env.step(actions)
        steps += 1
        for info in infos.values():
            assert not info["illegal_reached_grid2op"]
            assert info["refused"] == ""
    assert steps > 0
    env.close()


def test_game_over_is_termination_not_truncation():
    env = SubstationParallelEnv("ieee14", max_steps=300, skip_safe_steps=False)
    env.reset(seed=0)
    # thermal limits far below the flows: lines trip, the grid falls apart, the episode ends early
    env.env.set_thermal_limit(env.env.get_thermal_limit() * 0.3)
    steps = 0
    while env.agents:
        _, _, terms, truncs, _ = env.step({})
        steps += 1
    assert steps < 300
    assert all(terms.values()) and not any(truncs.values())
    env.close()


def test_graph_batches_by_offsets_match_per_graph_data(penv14):
    penv14.reset(seed=0)
    g = penv14.graph
    single = to_pyg(g)
    batch = batch_graphs(np.stack([g.x, g.x]), np.stack([g.edge_attr, g.edge_attr]), g.edge_index)
    assert batch.num_graphs == 2
    assert batch.x.shape[0] == 2 * single.num_nodes
    n = single.num_nodes
    assert (batch.edge_index[:, single.edge_index.shape[1] :] == single.edge_index + n).all()


def test_frame_stack_keeps_the_last_frames():
    env = SubstationParallelEnv("ieee14", max_steps=10, frame_stack=3, skip_safe_steps=False)
    env.reset(seed=0)
    width = env.graphs.node_dim // 3
    first = env.graph.x.copy()
    assert np.allclose(first[:, :width], first[:, 2 * width :])
    env.step({})
    assert np.allclose(env.graph.x[:, :width], first[:, width : 2 * width])
    env.close()


def test_augmentation_perturbs_training_series_repeatably():
    from magrid.config import AugmentConfig

    aug = AugmentConfig(enabled=True, scale=1.05, scale_jitter=0.05, noise=0.02, offset_jitter=20)

    def loads(augment):
        env = SubstationParallelEnv("ieee14", max_steps=20, skip_safe_steps=False, augment=augment)
        env.reset(seed=5)
        for _ in range(3):
            env.step({})
        out = np.asarray(env.obs.load_p).copy()
        env.close()
        return out

    plain, first, second = loads(None), loads(aug), loads(aug)
    np.testing.assert_array_equal(first, second)
    assert not np.allclose(plain, first)
    assert np.abs(first / plain - 1).max() < 0.3


def test_offset_jitter_moves_a_window_within_its_whole_series(monkeypatch):
    """grid2op loads only what the current episode reads: the series' length must come from the whole
    series, not from the data the previous (here: a 50-step) episode left loaded."""
    from magrid.config import AugmentConfig
    from magrid.grid.datasets import resolve_grid
    from magrid.grid.make import augmented_spec, episode_plan, make_env, reset_episode, series_length

    grid = resolve_grid("ieee36")
    env = make_env(grid)
    whole = int(env.chronics_handler.real_data.data.load_p.shape[0])  # a fresh env loads it all
    spec, seed = episode_plan(grid, env, 7, 0, "train")[-1]  # the last training window
    reset_episode(env, spec, seed, max_steps=50)
    assert int(env.chronics_handler.real_data.data.load_p.shape[0]) < whole
    assert series_length(env, spec.chronic) == whole
    jitter = AugmentConfig(enabled=True, offset_jitter=72)
    starts = [augmented_spec(spec, jitter, np.random.default_rng(i), env).start for i in range(20)]
    assert min(starts) < spec.start < max(starts) <= spec.start + 72
    chunked = make_env(grid)  # chronics read in chunks: the loaded data is one chunk of the series
    chunked.chronics_handler.set_chunk_size(100)
    reset_episode(chunked, spec, seed)
    assert int(chunked.chronics_handler.real_data.data.load_p.shape[0]) == 100
    assert series_length(chunked, spec.chronic) == whole
    chunked.close()
    import magrid.grid.make

    monkeypatch.setattr(magrid.grid.make, "series_length", lambda *_: None)  # chronics that cannot tell
    starts = [augmented_spec(spec, jitter, np.random.default_rng(i), env).start for i in range(20)]
    assert min(starts) < spec.start == max(starts)  # moved earlier only: never past the data
    env.close()


def test_an_evaluation_perturbs_training_episodes_as_training_does():
    """EvalConfig.augment: the evaluation's episode gets the very series a training run's episode gets
    (same seed, same draws); held-out episodes cannot be perturbed."""
    from magrid.config import AugmentConfig, EvalConfig
    from magrid.evaluation.runner import EpisodeRunner
    from magrid.grid.make import episode_plan

    aug = AugmentConfig(enabled=True, scale=1.05, scale_jitter=0.05, noise=0.02, offset_jitter=20)
    penv = SubstationParallelEnv("ieee14", skip_safe_steps=False, augment=aug, max_steps=30)
    penv.reset(seed=3, options={"episode": 1})
    runner = EpisodeRunner(penv.grid.model_copy(update={"augment": AugmentConfig()}), augment=aug)
    spec, seed = episode_plan(penv.grid, runner.env, 2, 3, "train")[-1]
    result = runner.play("do-nothing", spec, seed, max_steps=30)  # as long: the noise covers as many steps
    assert result.scenario == penv.episode_spec.label and seed == penv.episode_seed
    plain = EpisodeRunner(penv.grid)
    plain.play("do-nothing", penv.episode_spec, seed, max_steps=30)  # the moved start, unperturbed
    for name in ("load_p", "load_q", "prod_p"):
        trained = getattr(penv.env.chronics_handler.real_data.data, name)
        evaluated = getattr(runner.env.chronics_handler.real_data.data, name)
        np.testing.assert_array_equal(evaluated, trained)
        assert not np.allclose(evaluated, getattr(plain.env.chronics_handler.real_data.data, name))
    with pytest.raises(ValueError, match="training episodes only"):
        EvalConfig(grid="ieee14", agents=["do-nothing"], episodes=1, augment=aug)
    penv.close()


def test_critic_gate_keeps_when_no_proposal_beats_keep(penv14):
    penv14.reset(seed=0)
    subs = penv14.action_sets.sub_ids
    coord = Coordinator(
        penv14.action_sets, 1, scorer=lambda obs, props: np.array([float(p[0]) for p in props])
    )
    masks = {s: np.ones(penv14.action_sets.size(s), bool) for s in subs}
    proposals = {s: 1 for s in subs}
    gated = coord.resolve(penv14.obs, proposals, masks, keep_score=float(max(subs)) + 1)
    assert gated.executed == {} and set(gated.deferred) == set(subs)
    passed = coord.resolve(penv14.obs, proposals, masks, keep_score=float(max(subs)) - 0.5)
    assert list(passed.executed) == [max(subs)]


def test_graph_features_do_not_depend_on_the_state_the_builder_was_made_in(penv14):
    from magrid.grid.graph import GraphBuilder
    from magrid.grid.make import make_env
    from magrid.grid.safety import SafetyModel

    fresh = make_env("ieee14")
    played = make_env("ieee14")
    played.set_thermal_limit(played.get_thermal_limit() * 0.3)
    while not played.done:
        played.step(played.action_space({}))  # ends in a game over: no observation to read
    obs = penv14.reset(seed=0) and penv14.obs
    a = GraphBuilder(fresh, SafetyModel(fresh, penv14.grid.voltage_band)).frame(obs)
    b = GraphBuilder(played, SafetyModel(played, penv14.grid.voltage_band)).frame(obs)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
