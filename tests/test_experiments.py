"""compare / ablate / report on tiny experiments: resume, local pool against Ray, tables and report."""

from __future__ import annotations

import shutil

import pytest

from magrid.errors import MagridInputError
from magrid.experiments.runner import plan, run_experiment
from magrid.experiments.spec import ExperimentSpec, method_variant, results
from magrid.runs.rundir import RunDir

TINY = {
    "kind": "compare",
    "grid": "ieee14",
    "methods": ["sac", "pgrl"],
    "references": ["do-nothing"],
    "seeds": 1,
    "steps": 150,
    "episodes": 1,
    "eval_max_steps": 120,
    "danger_rho": 0.8,
    "overrides": {"refine.every": 20, "refine.per_round": 2, "max_episode_steps": 100},
}


def test_plan_validates_methods_and_overrides(tmp_path):
    with pytest.raises(MagridInputError, match="unknown method"):
        plan(ExperimentSpec(**{**TINY, "methods": ["sarsa"]}), tmp_path)
    trains, evals = plan(ExperimentSpec(**TINY), tmp_path)
    assert [j.label for j in trains] == ["sac", "pgrl"]
    assert trains[0].config["refine"]["every"] == 20 and trains[0].config["max_episode_steps"] == 100
    assert [j.label for j in evals] == ["sac", "pgrl", "do-nothing"]
    assert [j.reference for j in evals] == [False, False, True]
    assert [j.policy.checkpoint for j in evals] == ["last"] * 3
    _, evals = plan(ExperimentSpec(**{**TINY, "checkpoint": "best"}), tmp_path)  # --checkpoint best
    assert [(j.label, j.policy.checkpoint) for j in evals if not j.reference] == [
        ("sac", "best"),
        ("pgrl", "best"),
    ]
    spec = ExperimentSpec(**{**TINY, "kind": "ablate", "methods": ["pgrl"], "param": "f", "values": [10, 40]})
    trains, _ = plan(spec, tmp_path)
    assert [j.config["refine"]["every"] for j in trains] == [10, 40] and trains[0].label == "pgrl-f=10"


def test_the_seeds_a_resumed_experiment_adds_train_with_its_runs_safe_mode(tmp_path):
    """A run's safe mode is its grid's unless set, and an unknown network's decision lives in a cache
    that can be rebuilt: new seeds of an experiment train as its runs did (runs from before the
    option reconnected); no run, or runs that differ, leave it to the grid."""
    import yaml

    from magrid.config import train_config

    spec = ExperimentSpec(**{**TINY, "seeds": 2})

    def write_run(label: str, seed: int, **recorded) -> None:
        config = train_config(grid="ieee14", method=label, seed=seed).model_dump(mode="json")
        config.pop("safe_reconnect")
        run = tmp_path / "runs" / label / f"seed-{seed}"
        run.mkdir(parents=True)
        (run / "config.yaml").write_text(yaml.safe_dump({**config, **recorded}))

    def planned() -> list:
        return [job.config.get("safe_reconnect") for job in plan(spec, tmp_path)[0]]

    assert planned() == [None] * 4  # nothing trained yet: each run takes its grid's
    write_run("sac", 0, safe_reconnect=False)
    assert planned() == [False] * 4
    write_run("pgrl", 0)  # a run from before the option: it trained reconnecting
    assert planned() == [None] * 4  # runs that differ: nothing to keep to
    (tmp_path / "runs" / "sac" / "seed-0" / "config.yaml").unlink()
    assert planned() == [True] * 4
    given = ExperimentSpec(**{**TINY, "overrides": {**TINY["overrides"], "safe_reconnect": False}})
    assert [job.config["safe_reconnect"] for job in plan(given, tmp_path)[0]] == [False, False]  # --set wins


def test_the_captions_say_a_compares_reconnection_option_only_where_set(tmp_path):
    from magrid.experiments.report import _runs

    captions = {
        v: _runs(ExperimentSpec(**{**TINY, "safe_reconnect": v}), tmp_path) for v in (None, True, False)
    }
    assert "reconnect" not in captions[None]
    assert ", reconnecting lines out of danger" in captions[True]
    assert ", no reconnection out of danger" in captions[False]


def test_the_caption_names_the_gate_the_runs_acted_with(tmp_path):
    """Without --gate a compare's runs act with their own (eval.gate, which --set may give): the
    caption reads it from their config.yaml, and names a mixture as one."""
    import yaml

    from magrid.config import train_config
    from magrid.experiments.report import _runs

    def write_run(label: str, gate: str | None) -> None:
        config = train_config(grid="ieee14", method=label, seed=0).model_dump(mode="json")
        if gate is None:  # a run from before eval.gate: the reward critic
            config["eval"].pop("gate")
        else:
            config["eval"]["gate"] = gate
        run = tmp_path / "runs" / label / "seed-0"
        run.mkdir(parents=True)
        (run / "config.yaml").write_text(yaml.safe_dump(config))

    spec = ExperimentSpec(**TINY)
    assert "gate" not in _runs(spec, tmp_path)  # no runs yet
    write_run("sac", "actor")
    assert ", proposals picked by the actor gate" in _runs(spec, tmp_path)
    write_run("pgrl", None)
    assert ", proposals picked by each run's own gate (actor, reward)" in _runs(spec, tmp_path)
    lagrangian = ExperimentSpec(**{**TINY, "gate": "lagrangian"})  # --gate: every run trained and acts so
    assert ", proposals picked by the lagrangian gate" in _runs(lagrangian, tmp_path)
    assert "gate" not in _runs(ExperimentSpec(**{**TINY, "gate": "reward"}), tmp_path)


def test_compare_resumes_and_ray_gives_the_same_results(tmp_path):
    local = run_experiment(ExperimentSpec(**TINY), tmp_path / "local")
    tables = (local / "tables.md").read_text()
    assert "| sac |" in tables and "| do-nothing |" in tables and (local / "curves.png").exists()
    first = results(local)
    # a finished compare recomputes nothing; an interrupted run (no done.json) resumes from its checkpoint
    seen: list[str] = []
    run_experiment(ExperimentSpec(**TINY), local, progress=lambda text, *_: seen.append(text))
    assert all(text.endswith("cached") for text in seen)
    (local / "runs" / "pgrl" / "seed-0" / "done.json").unlink()
    shutil.rmtree(local / "eval" / "pgrl")
    seen.clear()
    run_experiment(ExperimentSpec(**TINY), local, progress=lambda text, *_: seen.append(text))
    assert "pgrl seed 0: resumed" in seen and "pgrl evaluation seed-0: evaluated" in seen
    with pytest.raises(MagridInputError, match=r"another experiment \(steps differ from its experiment"):
        run_experiment(ExperimentSpec(**{**TINY, "steps": 99}), local)

    from magrid.experiments.report import write_report

    report = write_report(local).read_text()
    sections = ("Reward and survival", "Safety (paper", "Training curves", "Daily analysis", "LLM refinement")
    for section in sections:
        assert section in report
    assert "| pgrl |" in report.split("## LLM refinement")[1]  # PGRL refines through the same pipeline

    pytest.importorskip("ray")
    on_ray = run_experiment(ExperimentSpec(**TINY), tmp_path / "ray", ray_address="")
    import ray

    ray.shutdown()
    ray_results = results(on_ray)
    for label in ("sac", "pgrl", "do-nothing"):
        for key, value in first[label]["mean"].items():
            if key != "decision_ms":  # wall clock
                assert ray_results[label]["mean"][key] == value, (label, key)


def test_ablate_and_report(tmp_path):
    from magrid.experiments.report import write_report

    spec = ExperimentSpec(
        **{**TINY, "kind": "ablate", "methods": ["pgrl"], "param": "r_thr", "values": [0.3, 0.9]}
    )
    folder = run_experiment(spec, tmp_path / "abl")
    table = (folder / "ablation_r_thr.md").read_text()
    assert "| 0.3 |" in table and "| 0.9 |" in table and (folder / "ablation_r_thr.png").exists()
    report = write_report(folder)
    text = report.read_text()
    assert "## LLM refinement" in text and "## Daily analysis" in text
    assert (report.parent / "ablation_r_thr.png").exists()
    # the rows follow the values, and the LLM table says which answers came from the cache
    assert text.index("pgrl-r_thr=0.3") < text.index("pgrl-r_thr=0.9")
    assert "LLM calls (cached answers)" in text
    stale = report.parent / "refinements" / "refinement_999.png"  # left by an older report
    stale.parent.mkdir(exist_ok=True)
    stale.write_bytes(b"")
    assert write_report(folder) == report and not stale.exists()
    # a seed whose decisions never reached a refinement round has no audit: the examples come from
    # the first seed that refined, and the report is written all the same
    runs = folder / "runs" / "pgrl-r_thr=0.3"
    (runs / "seed-0").rename(runs / "seed-1")
    shutil.copytree(runs / "seed-1", runs / "seed-0")
    RunDir(runs / "seed-0").refinements_file.unlink()
    assert "seed-1" in write_report(folder).read_text()


def test_daily_analysis_counts_steps_per_episode_across_seed_runs(tmp_path):
    from magrid.experiments.report import period_analysis

    header = "agent,scenario,seed,step,reward,max_rho,cost_voltage,cost_overload,cost," + (
        "game_over,decision_ms,action,subs"
    )
    for seed_run, steps in (("seed-0", 300), ("seed-1", 100)):  # two training seeds, the same eval episode
        folder = tmp_path / "eval" / "ours" / seed_run
        folder.mkdir(parents=True)
        rows = [
            f"a,w0,0,{t},0.5,0.9,0.0,{0.1 if t == 1 else 0.0},0,0,1,do nothing," for t in range(1, steps + 1)
        ]
        (folder / "steps.csv").write_text("\n".join([header, *rows]) + "\n")
    lines = period_analysis(tmp_path, ["ours"], 288, "day")
    assert lines[2].startswith("| 1 | 194 st,")  # (288 + 100) / 2 episodes
    assert lines[3].startswith("| 2 | 6 st,")  # 12 steps of day 2 in one of the two episodes


def test_report_counts_the_episodes_doing_nothing_loses():
    from magrid.experiments.report import where_doing_nothing_fails

    def episode(scenario: str, seed: int, survival: int) -> dict:
        return {"scenario": scenario, "seed": seed, "survival_steps": survival, "episode_length": 100}

    res = {
        "do-nothing": {"episodes": [episode("a", 0, 60), episode("b", 1, 100), episode("a", 2, 80)]},
        # two seeds' runs, each over the same three episodes: longer on 2 of the 4 lost ones
        "sac": {
            "episodes": [
                *(episode("a", 0, 70), episode("b", 1, 50), episode("a", 2, 80)),
                *(episode("a", 0, 60), episode("b", 1, 100), episode("a", 2, 100)),
            ]
        },
    }
    spec = ExperimentSpec(**{**TINY, "methods": ["sac"]})
    table = "\n".join(where_doing_nothing_fails(spec, res))
    assert "2 of its 3 episodes" in table and "survives 70.0 steps" in table
    assert "| sac | 77.5 | 2 of 4 (50 %) |" in table
    assert where_doing_nothing_fails(spec, {"sac": res["sac"]}) == []  # no do-nothing: no table


def test_teacher_variants_take_one_teacher_folder_or_several_resolved(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _, one = method_variant("safety-sac+teacher", "expert")
    _, pooled = method_variant("safety-sac+teacher", ["expert", "dagger-1"])
    assert one["teacher.path"] == str(tmp_path / "expert")
    assert pooled["teacher.path"] == [str(tmp_path / "expert"), str(tmp_path / "dagger-1")]
    with pytest.raises(MagridInputError, match="needs teacher data"):
        method_variant("safety-sac+teacher")
    # the compare checks every folder before it makes one of its own
    spec = ExperimentSpec(**{**TINY, "methods": ["safety-sac+teacher"], "teacher": ["missing"]})
    with pytest.raises(MagridInputError, match=f"--teacher {tmp_path / 'missing'}: no teacher data"):
        run_experiment(spec, tmp_path / "experiment")
    assert not (tmp_path / "experiment").exists()  # so the corrected command can use the same --out


def test_compare_holds_out_each_methods_runs_acting_as_their_training_episodes_chose(tmp_path):
    spec = ExperimentSpec(
        **{**TINY, "methods": ["sac"], "choose": {"act_rho": [0.5, 1.9]}, "choose_episodes": 2}
    )
    with pytest.raises(MagridInputError, match=r"--try act_rho=0.5 gate=bogus: gate"):
        run_experiment(
            spec.model_copy(update={"choose": {**spec.choose, "gate": ["bogus"]}}), tmp_path / "bad"
        )
    assert not (tmp_path / "bad").exists()  # refused before any folder or run
    # the screen reaches each method's choice, checked as magrid choose checks it
    with pytest.raises(MagridInputError, match=r"--choose \(sac\).*screen 1: doing nothing screens at least"):
        run_experiment(spec.model_copy(update={"choose_screen": 1}), tmp_path / "bad")
    assert not (tmp_path / "bad").exists()

    folder = run_experiment(spec, tmp_path / "chosen")
    import json

    import yaml

    choice = yaml.safe_load((folder / "choose" / "sac" / "choice.yaml").read_text())
    assert [r["label"] for r in choice["candidates"]] == ["as set: shield=0", "act_rho=0.5", "act_rho=1.9"]
    for evaluation in (folder / "choose" / "sac" / "candidates").glob("*/results.json"):
        assert json.loads(evaluation.read_text())["split"] == "train"  # chosen without held-out episodes
    held = json.loads((folder / "eval" / "sac+chosen" / "seed-0" / "results.json").read_text())
    assert held["split"] == "eval" and held["acting_choice"] == str(folder / "choose" / "sac")
    chosen = {"act_rho": None, **choice["chosen"]}
    assert held["policy"]["act_rho"] == chosen["act_rho"] and held["policy"]["shield"] == 0
    tables = (folder / "tables.md").read_text()
    assert "| sac+chosen |" in tables and f"sac {choice['chosen_label']}" in tables

    seen: list[str] = []
    run_experiment(spec, folder, progress=lambda text, *_: seen.append(text))
    assert all(text.endswith("cached") for text in seen if "evaluation" in text or "seed" in text)
    assert any("acting chosen on training episodes" in text for text in seen)
