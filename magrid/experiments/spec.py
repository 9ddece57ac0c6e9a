"""The experiment folder's format: its spec, its labels, where each file lives, and reading results.

An experiment folder holds everything it needs to be resumed and reported::

    experiment.yaml                      the spec (:class:`ExperimentSpec`): rerunning it gives the same
    runs/<label>/seed-<s>/               one training run per (method or value, seed), a normal run folder
    eval/<label>/seed-<s>/results.json   its evaluation on the grid's held-out episodes (+ steps.csv)
    eval/<reference>/results.json        the references (do-nothing, greedy, ...)
    eval/<label>+shield<K>/seed-<s>/     the same run evaluated with the simulation shield's K (``shields``)
    choose/<label>/                      ``choose``: the label's acting options chosen on training episodes
    eval/<label>+chosen/seed-<s>/        the same run held out acting as chosen there
    tables.md, curves.png, results.json  the paper's tables and training curves (compare)
    ablation_<param>.md / .png           reward and survival against the value (ablate)

The runner (:mod:`magrid.experiments.runner`) writes it, the report (:mod:`magrid.experiments.report`)
reads it; both go through this module, so the report never needs the runner.  A compare's method may
carry a variant, ``<method>+<variant>`` (``configs/variants.yaml``: e.g. ``safety-sac+guided``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from magrid.config import (
    CONFIG_DIR,
    DANGER_RHO_MAX,
    METHODS,
    ActingOptions,
    AugmentConfig,
    ChoiceRule,
    ChoiceSpec,
    load_yaml,
    validated,
)
from magrid.errors import MagridInputError
from magrid.evaluation.runner import METRIC_KEYS

SPEC_FILE = "experiment.yaml"

PARAM_ALIASES = {"r_thr": "refine.r_thr", "f": "refine.every", "N_LLM": "refine.n_llm", "K": "refine.tries"}
DONE = "done.json"


class ExperimentSpec(ActingOptions):
    """One compare or ablation experiment (``experiment.yaml``); how its trained runs are evaluated:
    :class:`~magrid.config.ActingOptions` and ``shields``."""

    kind: Literal["compare", "ablate"] = "compare"
    grid: str = "ieee36"
    methods: list[str] = Field(default_factory=lambda: ["sac", "pgrl", "ace", "ace-safety", "ours"])
    references: list[str] = Field(default_factory=lambda: ["do-nothing", "greedy"])
    seeds: int = Field(3, gt=0)
    steps: int = Field(10_000, gt=0)
    episodes: int = Field(9, gt=0, description="evaluation episodes per run (held-out windows x seeds)")
    eval_seed: int = 0
    eval_max_steps: int | None = Field(None, gt=0, description="cut evaluation episodes (quick looks only)")
    preset: str = "cpu"
    danger_rho: float | None = Field(None, gt=0, lt=DANGER_RHO_MAX)  # refused before any folder is made
    overrides: dict[str, Any] = Field(default_factory=dict, description="dotted config paths -> values")
    param: str | None = Field(None, description="ablate: dotted config path or r_thr, f, N_LLM, K")
    values: list[float] = Field(default_factory=list)
    workers: int = Field(1, gt=0)
    threads: int | None = Field(None, gt=0)
    shields: list[Annotated[int, Field(ge=0)]] = Field(
        default_factory=lambda: [0], description="the shield's K each trained run is evaluated with"
    )
    teacher: str | list[str] | None = Field(
        None, description="teacher data for the +teacher variants (magrid teach); several folders are pooled"
    )
    choose: dict[str, list[Any]] = Field(
        default_factory=dict,
        description="acting options tried on training episodes for each trained label's runs (magrid "
        "choose; option -> values); the held-out row <label>+chosen plays the choice",
    )
    choose_episodes: int = Field(
        ChoiceSpec.model_fields["episodes"].default,  # magrid choose's, one default for both
        gt=0,
        description="training episodes each candidate plays per run",
    )
    choose_screen: int | None = Field(
        None,
        gt=0,
        description="doing nothing screens this many training episodes; the choice plays the "
        "choose_episodes where it survives least (magrid choose --screen)",
    )
    choose_rule: ChoiceRule = Field(
        ChoiceSpec.model_fields["rule"].default, description="how the choice ranks its candidates"
    )
    choose_augment: AugmentConfig | None = Field(
        None, description="perturb the choice's training episodes as training augmentation does"
    )

    def eval_labels(self, label: str) -> list[str]:
        """The evaluation labels of one trained label: one per shield value, and its chosen acting."""
        return [shield_label(label, k) for k in self.shields] + ([chosen_label(label)] if self.choose else [])


def shield_label(label: str, k: int) -> str:
    """``safety-sac`` (the pure policy, K = 0) or ``safety-sac+shield16``."""
    return label if k == 0 else f"{label}+shield{k}"


def chosen_label(label: str) -> str:
    """``safety-sac+chosen``: the runs of ``label`` acting as their training episodes chose."""
    return f"{label}+chosen"


def choice_folder(folder: str | Path, label: str) -> Path:
    """``choose/<label>``: the ``magrid choose`` folder of one trained label's runs."""
    return Path(folder) / "choose" / label


def method_variant(
    label: str, teacher: str | list[str] | None = None, flag: str = "--methods"
) -> tuple[str, dict[str, Any]]:
    """``<method>[+<variant>...]`` -> the method and its variants' dotted overrides
    (configs/variants.yaml), merged left to right: ``safety-sac+teacher+hard``.  ``magrid compare
    --methods`` and ``magrid train --method`` (``flag``, named in the errors) read labels this way.

    ``$TEACHER`` in a variant stands for the experiment's teacher data (``--teacher``).
    """
    method, *names = label.split("+")
    if method not in METHODS:
        raise MagridInputError(f"{flag} {label}: unknown method; valid: {', '.join(METHODS)}")
    if not names:
        return method, {}
    variants = load_yaml(CONFIG_DIR / "variants.yaml")
    overrides: dict[str, Any] = {}
    for name in names:
        if name not in variants:
            valid = ", ".join(f"{method}+{v}" for v in variants)
            raise MagridInputError(f"{flag} {label}: unknown variant {name!r}; valid: {valid}")
        for path, value in variants[name].items():
            if path in overrides and overrides[path] != value:  # +unmasked+noop-keep: say, not guess
                raise MagridInputError(
                    f"{flag} {label}: variant {name!r} sets {path}={value}, an earlier one "
                    f"{overrides[path]}; use one of them"
                )
        overrides.update(variants[name])
    for path, value in overrides.items():
        if value == "$TEACHER":
            if teacher is None:
                raise MagridInputError(
                    f"{flag} {label}: needs teacher data (--teacher DIR, from magrid teach)"
                )
            if isinstance(teacher, str):
                overrides[path] = str(Path(teacher).resolve())
            else:
                overrides[path] = [str(Path(folder).resolve()) for folder in teacher]
    return method, overrides


def cast_value(value: float) -> float | int:
    return int(value) if float(value).is_integer() else float(value)


def format_value(value: float) -> str:
    return str(cast_value(value))


def ablation_label(method: str, param: str, value: float) -> str:
    """The label (and run folder name) of one ablation value: ``ours-f=200``."""
    return f"{method}-{param}={format_value(value)}"


def spec_file(folder: str | Path) -> Path:
    return Path(folder) / SPEC_FILE


def run_folder(folder: str | Path, label: str, seed: int) -> Path:
    """``runs/<label>/seed-<s>``: the training run of one label and seed."""
    return Path(folder) / "runs" / label / f"seed-{seed}"


def run_folders(folder: str | Path, label: str) -> list[Path]:
    """Every training run of ``label`` present, by seed."""
    return sorted((Path(folder) / "runs" / label).glob("seed-*"))


def trained_labels(folder: str | Path, labels: list[str]) -> list[str]:
    """Those of ``labels`` with training runs in ``folder`` (references have none)."""
    return [label for label in labels if (Path(folder) / "runs" / label).exists()]


def eval_folder(folder: str | Path, label: str, seed: int | None = None) -> Path:
    """``eval/<label>/seed-<s>`` (a trained label) or ``eval/<label>`` (a reference)."""
    base = Path(folder) / "eval" / label
    return base if seed is None else base / f"seed-{seed}"


def steps_files(folder: str | Path, label: str) -> list[Path]:
    """The per-step records (``steps.csv``) of every evaluation of ``label``."""
    return sorted((Path(folder) / "eval" / label).glob("**/steps.csv"))


def load_spec(folder: str | Path) -> ExperimentSpec:
    path = spec_file(folder)
    if not path.exists():
        raise MagridInputError(f"{folder}: not an experiment folder (no experiment.yaml)")
    return validated(ExperimentSpec, load_yaml(path), str(path))


def results(folder: str | Path) -> dict[str, dict[str, Any]]:
    """Per label: the per-seed evaluation means and their mean and std over seeds."""
    folder = Path(folder)
    out: dict[str, dict[str, Any]] = {}
    for path in sorted((folder / "eval").glob("**/results.json")):
        label_dir = path.parent if not path.parent.name.startswith("seed-") else path.parent.parent
        label = label_dir.name
        summary = json.loads(path.read_text())
        if "interrupted" in summary:
            continue  # a Ctrl-C'd evaluation's first episodes: rerun, not a result to average
        block = next(iter(summary["results"].values()))
        entry = out.setdefault(label, {"per_seed": [], "episodes": []})
        entry["per_seed"].append(block["mean"])
        entry["episodes"].extend(block["episodes"])
    for entry in out.values():
        rows = entry["per_seed"] if len(entry["per_seed"]) > 1 else entry["episodes"]
        entry["over"] = "seeds" if len(entry["per_seed"]) > 1 else "episodes"
        keys = [k for k in METRIC_KEYS if all(k in r for r in rows)]  # older results lack newer metrics
        entry["mean"] = {k: float(np.mean([r[k] for r in rows])) for k in keys}
        entry["std"] = {k: float(np.std([r[k] for r in rows])) for k in keys}
    return out
