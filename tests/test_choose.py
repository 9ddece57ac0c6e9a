"""``magrid choose``: acting options chosen on training episodes, by one rule, resumably; and
``magrid evaluate --acting`` playing the choice.  Real runs and episodes on the shipped 14-bus data."""

import json
import shutil

import numpy as np
import pytest
import torch
import yaml

from magrid.cli.app import main
from magrid.config import ChoiceSpec, EvalConfig, PolicyOptions, train_config
from magrid.errors import MagridInputError
from magrid.evaluation.runner import evaluate
from magrid.experiments.choose import (
    RULES,
    candidate_figures,
    candidates,
    choice_figure,
    choose,
    confident_z,
    lead,
    load_choice,
    pick,
    screen_passes,
    versus_base,
)
from magrid.grid.make import hardest_first
from magrid.runs.trainer import Trainer
from tests.test_train import tiny

EVAL14 = ["evaluate", "--env", "ieee14", "--episodes", "1", "--max-steps", "10", "--agent"]


def row(label, survival, cost, shorter=0, versus=None):
    return {
        "label": label,
        "survival_steps": survival,
        "safety_cost": cost,
        "run_episodes_shorter_than_do_nothing": shorter,
        "versus_base": versus or paired(0.0, 0.0, 0.0, 0.0, 0),
    }


def paired(survival, survival_se, cost, cost_se, differing):
    return {
        "survival_lead": survival,
        "survival_se": survival_se,
        "safety_cost_lead": cost,
        "safety_cost_se": cost_se,
        "run_episodes_differing": differing,
    }


def test_the_rules_rank_survival_or_harm_first_then_safety_cost_and_ties_keep_the_earlier_candidate():
    rows = [row("as trained", 10.0, 0.5), row("a", 12.0, 0.9), row("b", 12.0, 0.4, 1), row("c", 12.0, 0.4)]
    assert pick(rows) == 2  # the longest survival; of those the lower cost; of equals the earlier
    assert pick([row("as trained", 12.0, 0.4), row("a", 12.0, 0.4)]) == 0  # the runs' own setting stands
    # no-harm: b ends one episode sooner than doing nothing, so c (as long, never sooner) goes first
    assert pick(rows, "no-harm") == 3
    assert pick([row("long", 30.0, 0.1, 2), row("short", 11.0, 0.9, 0)], "no-harm") == 1


def test_the_confident_rule_keeps_the_base_setting_unless_a_lead_is_beyond_noise():
    # ieee36-neurips's screened choice (docs/results/choose-neurips/): every setting survived alike on
    # all 135 run-episodes; one of them cost 2.857 less with the actors' gate (0.021 ± 0.021 in the mean)
    z = confident_z(8)
    assert z == pytest.approx(2.45, abs=0.01)  # one-sided 5 % shared by the 7 settings besides the base
    neurips = [row("as trained", 4.64, 90.040)] + [
        row(f"actors {i}", 4.64, 90.019, versus=paired(0.0, 0.0, 0.021, 0.021, 1)) for i in range(7)
    ]
    assert pick(neurips) == 1 and pick(neurips, "confident") == 0
    choice = {"candidates": neurips, "chosen_label": "as trained", "rule": RULES["confident"]}
    assert lead(choice) == (
        "No candidate leads the base setting (as trained) beyond noise (z = 2.45): the best of the others by "
        "mean, actors 0, leads by 0.00 ± 0.00 steps of survival and 0.021 ± 0.021 of SafetyCost (mean ± "
        "standard error of the paired differences; 1 run-episode differs)."
    )
    # a clear survival lead moves off the base; a larger mean that is noise does not win over it
    rows = [
        row("as trained", 100.0, 1.0),
        row("noisy", 140.0, 1.0, versus=paired(40.0, 25.0, 0.0, 0.0, 9)),  # 1.6 SE: under z = 1.96
        row("clear", 120.0, 1.0, versus=paired(20.0, 5.0, 0.0, 0.0, 30)),
    ]
    assert pick(rows) == 1 and pick(rows, "confident") == 2
    assert lead({"candidates": rows, "chosen_label": "clear", "rule": RULES["confident"]}).startswith(
        "The chosen setting leads by 20.00 ± 5.00 steps of survival"
    )
    # choice.yaml names its rule (older files only by its text, which the line above reads); the name wins
    named = {"candidates": rows, "chosen_label": "clear", "rule": "reworded", "rule_name": "confident"}
    assert lead(named).startswith("The chosen setting leads by 20.00 ± 5.00 steps of survival")
    # at the same survival a SafetyCost lead beyond noise counts; with shorter survival it does not
    safer = [row("as trained", 50.0, 2.0), row("safer", 50.0, 1.0, versus=paired(0.0, 0.0, 1.0, 0.1, 20))]
    assert pick(safer, "confident") == 1
    safer[1]["versus_base"]["survival_lead"] = -0.5
    assert pick(safer, "confident") == 0


def test_the_paired_lead_matches_run_episodes_by_run_time_series_and_seed():
    def block(*episodes):
        return {
            "episodes": [
                {"scenario": s, "seed": d, "survival_steps": n, "safety_cost": c} for s, d, n, c in episodes
            ]
        }

    base = {"results": {"a": block(("x", 0, 10, 1.0), ("y", 1, 20, 2.0)), "b": block(("x", 0, 30, 0.5))}}
    # the candidate's episodes in another order: pairs are found by (scenario, seed) within each run
    other = {"results": {"a": block(("y", 1, 26, 1.0), ("x", 0, 10, 1.0)), "b": block(("x", 0, 33, 0.5))}}
    versus = versus_base(other, base)
    assert versus["survival_lead"] == pytest.approx(3.0) and versus["run_episodes_differing"] == 2
    assert versus["survival_se"] == pytest.approx(float(torch.tensor([6.0, 0.0, 3.0]).std()) / 3**0.5)
    assert versus["safety_cost_lead"] == pytest.approx(1 / 3)
    assert versus_base(base, base)["survival_se"] == 0.0  # the base against itself: no lead, no noise
    one = {"results": {"a": block(("x", 0, 10, 1.0))}}
    assert versus_base(one, one)["survival_se"] == float("inf")  # one run-episode: no noise estimate


def test_the_lead_names_the_runner_up_and_what_moving_off_the_base_setting_rests_on():
    # ieee36-neurips's screened choice (docs/results/choose-neurips/): every setting survived 4.64
    # steps, the actors' gate won on 0.021 of SafetyCost and its twin tied it
    rows = [
        row("as trained", 4.64, 90.040),
        row("actors", 4.64, 90.019),
        row("actors margin 1", 4.64, 90.019),
    ]
    choice = {"candidates": rows, "chosen_label": rows[pick(rows)]["label"], "rule": "survival"}
    assert choice["chosen_label"] == "actors"
    assert lead(choice) == (
        "The chosen setting leads the next by the rule (actors margin 1) by nothing: the same figures, and "
        "the earlier setting stands.  It leads the base setting (as trained) by 0.021 of SafetyCost at the "
        "same survival."
    )
    # where the runner-up is the base setting, one sentence says it
    two = {"candidates": rows[:2], "chosen_label": "actors", "rule": "survival"}
    assert lead(two) == (
        "The chosen setting leads the next by the rule (as trained) by 0.021 of SafetyCost at the same "
        "survival."
    )
    # no-harm: the margin over the base is in run-episodes shorter than doing nothing's
    harm = [row("as trained", 20.0, 1.0, 3), row("a", 18.0, 1.0, 1), row("b", 19.0, 1.0, 2)]
    assert lead({"candidates": harm, "chosen_label": "a", "rule": RULES["no-harm"]}).endswith(
        "It leads the base setting (as trained) by 2 fewer run-episodes shorter than doing nothing's."
    )


def test_candidates_are_the_base_then_every_distinct_combination_and_bad_values_are_one_line():
    spec = ChoiceSpec(
        grid="ieee14", agents=["run"], tries={"act_rho": [0.9, 1.2], "gate": ["reward", "actor"]}, shield=0
    )
    labels = [label for label, _ in candidates(spec)]
    assert labels == [
        "as set: shield=0",  # the base reaches every candidate
        "act_rho=0.9 gate=reward",
        "act_rho=0.9 gate=actor",
        "act_rho=1.2 gate=reward",
        "act_rho=1.2 gate=actor",
    ]
    assert all(options["shield"] == 0 for _, options in candidates(spec))  # the base reaches every one
    # a combination that acts as an earlier one is not played twice
    assert [label for label, _ in candidates(spec.model_copy(update={"tries": {"act_rho": [None]}}))] == [
        "as set: shield=0"
    ]
    # given the runs, a combination each run acts on as on an earlier one is not played either: act_rho
    # at the runs' danger threshold (0.9 here) is how they act already, a shield setting without a shield,
    # the gate the runs trained with (their eval.gate, the base's: the reward critic unless set)
    runs = [(train_config(grid="ieee14", method="sac", danger_rho=0.9), 0.95)] * 2
    both_gates = spec.model_copy(update={"tries": {"gate": ["reward", "actor"]}})
    assert [label for label, _ in candidates(both_gates, runs)] == ["as set: shield=0", "gate=actor"]
    actor_runs = [(train_config(grid="ieee14", method="sac", eval={"gate": "actor"}), 0.95)]
    assert [label for label, _ in candidates(both_gates, actor_runs)] == ["as set: shield=0", "gate=reward"]
    tries = {"act_rho": [0.9, 1.2], "shield_screen": [2, 4]}
    labels = [label for label, _ in candidates(spec.model_copy(update={"tries": tries}), runs)]
    assert labels == ["as set: shield=0", "act_rho=1.2 shield_screen=2"]
    shielded = spec.model_copy(update={"tries": tries, "shield": 4})
    assert len(candidates(shielded, runs)) == 4  # the base and act_rho=0.9 shield_screen=4 act alike
    with pytest.raises(MagridInputError, match=r"--try gate=bogus: gate"):
        candidates(spec.model_copy(update={"tries": {"gate": ["bogus"]}}))
    with pytest.raises(ValueError, match="not an acting option"):
        ChoiceSpec(grid="ieee14", agents=["run"], tries={"nonsense": [1]})


def test_a_trained_run_acts_with_the_gate_it_trained_with_unless_told_another():
    # the gate magrid compare --gate gave a run (its eval.gate: best.pt's choice and the compare's rows)
    # is how magrid evaluate and a choice's base play it; an explicit gate still wins
    for trained in ("reward", "lagrangian", "actor"):
        config = train_config(grid="ieee14", method="safety-sac", eval={"gate": trained})
        assert PolicyOptions().as_acted(config, 0.95)["gate"] == trained
        assert PolicyOptions(gate="reward").as_acted(config, 0.95)["gate"] == "reward"
    assert train_config(grid="ieee14", method="sac").eval.gate == "reward"  # where nothing set it


def test_choose_plays_training_episodes_writes_the_choice_resumes_and_evaluate_plays_it(tmp_path, capsys):
    run = tmp_path / "run"
    Trainer(tiny(), run).run()  # acts at every step (danger 0.01): acting options change what it does
    folder = tmp_path / "choice"
    tried = ["--try", "act_rho=0.5,1.9", "--episodes", "2", "--max-steps", "30"]
    perturbed = ["--set", "augment.enabled=true", "--set", "augment.noise=0.02"]
    code = main(["choose", "--env", "ieee14", "--agent", str(run), *tried, *perturbed, "--out", str(folder)])
    printed = capsys.readouterr()
    assert code == 0 and "chosen: " in printed.out
    choice = load_choice(folder)
    assert [r["label"] for r in choice["candidates"]] == ["as trained", "act_rho=0.5", "act_rho=1.9"]
    assert choice["rule_name"] == "survival"  # the rule by name, beside its text
    # each candidate's progress line gives its paired lead over the base setting, the base's none
    progress = [line for line in printed.err.splitlines() if ": survival " in line]
    assert [("paired lead over the base" in line) for line in progress] == [False, True, True]
    # every figure comes from an evaluation on the training split, the rule picks among them
    for index, candidate in enumerate(choice["candidates"]):
        (evaluation,) = (folder / "candidates").glob(f"{index}-*")
        summary = json.loads((evaluation / "results.json").read_text())
        assert summary["split"] == "train" and summary["augment"]["noise"] == 0.02  # perturbed as asked
        assert [e["scenario"] for e in summary["episodes"]] == ["0000@0", "0001@0"]  # ieee14's training
        assert candidate["survival_steps"] == pytest.approx(summary["mean"]["survival_steps"])
        assert candidate["safety_cost"] == pytest.approx(summary["mean"]["safety_cost"])
    reference = json.loads((folder / "do-nothing" / "results.json").read_text())
    assert reference["split"] == "train"
    assert choice["do_nothing"]["survival_steps"] == pytest.approx(reference["mean"]["survival_steps"])
    rows = choice["candidates"]
    chosen = next(r for r in rows if r["label"] == choice["chosen_label"])
    assert (chosen["survival_steps"], -chosen["safety_cost"]) == max(
        (r["survival_steps"], -r["safety_cost"]) for r in rows
    )
    assert (folder / "choice.png").stat().st_size > 0
    table = (folder / "choice.md").read_text()
    assert "(chosen)" in table and "cut to 30 steps" in table and "leads the next by the rule" in table
    # doing nothing survives ieee14's first 30 steps: nothing can outlive it, and the table says so
    assert choice["do_nothing"]["episodes_lost"] == 0 and "survives every one of these episodes" in table

    # the same spec resumes without playing an episode; another one is refused, naming what differs
    spec = ChoiceSpec(**yaml.safe_load((folder / "choose.yaml").read_text()))
    again = []
    assert choose(spec, folder, on_episode=again.append) == choice and again == []
    with pytest.raises(MagridInputError, match="episodes differ"):
        choose(spec.model_copy(update={"episodes": 3}), folder)

    # held out with the choice: the options it names reach the evaluation, which records where from
    out = tmp_path / "held"
    code = main([*EVAL14, str(run), "--acting", str(folder), "--out", str(out)])
    assert code == 0
    held = json.loads((out / "results.json").read_text())
    assert held["split"] == "eval" and held["acting_choice"] == str(folder)
    # (a run acting at every step after 60 training steps ends sooner than one that never acts)
    assert choice["chosen"] == {"act_rho": 1.9} and held["policy"]["act_rho"] == 1.9
    # explicit flags still win over the choice
    chosen = ["--acting", str(folder), "--set", "act_rho=0.7", "--shield", "2", "--checkpoint", "last"]
    assert main([*EVAL14, str(run), *chosen, "--out", str(tmp_path / "set")]) == 0
    policy = json.loads((tmp_path / "set" / "results.json").read_text())["policy"]
    assert (policy["act_rho"], policy["shield"], policy["checkpoint"]) == (0.7, 2, "last")
    # a choice made on another grid is refused in one line
    code = main(["evaluate", "--env", "ieee36", "--agent", "do-nothing", "--acting", str(folder)])
    assert code == 2 and "chosen on ieee14, not ieee36" in capsys.readouterr().err

    # a candidate whose results are not the ones its options would play is played again, not reused
    (evaluation,) = (folder / "candidates").glob("2-*")
    stale = json.loads((evaluation / "results.json").read_text())
    stale["policy"]["act_rho"] = 0.5
    (evaluation / "results.json").write_text(json.dumps(stale))
    replayed = []
    assert choose(spec, folder, on_episode=replayed.append) == choice and len(replayed) == 2

    # a run trained again in its folder is another learner: every candidate plays again, doing
    # nothing (the same agent on the same episodes) does not
    checkpoint = run / "checkpoints" / "last.pt"
    state = torch.load(checkpoint, map_location="cpu", weights_only=False)
    weight = next(t for t in _tensors(state) if t.is_floating_point() and t.numel() > 1)
    weight += 0.01
    torch.save(state, checkpoint)
    replayed = []
    choose(spec, folder, on_episode=replayed.append)
    assert len(replayed) == 3 * 2 and {r.agent for r in replayed} == {str(run)}


def _tensors(tree):
    if isinstance(tree, torch.Tensor):
        yield tree
    elif isinstance(tree, dict):
        for value in tree.values():
            yield from _tensors(value)


def test_the_choice_figure_keeps_its_plot_wide_and_every_label_inside_the_image():
    import matplotlib.pyplot as plt

    # the base setting spelled out as seven options (how `magrid choose` labels a shield's base) once
    # took 70 % of the width and pushed the x label past the image's right edge
    base = (
        "as set: act_rho=0.95 shield_act_rho=0.95 shield_screen=8 "
        "shield_unsafe=128 shield_choice=loading shield=16"
    )
    labels = [base, "shield_cost=metric", "shield_cost=none"]
    rows = [
        {"label": label, "survival_steps": 530.0 - i, "survival_std": 3.0} for i, label in enumerate(labels)
    ]
    choice = {
        "grid": "ieee36-neurips",
        "episodes": 63,
        "screen": 360,
        "max_steps": 30,
        "chosen_label": base,
        "do_nothing": {"survival_steps": 204.7},
        "candidates": rows,
    }
    fig = choice_figure(choice)
    fig.canvas.draw()
    (ax,) = fig.axes
    image = fig.bbox
    assert ax.get_position().width > 0.5  # the plot, not the labels, takes most of the width
    for text in [ax.xaxis.label, ax.title, *ax.get_yticklabels()]:
        box = text.get_window_extent()
        assert image.x0 <= box.x0 < box.x1 <= image.x1 and image.y0 <= box.y0 < box.y1 <= image.y1, text
    assert [t.get_text().replace("\n", " ") for t in ax.get_yticklabels()] == labels  # wrapped, not cut
    plt.close(fig)

    # candidates that tie to a thousandth of a step (every learned setting keeping on the screened
    # episodes of ieee36-neurips) are drawn on an axis of a few steps, not blown up into a spread
    for row in rows:
        row.update(survival_steps=4.644, survival_std=0.0, survival_per_run=[4.64, 4.64, 4.6533])
    choice["do_nothing"]["survival_steps"] = 4.6444
    fig = choice_figure(choice)
    low, high = fig.axes[0].get_xlim()
    plt.close(fig)
    assert high - low >= 4.0 and low < 4.64 and high > 4.6533


def test_a_candidates_figures_are_means_over_runs_and_counts_over_their_episodes():
    def episodes(*survivals):
        return [{"scenario": f"000{i}@0", "seed": i, "survival_steps": s} for i, s in enumerate(survivals)]

    def block(*survivals, cost):
        mean = {"survival_steps": sum(survivals) / len(survivals), "safety_cost": cost}
        return {"episodes": episodes(*survivals), "mean": {**mean, "voltage_violation_rate": 0.0}}

    nothing = {"episodes": episodes(10, 30)}  # doing nothing loses the first episode at step 10
    summary = {"results": {"run-a": block(20, 30, cost=1.0), "run-b": block(5, 40, cost=3.0)}}
    figures = candidate_figures(summary, nothing)
    assert (figures["survival_steps"], figures["survival_std"]) == (23.75, 1.25)  # 25 and 22.5
    assert figures["survival_per_run"] == [25.0, 22.5] and figures["safety_cost"] == 2.0
    # run-a outlives doing nothing on episode 0; run-b ends sooner there and lasts longer on episode 1
    assert (figures["run_episodes"], figures["run_episodes_shorter_than_do_nothing"]) == (4, 1)
    assert figures["run_episodes_longer_than_do_nothing"] == 2


def test_choose_refuses_references_and_bad_folders_in_one_line(tmp_path, capsys):
    code = main(["choose", "--env", "ieee14", "--agent", "do-nothing", "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0 and "give trained run folders" in err
    assert not (tmp_path / "c").exists()  # nothing written before the input is checked
    code = main(
        ["choose", "--env", "ieee14", "--agent", "x", "--try", "act_rho", "--out", str(tmp_path / "c")]
    )
    assert code == 2 and "give OPTION=V1,V2" in capsys.readouterr().err
    twice = ["--try", "gate=actor", "--try", "gate=reward"]
    code = main(["choose", "--env", "ieee14", "--agent", "x", *twice, "--out", str(tmp_path / "c")])
    assert code == 2 and "gate is tried twice" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    code = main(["choose", "--env", "ieee14", "--agent", "do-nothing", "--out", str(tmp_path / "file")])
    assert code == 2 and "is an existing file" in capsys.readouterr().err
    with pytest.raises(ValueError, match="given twice"):
        ChoiceSpec(grid="ieee14", agents=[str(tmp_path), f"{tmp_path}/."])
    code = main(["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--acting", str(tmp_path)])
    assert code == 2 and "no choice.yaml there" in capsys.readouterr().err
    code = main(["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--set", f"acting={tmp_path}"])
    assert code == 2 and "--set acting: not settable" in capsys.readouterr().err
    (tmp_path / "choice.yaml").write_text("chosen: {act_rho: 0.9}\n")  # not what magrid choose writes
    code = main(["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--acting", str(tmp_path)])
    assert code == 2 and "not a magrid choose record" in capsys.readouterr().err


def test_hardest_first_ranks_by_doing_nothings_survival_then_its_danger_steps_then_the_index():
    passes = {0: (60.0, 0), 1: (3.0, 2), 2: (60.0, 5), 3: (3.0, 2), 4: (40.0, 9)}
    assert hardest_first(passes, 3) == [1, 3, 4]  # the two losses at step 3 (earlier first), then step 40
    assert hardest_first(passes, 4)[-1] == 2  # of the two whole episodes, the one more often in danger
    assert hardest_first(passes, 9) == [1, 3, 4, 2, 0]  # fewer than asked: all of them
    # magrid choose's screen ranks by the share survived (a dataset's windows may differ in length),
    # its episodes in plan order by their seeds whatever order the results list them in
    episodes = [
        {"seed": 12, "survival_steps": 600, "episode_length": 600, "danger_steps": 0},  # whole
        {"seed": 10, "survival_steps": 700, "episode_length": 864, "danger_steps": 3},  # lost at 81 %
        {"seed": 11, "survival_steps": 864, "episode_length": 864, "danger_steps": 7},
    ]
    assert screen_passes(episodes) == {0: (700 / 864, 3), 1: (1.0, 7), 2: (1.0, 0)}
    assert hardest_first(screen_passes(episodes), 2) == [0, 1]  # the loss, then more danger


def test_choose_with_a_screen_plays_the_episodes_where_doing_nothing_survives_least(tmp_path, capsys):
    run = tmp_path / "run"
    Trainer(tiny(), run).run()
    folder = tmp_path / "choice"
    # perturbed hard (loads and productions scaled by up to 40 %), doing nothing loses some of ieee14's
    # training episodes within a few steps and survives the others' first 60
    harsh = ["--set", "augment.enabled=true", "--set", "augment.scale_jitter=0.4", "--max-steps", "60"]
    args = ["choose", "--env", "ieee14", "--agent", str(run), "--try", "act_rho=0.5,1.9", *harsh]
    code = main([*args, "--episodes", "2", "--screen", "6", "--out", str(folder)])
    said = capsys.readouterr()
    assert code == 0 and "(of 6 doing nothing plays first" in said.out + said.err
    screened = json.loads((folder / "screen" / "results.json").read_text())["episodes"]
    assert len(screened) == 6
    share = {e["seed"]: e["survival_steps"] / e["episode_length"] for e in screened}
    ranked = sorted(screened, key=lambda e: (share[e["seed"]], -e["danger_steps"], e["seed"]))
    hardest = sorted(e["seed"] for e in ranked[:2])
    assert min(e["survival_steps"] for e in ranked[:2]) < 60 and hardest != [100000, 100001]  # not the first
    choice = load_choice(folder)
    assert (choice["screen"], choice["episodes"]) == (6, 2)
    assert choice["episode_indices"] == [s - 100000 for s in hardest]  # plan index i plays seed S + i
    # doing nothing is not played again on the kept episodes: the screen's results are the reference,
    # as a replay of those episodes (perturbed alike, each with its own seed) gives them step for step
    assert not (folder / "do-nothing").exists()
    by_seed = {e["seed"]: e for e in screened}
    assert choice["do_nothing"]["survival_steps"] == pytest.approx(
        np.mean([by_seed[s]["survival_steps"] for s in hardest])
    )
    spec = ChoiceSpec(**yaml.safe_load((folder / "choose.yaml").read_text()))
    replay = evaluate(
        EvalConfig(
            grid="ieee14", agents=["do-nothing"], episodes=6, seed=spec.seed, split="train", max_steps=60,
            episode_indices=choice["episode_indices"], augment=spec.augment.model_dump(),
        )
    )  # fmt: skip
    assert sorted(e["seed"] for e in replay["episodes"]) == hardest
    for e in replay["episodes"]:
        mine = by_seed[e["seed"]]
        assert (e["survival_steps"], e["safety_cost"]) == (mine["survival_steps"], mine["safety_cost"])
    for evaluation in (folder / "candidates").iterdir():
        summary = json.loads((evaluation / "results.json").read_text())
        assert summary["episode_indices"] == choice["episode_indices"]
        assert sorted(e["seed"] for e in summary["episodes"]) == hardest
    assert "the 2 of 6 where doing nothing survives least" in (folder / "choice.md").read_text()
    again = []
    assert choose(spec, folder, on_episode=again.append) == choice and again == []  # resumes, plays none
    # another rule on a copy of the same evaluations plays nothing either and pairs every candidate with
    # the base setting on the same run-episodes
    shutil.copytree(folder, tmp_path / "confident")
    (tmp_path / "confident" / "choose.yaml").unlink()
    confident = choose(spec.model_copy(update={"rule": "confident"}), tmp_path / "confident", again.append)
    assert again == [] and confident["rule"] == RULES["confident"]
    base = json.loads(next((folder / "candidates").glob("0-*")).joinpath("results.json").read_text())
    for index, candidate in enumerate(confident["candidates"]):
        (evaluation,) = (folder / "candidates").glob(f"{index}-*")
        summary = json.loads((evaluation / "results.json").read_text())
        assert candidate["versus_base"] == versus_base(summary, base)
    assert confident["candidates"][0]["versus_base"]["run_episodes_differing"] == 0
    assert "beyond noise (z = " in (tmp_path / "confident" / "choice.md").read_text()
    # a screen smaller than the episodes it keeps, or a subset of held-out episodes, is refused
    code = main([*args, "--episodes", "2", "--screen", "1", "--out", str(tmp_path / "small")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0 and "screen 1" in err
    with pytest.raises(ValueError, match="training episodes only"):
        EvalConfig(grid="ieee14", agents=["do-nothing"], episodes=3, episode_indices=[0])
    with pytest.raises(ValueError, match=r"distinct indices in 0\.\.2"):
        EvalConfig(grid="ieee14", agents=["do-nothing"], episodes=3, split="train", episode_indices=[3])


def test_evaluate_counts_the_episodes_episode_indices_plays(tmp_path, capsys):
    # the plan's episodes 1 and 3 of 4, as a screened choice plays them: the log counts 2, not 4
    argv = ["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--episodes", "4", "--max-steps", "5"]
    argv += ["--set", "split=train", "--set", "episode_indices=[3,1]", "--out", str(tmp_path / "eval")]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "evaluating 2 episodes" in err and "episode 2/2:" in err and "/4:" not in err
    summary = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert summary["episode_indices"] == [1, 3] and len(summary["results"]["do-nothing"]["episodes"]) == 2
