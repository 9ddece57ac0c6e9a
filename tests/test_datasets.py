"""Datasets given as paths: a named grid's network is recognised, an unknown one is built once and cached.

Real Grid2Op data shipped inside the grid2op package: a copy of ``l2rpn_wcci_2022_dev`` (the data behind
``ieee118``) at another path, and ``rte_case14_realistic`` (a 14-bus network magrid does not name).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import grid2op
import pytest
import yaml

from magrid.cli import main
from magrid.config import DatasetBuildConfig, known_grids, train_config
from magrid.errors import MagridInputError
from magrid.grid import datasets
from magrid.grid.actions import ActionSets, load_action_sets
from magrid.grid.datasets import resolve_grid, with_dataset
from magrid.grid.make import make_env
from magrid.runs.teacher import check_teacher, load_card, teach

DATA = Path(grid2op.__file__).parent / "data"
SMALL_BUILD = DatasetBuildConfig(
    states=2,
    keep_all_below=8,
    max_configs=4,
    workers=1,
    min_gap=10,
    chronics=1,
    seeds=1,
    target=3.0,
    reconnect_episodes=1,
)


@pytest.fixture(autouse=True)
def fresh_cache(tmp_path, monkeypatch):
    """Each test its own magrid cache and no split file inherited from another test."""
    monkeypatch.setenv("MAGRID_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv(datasets.SPLIT_ENV, "")
    datasets.forget()
    yield
    datasets.forget()


@pytest.fixture
def wcci_copy(tmp_path) -> Path:
    """The ieee118 dataset under another name and path (time series linked, not copied: quick)."""
    source = DATA / "l2rpn_wcci_2022_dev"
    copy = tmp_path / "my_wcci_2022"
    shutil.copytree(source, copy, ignore=shutil.ignore_patterns("__pycache__", "chronics"))
    (copy / "chronics").symlink_to(source / "chronics", target_is_directory=True)
    return copy


def split_file(tmp_path: Path) -> Path:
    path = tmp_path / "split.yaml"
    path.write_text("train:\n  - {chronic: '000', length: 150}\neval:\n  - {chronic: '001', length: 40}\n")
    return path


def test_a_copy_of_the_ieee118_dataset_gets_ieee118s_sets_band_and_danger(wcci_copy, capsys):
    named = known_grids()["ieee118"]
    grid = resolve_grid(str(wcci_copy))
    assert grid.recognised == "ieee118"
    assert grid.fingerprint == datasets.named_fingerprints()["ieee118"]
    assert grid.voltage_band == named.voltage_band
    assert grid.danger_rho == named.danger_rho == 0.99
    assert grid.dataset == str(wcci_copy.resolve()) and grid.test is False
    env = make_env(grid)
    sets = load_action_sets(env, grid.action_sets or grid.name)
    shipped = load_action_sets(env, "ieee118")
    assert sets.total_configs == shipped.total_configs == 2220
    assert sets.sub_ids == shipped.sub_ids
    env.close()
    assert "recognised the network of ieee118" in capsys.readouterr().err
    # a run on the path records the data and the network in its config.yaml (the dump of TrainConfig)
    config = with_dataset(train_config(grid=str(wcci_copy), method="sac", steps=10))
    assert config.model_dump(mode="json")["dataset"] == {
        "path": str(wcci_copy.resolve()),
        "fingerprint": grid.fingerprint,
        "recognised": "ieee118",
        "split_file": None,
    }


def test_evaluate_on_the_copy_equals_evaluate_on_ieee118(wcci_copy, capsys):
    results, summaries = {}, {}
    for env in ("ieee118", str(wcci_copy)):
        argv = ["evaluate", "--env", env, "--agent", "do-nothing,pgrl", "--episodes", "1", "--seed", "2"]
        assert main([*argv, "--max-steps", "40", "--json"]) == 0
        summaries[env] = json.loads(capsys.readouterr().out)
        results[env] = summaries[env]["results"]
    # the path's results say which data and which network they come from; the named grid's need not
    assert "dataset" not in summaries["ieee118"]
    record = summaries[str(wcci_copy)]["dataset"]
    assert record["recognised"] == "ieee118" and record["fingerprint"]
    for agent in ("do-nothing", "pgrl"):
        named, path = (results[e][agent]["episodes"][0] for e in results)
        for key in named:
            if not {"ms", "s", "seconds"} & set(key.split("_")):  # every metric but the timings
                assert named[key] == path[key], (agent, key)
        assert named["episode_length"] == 40


def test_an_unknown_network_is_built_once_then_read_from_the_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(datasets, "dataset_build_defaults", lambda: SMALL_BUILD)
    path, split = DATA / "rte_case14_realistic", split_file(tmp_path)
    assert main(["envs", "--env", str(path), "--split", str(split), "--json"]) == 0
    captured = capsys.readouterr()
    facts = json.loads(captured.out)
    assert "first use: building" in captured.err
    # piped, the building shows plain progress lines as it goes, not one bar drawn at the end
    simulating = [line for line in captured.err.splitlines() if line.startswith("simulating candidates")]
    first, *_, last = simulating
    total = first.rsplit("/", 1)[1]
    assert first.endswith(f": 0/{total}") and f": {total}/{total} (" in last and len(simulating) >= 3
    assert facts["recognised"].startswith("none")
    assert facts["actions"] < facts["all_configurations"]  # large substations reduced to 4
    assert (facts["train_episodes"], facts["eval_episodes"]) == (1, 1)
    folder = datasets.assets_folder(resolve_grid(str(path), split=str(split)))
    assert facts["action_sets"] == str(folder / datasets.ACTIONS_FILE)
    # built on this split's training chronics alone: a folder of its own, not the default split's
    assert folder.parent == datasets.dataset_cache(facts["fingerprint"]) and folder.name.startswith("split-")
    assert not (folder.parent / datasets.ACTIONS_FILE).exists()
    assert {p.name for p in folder.iterdir()} >= {
        datasets.ACTIONS_FILE,
        datasets.BAND_FILE,
        datasets.SAFE_MODE_FILE,
    }
    band = datasets.read_band(folder)
    assert facts["voltage_band"] == f"{band.low:.3f}-{band.high:.3f}"
    meta = ActionSets.load(folder / datasets.ACTIONS_FILE, make_env(resolve_grid(str(path)))).meta
    assert meta["max_configs"] == 4 and len(meta["states"]) == 2
    assert all(r["to"] == 4 for r in meta["reduced"].values())
    # no opponent and no trip on this split: reconnecting ties doing nothing, and a tie reconnects
    played = yaml.safe_load((folder / datasets.SAFE_MODE_FILE).read_text())
    assert played["reconnect"] is True and facts["reconnect"] is True
    assert played["survival_reconnect"] == played["survival_do_nothing"] and played["seeds"] == 1

    # a second process (here: a fresh memo) reads the cache and builds nothing
    datasets.forget()

    def no_build(*_args, **_kwargs):
        raise AssertionError("rebuilt although cached")

    decide = datasets.decide_reconnect
    monkeypatch.setattr(datasets, "build_assets", no_build)
    monkeypatch.setattr(datasets, "build_action_sets", no_build)
    monkeypatch.setattr(datasets, "calibrate", no_build)
    monkeypatch.setattr(datasets, "decide_reconnect", no_build)
    again = resolve_grid(str(path), split=str(split))
    assert again.voltage_band == band and again.action_sets == facts["action_sets"]
    assert "cached" in capsys.readouterr().err

    # a decision the old proxy made (the unchecked reconnect agent; no rule recorded) is made again by
    # safe mode's checked reconnection, and nothing else is rebuilt
    assert played["rule"] == datasets.SAFE_MODE_RULE and datasets.safe_mode_decided(folder)
    del played["rule"]
    (folder / datasets.SAFE_MODE_FILE).write_text(yaml.safe_dump(played))
    assert not datasets.safe_mode_decided(folder)
    datasets.forget()
    monkeypatch.setattr(datasets, "decide_reconnect", decide)
    resolve_grid(str(path), split=str(split))
    assert "deciding whether safe mode reconnects" in capsys.readouterr().err
    assert datasets.safe_mode_decided(folder)


def test_actions_build_and_calibrate_rebuild_an_unknown_networks_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(datasets, "dataset_build_defaults", lambda: SMALL_BUILD)
    path, split = str(DATA / "rte_case14_realistic"), str(split_file(tmp_path))
    small = ["--states", "1", "--keep-all-below", "8", "--max-configs", "3", "--workers", "1"]
    assert main(["actions", "build", "--env", path, "--split", split, *small]) == 0
    out = capsys.readouterr().out
    assert "built in" in out and "-> 3" in out
    assert main(["calibrate", "--env", path, "--split", split, "--target", "5"]) == 0
    out = capsys.readouterr().out
    assert "calibrated in" in out and "voltage_band.yaml" in out and datasets.SAFE_MODE_FILE in out
    assert "safe mode reconnects lines (with its checked reconnections" in out
    grid = resolve_grid(path, split=split)  # both files are there now: no first-use build
    assert "cached" in capsys.readouterr().err
    env = make_env(grid)
    sets = load_action_sets(env, grid.action_sets or grid.name)
    assert sets.meta["max_configs"] == 3
    env.close()
    # a named grid's network has shipped sets: a build needs an explicit --out
    assert main(["actions", "build", "--env", "ieee14"]) == 2
    assert "--out FILE" in capsys.readouterr().err


def test_a_network_where_reconnecting_shortens_survival_leaves_cut_lines_out():
    """l2rpn_idf_2023 (shipped with grid2op; its opponent cuts lines): on its training split the
    reconnect agent dies sooner than doing nothing, so safe mode there leaves cut lines out: the
    grid's ``reconnect``, which the environment agents train in and trained runs then follow."""
    path = DATA / "l2rpn_idf_2023"
    env = datasets.load_dataset_env(path, "test")
    chronics = datasets._chronics(env)
    grid = datasets.resolve_unbuilt(str(path))  # no action sets built: the decision alone is quick
    settings = SMALL_BUILD.model_copy(update={"seeds": 2, "reconnect_episodes": 2})
    reconnect, played = datasets.decide_reconnect(grid, env, settings, chronics)
    env.close()
    assert reconnect is False and played["survival_reconnect"] < played["survival_do_nothing"]
    assert len(played["survival_steps"]["reconnect"]) == 2 and played["seeds"] == 2
    datasets.write_safe_mode(datasets.assets_folder(grid), reconnect, played)
    datasets.forget()
    assert datasets.resolve_unbuilt(str(path)).reconnect is False


def test_bad_datasets_and_split_files_are_one_line_and_exit_2(tmp_path, wcci_copy, capsys):
    broken = tmp_path / "broken"
    (broken / "chronics").mkdir(parents=True)
    (broken / "config.py").write_text("config = {'backend': NoSuchBackend}\n")
    assert main(["envs", "--env", str(broken)]) == 2
    err = capsys.readouterr().err
    assert "cannot load this dataset" in err and err.count("\n") == 1
    bad_split = tmp_path / "bad.yaml"
    bad_split.write_text("eval: [no_such_chronic]\n")
    assert main(["envs", "--env", str(wcci_copy), "--split", str(bad_split)]) == 2
    err = capsys.readouterr().err
    assert "no_such_chronic" in err and "2050-02-14_0" in err and err.count("\n") == 1
    assert main(["envs", "--env", "ieee14", "--split", str(bad_split)]) == 2
    assert "only for a dataset path" in capsys.readouterr().err
    assert main(["envs", "--env", str(DATA / "l2rpn_neurips_2020_track2")]) == 2
    assert "x1, x2.5" in capsys.readouterr().err


def test_the_builders_replay_cache_changes_no_result(tmp_path, monkeypatch):
    """One replay per state and process (instead of one per chunk of candidates) keeps every score."""
    from magrid.grid import action_builder

    grid = datasets.resolve_unbuilt(str(DATA / "rte_case14_realistic"), split=str(split_file(tmp_path)))
    env = make_env(grid)
    full = ActionSets.enumerate_all(env, grid.name)
    states = action_builder.find_stressed_states(grid, env, 2, min_gap=10, seeds=1)
    cached = action_builder.reduce_action_sets(grid, full, states, keep_all_below=8, max_configs=4)
    replay_each_time = lambda state: action_builder.replay(_worker_env(), state)  # noqa: E731
    monkeypatch.setattr(action_builder, "_replayed", replay_each_time)
    fresh = action_builder.reduce_action_sets(grid, full, states, keep_all_below=8, max_configs=4)
    assert cached.meta["reduced"].keys() == fresh.meta["reduced"].keys()
    for sub_id in cached.sub_ids:
        assert (cached.subs[sub_id].configs == fresh.subs[sub_id].configs).all()
    env.close()


def _worker_env():
    from magrid.grid.action_builder import _WORKER

    return _WORKER["env"]


def test_what_a_path_resolved_to_is_said_once_per_process_tree(capsys):
    """teach and compare workers resolve the --env path again: the parent's line is not repeated."""
    datasets.announce("ieee118 recognised", key="resolved here")
    datasets.announce("ieee118 recognised, said again", key="resolved here")
    assert capsys.readouterr().err.splitlines() == ["ieee118 recognised"]
    said = "from magrid.grid.datasets import announce; announce('same', key='resolved here'); announce('new')"
    child = subprocess.run([sys.executable, "-c", said], capture_output=True, text=True, check=True)
    assert child.stderr.splitlines() == ["new"]
    datasets.forget()  # after a rebuild the next resolution speaks again
    datasets.announce("rebuilt", key="resolved here")
    assert capsys.readouterr().err.splitlines() == ["rebuilt"]


def test_teacher_data_on_a_path_records_its_network_and_teaches_that_network_anywhere(wcci_copy, tmp_path):
    # a low danger threshold and short episodes: the expert decides at once, the test stays quick
    taught_on = train_config(grid=str(wcci_copy), danger_rho=0.5, max_episode_steps=8)
    card = load_card(teach(taught_on, tmp_path / "teach", episodes=1, seed=1000))
    assert card["dataset"]["fingerprint"] == datasets.named_fingerprints()["ieee118"]
    assert card["dataset"]["path"] == str(wcci_copy.resolve()) and card["transitions"] > 0
    second = tmp_path / "elsewhere" / "wcci_2022"
    shutil.copytree(wcci_copy, second, symlinks=True)
    for grid in (str(second), "ieee118"):  # another copy of the network, and the grid it is
        run = train_config(grid=grid, danger_rho=0.5, max_episode_steps=8)
        assert check_teacher(tmp_path / "teach", run)["episodes"] == 1
    with pytest.raises(MagridInputError, match="made for"):
        check_teacher(tmp_path / "teach", train_config(grid="ieee14"))
    # a card made before cards recorded the network matches its own path only, and says how to mend it
    card_file = tmp_path / "teach" / "card.yaml"
    card_file.write_text(yaml.safe_dump({**card, "dataset": None}, sort_keys=False))
    with pytest.raises(MagridInputError, match="predates the network's record") as refused:
        check_teacher(tmp_path / "teach", train_config(grid=str(second), danger_rho=0.5, max_episode_steps=8))
    # the mend is spelled out with the card's own settings: teach's defaults would be refused (or drop data)
    mend = f"--env {wcci_copy} --episodes 1 --seed 1000 --out {tmp_path / 'teach'}"
    assert f"magrid teach {mend} --danger-rho 0.5 --max-episode-steps 8 adds it" in str(refused.value)
    # a card made at the grid's own danger threshold records none: the mend gives none either
    card_file.write_text(yaml.safe_dump({**card, "dataset": None, "danger_rho": None}, sort_keys=False))
    with pytest.raises(MagridInputError, match=f"magrid teach {mend} --max-episode-steps 8 adds it"):
        check_teacher(tmp_path / "teach", train_config(grid=str(second), max_episode_steps=8))
    card_file.write_text(yaml.safe_dump({**card, "dataset": None}, sort_keys=False))
    with pytest.raises(MagridInputError, match="holds 1 episodes already; give at least 1"):
        teach(taught_on, tmp_path / "teach", episodes=0, seed=1000)
    teach(taught_on, tmp_path / "teach", episodes=1, seed=1000)  # nothing replayed, the card completed
    assert load_card(tmp_path / "teach")["dataset"] == card["dataset"]
    # the same path, now holding another network than the card records, is refused
    other = {**card, "dataset": {**card["dataset"], "fingerprint": "0" * 16}}
    network = card["dataset"]["fingerprint"]
    card_file.write_text(yaml.safe_dump(other, sort_keys=False))
    now_holds = f"made for the network 0{{16}} at .*, which now holds {network}"
    with pytest.raises(MagridInputError, match=now_holds):
        check_teacher(tmp_path / "teach", taught_on)


def test_a_piped_progress_says_each_tenth_once(capsys):
    with datasets._progress("building", 50) as tick:
        for _ in range(50):
            tick(1, "")
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "building: 0/50" and lines[1].startswith("building: 5/50 (")
    assert len(lines) == 11 and lines[-1].startswith("building: 50/50 (")
