import numpy as np
import pytest

from magrid.errors import MagridInputError
from magrid.grid.actions import KEEP, ActionSets, load_action_sets, shipped_path
from magrid.grid.make import reset_episode


@pytest.fixture(scope="module")
def sets14(env14):
    return load_action_sets(env14, "ieee14")


@pytest.fixture()
def obs14(env14, grid14):
    return reset_episode(env14, grid14.splits.eval[0], seed=0)


def test_shipped_sets_exist_for_every_named_grid():
    for key in ("ieee14", "ieee36", "ieee118"):
        assert shipped_path(key).exists(), key


def test_small_grid_keeps_every_configuration(env14, sets14):
    full = ActionSets.enumerate_all(env14, "ieee14")
    assert sets14.total_configs == full.total_configs
    assert sets14.sub_ids == full.sub_ids
    for sub_id in sets14.sub_ids:
        assert sets14.size(sub_id) == 1 + len(full.subs[sub_id].configs)


def test_save_and_load_round_trip(tmp_path, env14, sets14):
    path = sets14.save(tmp_path / "sets.npz")
    again = ActionSets.load(path, env14)
    for sub_id in sets14.sub_ids:
        np.testing.assert_array_equal(again.subs[sub_id].configs, sets14.subs[sub_id].configs)


@pytest.mark.parametrize("content", [b"", b"not a zip file", b"PK\x03\x04garbage"])
def test_corrupt_file_is_a_one_line_input_error(tmp_path, env14, content):
    path = tmp_path / "bad.npz"
    path.write_bytes(content)
    with pytest.raises(MagridInputError, match="corrupt or not written by magrid"):
        ActionSets.load(path, env14)


def test_sets_of_another_grid_are_refused(env14, env36):
    with pytest.raises(MagridInputError, match="another grid"):
        ActionSets.load(shipped_path("ieee36"), env14)


def test_action_ids_map_to_grid2op_actions_on_one_substation(env14, sets14, obs14):
    for sub_id in sets14.sub_ids:
        for index in range(1, sets14.size(sub_id)):
            action = sets14.to_action(env14.action_space, sub_id, index, obs14)
            _, subs_changed = action.get_topological_impact()
            assert np.flatnonzero(subs_changed).tolist() == [sub_id]
    assert (
        not sets14.to_action(env14.action_space, sets14.sub_ids[0], KEEP, obs14)
        .get_topological_impact()[1]
        .any()
    )


def test_legal_mask_agrees_with_grid2op_and_isolation(env14, grid14, sets14):
    obs = reset_episode(env14, grid14.splits.eval[0], seed=0)
    for sub_id in sets14.sub_ids:
        mask = sets14.legal_mask(obs, sub_id)
        assert mask[KEEP]
        for index in range(1, sets14.size(sub_id)):
            assert mask[index] == sets14.legality(obs, sub_id, index).legal
    # act once, then the substation is in cooldown: only keep stays legal
    sub_id = next(s for s in sets14.sub_ids if sets14.size(s) > 2)
    obs, _, _done, info = env14.step(sets14.to_action(env14.action_space, sub_id, 1, obs))
    assert not info["is_illegal"]
    if env14.parameters.NB_TIMESTEP_COOLDOWN_SUB > 0:
        mask = sets14.legal_mask(obs, sub_id)
        assert mask.tolist() == [True] + [False] * (len(mask) - 1)
        assert "cooldown" in sets14.legality(obs, sub_id, 1).reason


def test_busbar_with_injection_but_no_line_is_illegal(env14, sets14, obs14):
    sub = sets14.subs[next(s for s in sets14.sub_ids if any(not e.is_line for e in sets14.subs[s].elements))]
    lonely = np.ones(len(sub.elements), dtype=np.int8)
    injection = next(i for i, e in enumerate(sub.elements) if not e.is_line)
    lonely[injection] = 2
    sub.configs = np.vstack([sub.configs, lonely])
    try:
        verdict = sets14.legality(obs14, sub.sub_id, sub.size - 1)
        assert not verdict.legal and "no connected line" in verdict.reason
        assert not sets14.legal_mask(obs14, sub.sub_id)[-1]
    finally:
        sub.configs = sub.configs[:-1]


def test_changes_round_trip_through_substation_actions(sets14, obs14):
    checked = 0
    for sub_id in sets14.sub_ids:
        sub = sets14.subs[sub_id]
        injections = np.array([not e.is_line for e in sub.elements])
        current = np.asarray(obs14.topo_vect[sub.start : sub.start + len(sub.elements)])
        for index in range(1, sub.size):
            config = sub.config(index)
            changes = sets14.to_changes(sub_id, index, obs14)
            oriented = [c for c in (config, 3 - config) if np.array_equal(c[injections], current[injections])]
            if not changes or not oriented:
                continue  # a configuration that moves a load or generator is not said with line changes
            mapped = sets14.from_changes(changes, obs14, focus={sub_id})
            assert mapped.dropped == {}
            assert list(mapped.actions) == [sub_id]
            got = sub.config(mapped.actions[sub_id])
            assert np.array_equal(got, config) or np.array_equal(3 - got, config)
            checked += 1
    assert checked > 20


def test_changes_that_cannot_map_are_dropped_with_a_reason(env14, sets14, obs14):
    mapped = sets14.from_changes({999: 1, 0: 7}, obs14)
    assert "does not exist" in mapped.dropped[999]
    assert "not 0 or 1" in mapped.dropped[0]
    # moving every line of sub 1 to busbar 2 leaves its load and generator without a line
    sub = sets14.subs[1]
    lines = {e.index: 1 for e in sub.elements if e.is_line}
    assert len(lines) < len(sub.elements)
    mapped = sets14.from_changes(lines, obs14, focus={1})
    assert mapped.actions == {}
    assert all("not in its action set" in mapped.dropped[line] for line in lines)


def test_line_end_follows_the_focus_substation(sets14):
    line = 0
    or_sub, ex_sub = int(sets14.line_or_sub[line]), int(sets14.line_ex_sub[line])
    assert sets14.line_end(line)[0] == or_sub
    assert sets14.line_end(line, focus={ex_sub})[0] == ex_sub
    assert sets14.line_end(line, focus={or_sub, ex_sub})[0] == or_sub


def test_description_names_the_moved_elements(sets14):
    sub_id = sets14.sub_ids[0]
    assert sets14.describe(sub_id, KEEP) == f"sub {sub_id}: keep"
    text = sets14.describe(sub_id, 1)
    assert text.startswith(f"sub {sub_id}:") and ("busbar 2 <-" in text or "reference" in text)
