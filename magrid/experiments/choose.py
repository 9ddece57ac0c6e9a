"""``magrid choose``: how trained runs act, chosen on training episodes, never on held-out ones.

A trained run's acting options (:class:`~magrid.config.PolicyOptions`: from which loading it acts,
which gate, a gate margin, safe mode's reconnections, the shield and its settings) change what it
does without changing what it learned, and on a grid where the pure policy harms they decide whether
it does.  A held-out figure is honest only if the option was chosen without the held-out episodes.
``choose`` makes that choice the same way every time, for any grid or dataset path: each candidate
setting (the base first: the runs' own, or the one given with ``--set``; then the product of the
values tried for each option) plays the grid's training split with every run, beside doing nothing on
the same episodes, and the rule picks:

    the longest mean survival over the runs, then the lowest mean SafetyCost; on a tie (the same two
    figures) the earlier candidate, so the base setting stands unless another does better.

``--rule confident`` asks more of a candidate before it displaces the base setting: a lead beyond the
noise of the selection set, measured on the same run-episodes (:func:`versus_base`, :func:`pick`).
A choice that turned on one run-episode of 135 (ieee36-neurips, ``docs/results/choose-neurips/``)
then stays with how the runs were trained.

Its folder resumes (a candidate whose evaluation finished is not played again)::

    choose.yaml               the spec (:class:`~magrid.config.ChoiceSpec`): the same command resumes
    screen/                   with --screen M: doing nothing on M training episodes, of which the
                              candidates play the --episodes N where it survives least (the
                              reference: its results on those N)
    do-nothing/               without --screen, the reference on the same episodes (``magrid
                              evaluate``'s files)
    candidates/<i>-<label>/   one evaluation per candidate, every run an agent
    choice.yaml               the rule (``rule_name``, and its text), the chosen options and every
                              candidate's figures, with its paired lead over the base setting
                              (``versus_base``; ``magrid evaluate --acting``)
    choice.md, choice.png     the same as a table and as a figure (each candidate's mean and runs;
                              do-nothing's survival the line)

``magrid evaluate --acting DIR`` then plays the held-out episodes with the chosen options.
"""

from __future__ import annotations

import itertools
import json
import os
import textwrap
from collections.abc import Callable
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np
import yaml

from magrid.config import (
    SHIELD_OPTIONS,
    ChoiceSpec,
    EvalConfig,
    PolicyOptions,
    TrainConfig,
    load_yaml,
    validated,
)
from magrid.errors import MagridInputError
from magrid.evaluation.runner import (
    EpisodeResult,
    evaluate,
    mean_metrics,
    policy_options,
    std_metrics,
    trained_checkpoints,
    validate_agents,
)
from magrid.grid.datasets import SPLIT_ENV, resolve_grid
from magrid.grid.make import hardest_first
from magrid.io import atomic_path, atomic_write_text, check_output_dir
from magrid.runs.rundir import RunDir

SPEC = "choose.yaml"
SCREEN = "screen"  # doing nothing on every screened episode (--screen)
CHOICE = "choice.yaml"
RULES = {
    "survival": "the longest mean survival over the runs, then the lowest mean SafetyCost; on a tie the "
    "earlier candidate (the base setting first)",
    "no-harm": "the fewest run-episodes ending sooner than doing nothing's, then the longest mean survival, "
    "then the lowest mean SafetyCost; on a tie the earlier candidate (the base setting first)",
    "confident": "the base setting, unless a candidate leads it beyond noise on the same run-episodes "
    "(a mean survival lead over z standard errors of the paired differences, or no shorter mean survival "
    "and a SafetyCost lead over z of its standard errors; z one-sided at 5 % shared by the candidates, "
    "Bonferroni); of those, the longest mean survival, then the lowest mean SafetyCost, then the earlier "
    "candidate",
}
CONFIDENCE = 0.05  # the confident rule's one-sided error rate, shared by the candidates against the base
REFERENCE = "do-nothing"


def candidates(
    spec: ChoiceSpec, runs: list[tuple[TrainConfig, float]] | None = None
) -> list[tuple[str, dict[str, Any]]]:
    """(label, options) of every distinct candidate: the base setting first ("as trained", the runs' own,
    or "as set: shield=0"), then each combination of ``tries`` in the order given.  A combination that
    acts as an earlier one on every run is left out: with the same options (``gate=reward``, the
    default gate) or, given ``runs`` (each run's config and its grid's danger threshold), the same
    options as each run resolves them (:meth:`~magrid.config.PolicyOptions.as_acted`: ``act_rho``
    at the runs' own danger threshold, a shield option where there is no shield)."""
    base = spec.base()
    changed = changed_options(base)  # the base: the runs' own setting, or the one given
    first = (
        "as set: " + " ".join(f"{k}={option_text(v)}" for k, v in changed.items())
        if changed
        else "as trained"
    )
    names = list(spec.tries)
    out: list[tuple[str, dict[str, Any]]] = []
    seen: list[Any] = []
    combos = [(), *itertools.product(*(spec.tries[n] for n in names))]
    for combo in combos:
        tried = dict(zip(names, combo, strict=True)) if combo else {}
        options = validated(PolicyOptions, {**base, **tried}, _what(tried))
        acts = options.model_dump() if runs is None else [_acts(options, c, rho) for c, rho in runs]
        if acts in seen:
            continue
        seen.append(acts)
        label = " ".join(f"{k}={option_text(v)}" for k, v in tried.items()) if tried else first
        out.append((label, options.model_dump()))
    return out


def _acts(options: PolicyOptions, config: TrainConfig, grid_danger_rho: float) -> dict[str, Any]:
    """What a run acts on: ``options`` as it resolves them, less the shield's settings where it has no
    K (a pure policy reads none of them)."""
    acts = options.as_acted(config, grid_danger_rho)
    return {k: v for k, v in acts.items() if acts["shield"] or k not in SHIELD_OPTIONS}


def _what(tried: dict[str, Any]) -> str:
    return (
        "--try " + " ".join(f"{k}={option_text(v)}" for k, v in tried.items())
        if tried
        else "the base setting"
    )


def option_text(value: Any) -> str:
    """An option's value as ``--set`` and ``--try`` read it (YAML: null, true, 0.95, actor)."""
    return "null" if value is None else str(value).lower() if isinstance(value, bool) else str(value)


def _folder_name(index: int, label: str) -> str:
    return f"{index}-" + "".join(c if c.isalnum() or c in "._=-" else "_" for c in label.replace(" ", "+"))


def _finished(config: EvalConfig) -> dict[str, Any] | None:
    """The results in ``config.out`` where they are the ones ``config`` would play, to the end: not
    interrupted, the same agents (each run's checkpoint file unchanged: not trained again in its
    folder), episodes, acting options and perturbation (else they are played again, never reused)."""
    path = Path(str(config.out)) / "results.json"
    if not path.is_file():
        return None
    summary = json.loads(path.read_text())
    augment = config.augment.model_dump() if config.augment is not None and config.augment.enabled else None
    same = (
        "interrupted" not in summary
        and list(summary["results"]) == config.agents
        and summary.get("split") == config.split
        and summary.get("policy") == policy_options(config).model_dump()
        and summary.get("augment") == augment
        and summary.get("checkpoints", {}) == trained_checkpoints(config)
        and summary.get("episode_indices") == config.episode_indices
        and all(len(block["episodes"]) == config.played_episodes() for block in summary["results"].values())
    )
    return summary if same else None


def _evaluation(
    spec: ChoiceSpec,
    agents: list[str],
    options: dict[str, Any],
    out: Path,
    indices: list[int] | None = None,
) -> EvalConfig:
    """``agents`` on the choice's training episodes: the first ``spec.episodes``, or with a screen
    those ``indices`` of its ``spec.screen`` (None: every screened one, the screen itself)."""
    return validated(
        EvalConfig,
        {
            **options,
            "grid": spec.grid,
            "agents": agents,
            "episodes": spec.episodes if spec.screen is None else spec.screen,
            "episode_indices": indices,
            "seed": spec.seed,
            "workers": spec.workers,
            "backend": spec.backend,
            "max_steps": spec.max_steps,
            "split": "train",  # the point of choosing: never the held-out episodes
            "augment": None if spec.augment is None else spec.augment.model_dump(),
            "out": str(out),
        },
        "magrid choose",
    )


def in_plan_order(episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """An evaluation's episodes by plan index: episode ``i`` of a plan plays with the ``i``-th seed
    (``episode_plan``), so the seeds order them."""
    return sorted(episodes, key=lambda e: e["seed"])


def screen_passes(episodes: list[dict[str, Any]]) -> dict[int, tuple[float, int]]:
    """Doing nothing's screened episodes as plan index -> (the share of the episode it survives, its
    danger steps): a share, as a dataset's windows may differ in length."""
    return {
        i: (e["survival_steps"] / e["episode_length"], int(e["danger_steps"]))
        for i, e in enumerate(in_plan_order(episodes))
    }


def screened_reference(episodes: list[dict[str, Any]], indices: list[int]) -> dict[str, Any]:
    """Doing nothing on the kept ``indices`` of a screen, read off the screen's episodes: each episode
    is reset with its own seed, so playing them again would give these results step for step."""
    ordered = in_plan_order(episodes)
    kept = [ordered[i] for i in indices]
    return {"episodes": kept, "mean": mean_metrics(kept), "std": std_metrics(kept)}


def candidate_figures(summary: dict[str, Any], reference: dict[str, Any]) -> dict[str, Any]:
    """A candidate's figures: means over its runs (each run's mean over its episodes), and over every
    run's episodes how many end sooner or later than doing nothing's on the same (time series, seed)."""
    nothing = {(e["scenario"], e["seed"]): e["survival_steps"] for e in reference["episodes"]}
    survival, cost, voltage, danger_ms, shorter, longer, played = [], [], [], [], 0, 0, 0
    for block in summary["results"].values():
        survival.append(float(block["mean"]["survival_steps"]))
        cost.append(float(block["mean"]["safety_cost"]))
        voltage.append(float(block["mean"]["voltage_violation_rate"]))
        danger_ms.append(float(block["mean"].get("decision_ms_danger", float("nan"))))
        for e in block["episodes"]:
            base = nothing[(e["scenario"], e["seed"])]
            shorter += int(e["survival_steps"] < base)
            longer += int(e["survival_steps"] > base)
            played += 1
    return {
        "survival_steps": float(np.mean(survival)),
        "survival_std": float(np.std(survival)),
        "survival_per_run": [round(v, 2) for v in survival],
        "safety_cost": float(np.mean(cost)),
        "safety_cost_std": float(np.std(cost)),
        "voltage_violation_rate": float(np.mean(voltage)),
        "decision_ms_danger": float(np.mean(danger_ms)),
        "run_episodes": played,
        "run_episodes_shorter_than_do_nothing": shorter,
        "run_episodes_longer_than_do_nothing": longer,
    }


def versus_base(summary: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
    """A candidate's paired lead over the base setting: on every run-episode both played (the same run,
    time series and seed) the candidate's survival minus the base's and the base's SafetyCost minus the
    candidate's, as means with the standard error of each mean (inf with fewer than two: no noise
    estimate), and how many run-episodes differ at all."""
    survival, cost = [], []
    for agent, block in summary["results"].items():
        theirs = {(e["scenario"], e["seed"]): e for e in base["results"][agent]["episodes"]}
        for e in block["episodes"]:
            other = theirs[(e["scenario"], e["seed"])]
            survival.append(float(e["survival_steps"] - other["survival_steps"]))
            cost.append(float(other["safety_cost"] - e["safety_cost"]))

    def standard_error(values: list[float]) -> float:
        return float(np.std(values, ddof=1) / np.sqrt(len(values))) if len(values) > 1 else float("inf")

    return {
        "run_episodes_differing": sum(s != 0 or c != 0 for s, c in zip(survival, cost, strict=True)),
        "survival_lead": float(np.mean(survival)),
        "survival_se": standard_error(survival),
        "safety_cost_lead": float(np.mean(cost)),
        "safety_cost_se": standard_error(cost),
    }


def confident_z(candidates: int) -> float:
    """The confident rule's z: one-sided :data:`CONFIDENCE`, shared by the ``candidates - 1`` settings
    that could displace the base (Bonferroni), so trying more settings does not make a lucky one likelier
    to win."""
    return NormalDist().inv_cdf(1 - CONFIDENCE / max(1, candidates - 1))


def beyond_noise(versus: dict[str, Any], z: float) -> bool:
    """Whether a paired lead (:func:`versus_base`) over the base setting is more than noise: survival
    over ``z`` standard errors, or survival no shorter and SafetyCost over ``z`` of its own."""
    if versus["survival_lead"] > z * versus["survival_se"]:
        return True
    return versus["survival_lead"] > -1e-9 and versus["safety_cost_lead"] > z * versus["safety_cost_se"]


def pick(rows: list[dict[str, Any]], rule: str = "survival") -> int:
    """The index of the chosen row by ``rule`` (:data:`RULES`); earlier rows win ties.

    ``survival`` is the paper's measure first; ``no-harm`` is an operator's: a setting that sometimes
    loses an episode doing nothing survives ranks below one that never does, whatever its mean.
    ``confident`` ranks as ``survival`` among the base setting (row 0) and the rows whose
    ``versus_base`` lead is :func:`beyond_noise`: on a selection set of a few hundred run-episodes a
    difference from one of them decides ``survival`` and carries nothing held out.
    """

    def key(row: dict[str, Any]) -> tuple[float, ...]:  # larger is better, rounded so equal figures tie
        figures = (round(row["survival_steps"], 9), -round(row["safety_cost"], 9))
        return (-row["run_episodes_shorter_than_do_nothing"], *figures) if rule == "no-harm" else figures

    allowed = list(range(len(rows)))
    if rule == "confident":
        z = confident_z(len(rows))
        allowed = [i for i in allowed if i == 0 or beyond_noise(rows[i]["versus_base"], z)]
    best = allowed[0]
    for i in allowed:
        if key(rows[i]) > key(rows[best]):
            best = i
    return best


def changed_options(options: dict[str, Any]) -> dict[str, Any]:
    """The options of a setting that differ from the defaults (None: the run's own): what
    ``choice.yaml`` names, so the file reads as the settings to apply."""
    defaults = PolicyOptions().model_dump()
    return {k: v for k, v in options.items() if v != defaults[k]}


def check_choice(spec: ChoiceSpec, folder: Path) -> list[tuple[str, dict[str, Any]]]:
    """Every input of a choice checked, one line on the first bad one, before anything is written or
    played: the folder, the runs (trained run folders, not references), each candidate's options, and a
    folder that holds another choice.  Returns the candidates."""
    check_output_dir(folder, "--out")
    references = [a for a in validate_agents(spec.agents) if not Path(a).expanduser().exists()]
    if references:
        raise MagridInputError(
            f"--agent {references[0]}: a reference agent acts as it is; give trained run folders"
        )
    runs = [RunDir(a).config() for a in spec.agents]
    plan = candidates(spec, [(c, resolve_grid(c.grid).danger_rho) for c in runs])
    existing = folder / SPEC
    if existing.exists():
        previous = validated(ChoiceSpec, load_yaml(existing), str(existing))
        before, now = previous.model_dump(exclude={"workers"}), spec.model_dump(exclude={"workers"})
        if before != now or list(previous.tries) != list(spec.tries):  # the order ranks the ties
            keys = ", ".join(sorted(k for k in now if before.get(k) != now[k])) or "the order of tries"
            raise MagridInputError(
                f"--out {folder}: holds another choice ({keys} differ from its {SPEC}); use a new --out"
            )
    return plan


def choose(
    spec: ChoiceSpec,
    folder: str | Path,
    on_episode: Callable[[EpisodeResult], None] | None = None,
    on_candidate: Callable[[str, dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Play every candidate on the training episodes (resuming ``folder``), write the choice and
    return it (the module docstring's format)."""
    folder = Path(folder)
    plan = check_choice(spec, folder)
    if spec.split is not None:  # a dataset path's training chronics, in this process and its workers
        os.environ[SPLIT_ENV] = spec.split
    existing = folder / SPEC
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(existing, yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=False))

    def played(
        agents: list[str], options: dict[str, Any], out: Path, indices: list[int] | None = None
    ) -> dict[str, Any]:
        config = _evaluation(spec, agents, options, out, indices)
        return _finished(config) or evaluate(config, on_episode=on_episode)

    nothing_options = PolicyOptions().model_dump()
    indices = None
    if spec.screen is not None:  # doing nothing on every screened episode; the hardest are kept
        screened = played([REFERENCE], nothing_options, folder / SCREEN)["results"][REFERENCE]
        indices = sorted(hardest_first(screen_passes(screened["episodes"]), spec.episodes))
        nothing = screened_reference(screened["episodes"], indices)  # already played: not again
    else:
        nothing = played([REFERENCE], nothing_options, folder / REFERENCE)["results"][REFERENCE]
    rows, base = [], None
    for index, (label, options) in enumerate(plan):
        summary = played(spec.agents, options, folder / "candidates" / _folder_name(index, label), indices)
        if base is None:  # the base setting: every candidate's paired lead is over it
            base = summary
        row = {"label": label, "options": changed_options(options), **candidate_figures(summary, nothing)}
        row["versus_base"] = versus_base(summary, base)
        rows.append(row)
        if on_candidate is not None:
            on_candidate(label, row)
    chosen = pick(rows, spec.rule)
    choice = {
        "grid": spec.grid,
        "agents": spec.agents,
        "split": "train",
        "episodes": spec.episodes,
        "seed": spec.seed,
        "screen": spec.screen,
        "episode_indices": indices,
        "augment": None if spec.augment is None else spec.augment.model_dump(),
        "max_steps": spec.max_steps,
        "backend": spec.backend,
        "split_file": spec.split,
        "rule": RULES[spec.rule],
        "rule_name": spec.rule,
        "chosen": rows[chosen]["options"],
        "chosen_label": rows[chosen]["label"],
        "outlives_do_nothing": rows[chosen]["survival_steps"] > nothing["mean"]["survival_steps"] + 1e-9,
        "do_nothing": {
            "episodes_lost": sum(e["survival_steps"] < e["episode_length"] for e in nothing["episodes"]),
            "survival_steps": float(nothing["mean"]["survival_steps"]),
            "safety_cost": float(nothing["mean"]["safety_cost"]),
            "voltage_violation_rate": float(nothing["mean"]["voltage_violation_rate"]),
        },
        "candidates": rows,
    }
    atomic_write_text(folder / CHOICE, yaml.safe_dump(choice, sort_keys=False))
    atomic_write_text(folder / "choice.md", choice_table(choice))
    plot_choice(choice, folder / "choice.png")
    return choice


def choice_table(choice: dict[str, Any]) -> str:
    """``choice.md``: every candidate beside doing nothing, the chosen one in bold."""
    ref = choice["do_nothing"]
    played = choice["candidates"][0]["run_episodes"]
    lines = [
        f"# {choice['grid']}: acting options chosen on {choice['episodes']} training episodes"
        + episodes_note(choice),
        "",
        f"Runs: {', '.join(choice['agents'])}.  Rule: {choice['rule']}.",
        "",
        "| setting | survival (mean ± std over runs) | per run | SafetyCost | voltage % | of the "
        f"{played} run-episodes: shorter / longer than doing nothing | decision ms, danger steps |",
        "|---|---|---|---|---|---|---|",
        f"| do-nothing | {ref['survival_steps']:.2f} | | {ref['safety_cost']:.3f} | "
        f"{ref['voltage_violation_rate']:.2f} | | |",
    ]
    for row in choice["candidates"]:
        chosen = row["label"] == choice["chosen_label"]
        label = f"**{row['label']} (chosen)**" if chosen else row["label"]
        lines.append(
            f"| {label} | {row['survival_steps']:.2f} ± {row['survival_std']:.2f} | "
            f"{', '.join(f'{v:.2f}' for v in row['survival_per_run'])} | {row['safety_cost']:.3f} | "
            f"{row['voltage_violation_rate']:.2f} | {row['run_episodes_shorter_than_do_nothing']} / "
            f"{row['run_episodes_longer_than_do_nothing']} | {row['decision_ms_danger']:.1f} |"
        )
    lines += ["", lead(choice)]
    if not choice["outlives_do_nothing"]:
        lines += ["", no_better_than_nothing(choice)]
    return "\n".join(lines) + "\n"


def lead(choice: dict[str, Any]) -> str:
    """By how much the chosen setting leads the one the rule ranks next, in the figure that decided:
    a lead of a few hundredths of a step is a near tie, which a reader should see as one.  Where it
    is not the base setting, also by how much it leads that one: what moving off how the runs were
    trained rests on (two hundredths of SafetyCost over four-step episodes are not evidence)."""
    rows = choice["candidates"]
    if len(rows) < 2:
        return "One setting: nothing to choose between."
    rule = choice.get("rule_name") or next(  # files written before rule_name: by the rule's text
        (name for name, text in RULES.items() if text == choice["rule"]), choice["rule"]
    )
    chosen = next(r for r in rows if r["label"] == choice["chosen_label"])
    if rule == "confident":
        return _confident_lead(rows, chosen)
    others = [r for r in rows if r is not chosen]
    runner_up = others[pick(others, rule)]
    by = _margin(chosen, runner_up, rule)
    text = f"The chosen setting leads the next by the rule ({runner_up['label']}) by {by}."
    base = rows[0]
    if chosen is not base and runner_up is not base:
        text += f"  It leads the base setting ({base['label']}) by {_margin(chosen, base, rule)}."
    return text


def _confident_lead(rows: list[dict[str, Any]], chosen: dict[str, Any]) -> str:
    """The confident rule's lead line: the paired lead over the base setting, in standard errors."""
    z = confident_z(len(rows))
    base = rows[0]
    if chosen is base:
        closest = rows[1:][pick(rows[1:], "survival")]
        return (
            f"No candidate leads the base setting ({base['label']}) beyond noise (z = {z:.2f}): the best of "
            f"the others by mean, {closest['label']}, {paired_lead(closest['versus_base'])}."
        )
    return (
        f"The chosen setting {paired_lead(chosen['versus_base'])} over the base setting ({base['label']}), "
        f"beyond noise (z = {z:.2f})."
    )


def paired_lead(versus: dict[str, Any]) -> str:
    """A paired lead as a reader weighs it: the mean, its standard error, how many run-episodes differ
    (``choice.md``'s lead line and ``magrid choose``'s progress line)."""
    differing = versus["run_episodes_differing"]
    differ = "run-episode differs" if differing == 1 else "run-episodes differ"
    return (
        f"leads by {versus['survival_lead']:.2f} ± {versus['survival_se']:.2f} steps of survival and "
        f"{versus['safety_cost_lead']:.3f} ± {versus['safety_cost_se']:.3f} of SafetyCost (mean ± standard "
        f"error of the paired differences; {differing} {differ})"
    )


def _margin(chosen: dict[str, Any], other: dict[str, Any], rule: str) -> str:
    """How ``chosen`` beats ``other`` in the first figure of ``rule`` where they differ."""
    shorter = "run_episodes_shorter_than_do_nothing"
    if rule == "no-harm" and chosen[shorter] != other[shorter]:
        return f"{other[shorter] - chosen[shorter]} fewer run-episodes shorter than doing nothing's"
    if round(chosen["survival_steps"], 9) != round(other["survival_steps"], 9):
        return f"{chosen['survival_steps'] - other['survival_steps']:.2f} steps of mean survival"
    if round(chosen["safety_cost"], 9) != round(other["safety_cost"], 9):
        return f"{other['safety_cost'] - chosen['safety_cost']:.3f} of SafetyCost at the same survival"
    return "nothing: the same figures, and the earlier setting stands"


def episodes_note(choice: dict[str, Any]) -> str:
    """How the choice's episodes differ from whole training windows: screened, perturbed, cut short."""
    notes = []
    if choice.get("screen"):
        notes.append(f"the {choice['episodes']} of {choice['screen']} where doing nothing survives least")
    if (choice.get("augment") or {}).get("enabled"):
        notes.append("perturbed as in training")
    if choice.get("max_steps"):
        notes.append(f"cut to {choice['max_steps']} steps: a quick look, not a choice for whole episodes")
    return f" ({'; '.join(notes)})" if notes else ""


def no_better_than_nothing(choice: dict[str, Any]) -> str:
    """The line a choice gets where no candidate outlives doing nothing: what that says, what to try."""
    shielded = any((row["options"].get("shield") or 0) > 0 for row in choice["candidates"])
    then = (
        "a larger K or the shield's own options (shield_act_rho, shield_screen) may do better, else doing "
        "nothing is the honest choice here"
        if shielded
        else "try the shield (--try shield=0,16) or a gate margin that refuses their proposals"
    )
    if choice["do_nothing"].get("episodes_lost") == 0:
        return (
            "Doing nothing survives every one of these episodes whole, so no setting can outlive it here "
            "and the SafetyCost chose; episodes where it fails (more of them, or perturbed: "
            "--set augment.enabled=true ...) would tell the settings apart."
        )
    return (
        f"No setting tried outlives doing nothing on these episodes (chosen {choice['chosen_label']}: "
        f"{_chosen(choice)['survival_steps']:.2f} against {choice['do_nothing']['survival_steps']:.2f}): "
        f"as they act here the runs harm this grid or do what doing nothing does; {then}."
    )


def _chosen(choice: dict[str, Any]) -> dict[str, Any]:
    return next(r for r in choice["candidates"] if r["label"] == choice["chosen_label"])


LABEL_WIDTH = 40  # characters a candidate's label keeps on one line of the figure before it wraps
MIN_SPAN = 4.0  # grid steps the survival axis spans at least, so a tie does not look like a spread


def choice_figure(choice: dict[str, Any]) -> Any:
    """Mean survival per candidate (std over the runs, each run a dot), doing nothing's as a line.
    Points, not bars from zero: candidates often differ by a few steps of several hundred.  Labels
    wrap at :data:`LABEL_WIDTH` and the figure grows with their lines: a base setting spelled out
    as seven options would otherwise take half the width and push the x label off the image."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = choice["candidates"]
    labels = [textwrap.fill(r["label"], LABEL_WIDTH) for r in rows]
    label_lines = [label.count("\n") + 1 for label in labels]
    heights = [0.45 + 0.14 * (lines - 1) for lines in label_lines]  # inches a candidate's row takes
    y = np.cumsum(heights[::-1])[::-1] - np.array(heights) / 2  # the first candidate on top
    fig, ax = plt.subplots(figsize=(9.5, sum(heights) + 2.0))
    for row, at in zip(rows, y, strict=True):
        colour = "tab:green" if row["label"] == choice["chosen_label"] else "tab:blue"
        runs = row.get("survival_per_run", [])
        ax.plot(runs, [at] * len(runs), ".", color="grey", markersize=5)
        ax.errorbar(row["survival_steps"], at, xerr=row["survival_std"], fmt="o", color=colour, capsize=3)
    ax.axvline(choice["do_nothing"]["survival_steps"], color="black", linestyle="--", label="do-nothing")
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_ylim(0, sum(heights))
    xlabel = "mean survival on the training episodes (grid steps)\nbars: std over runs, dots: runs"
    ax.set_xlabel(xlabel, fontsize=9)
    on = textwrap.fill(f"on {choice['episodes']} training episodes{episodes_note(choice)}", 90)
    ax.set_title(f"{choice['grid']}: acting options, chosen in green\n{on}", fontsize=9)
    low, high = ax.get_xlim()
    if high - low < MIN_SPAN:  # candidates that tie to a fraction of a step are drawn as a tie
        middle = (low + high) / 2
        ax.set_xlim(middle - MIN_SPAN / 2, middle + MIN_SPAN / 2)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def plot_choice(choice: dict[str, Any], path: Path) -> None:
    """:func:`choice_figure`, written atomically to ``path``."""
    import matplotlib.pyplot as plt

    fig = choice_figure(choice)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def load_choice(path: str | Path) -> dict[str, Any]:
    """The options a ``magrid choose`` folder (or its ``choice.yaml``) chose, validated; one line when
    it is not one."""
    path = Path(path)
    file = path / CHOICE if path.is_dir() else path
    if not file.is_file():
        raise MagridInputError(f"--acting {path}: no {CHOICE} there (make one with magrid choose)")
    try:
        choice = yaml.safe_load(file.read_text())
    except yaml.YAMLError:
        raise MagridInputError(f"--acting {path}: {file.name} is not YAML (rerun magrid choose)") from None
    kinds = {"chosen": dict, "chosen_label": str, "grid": str, "agents": list, "episodes": int}
    wrong = [
        k for k, kind in kinds.items() if not isinstance(choice, dict) or not isinstance(choice.get(k), kind)
    ]
    if wrong:
        raise MagridInputError(
            f"--acting {path}: {file.name} is not a magrid choose record (no {wrong[0]}; rerun magrid choose)"
        )
    validated(PolicyOptions, choice["chosen"], f"--acting {path}")
    return choice
