"""Experiments: compare methods and ablate a parameter, on a local process pool or a Ray cluster.

An experiment folder holds everything it needs to be resumed and reported::

    experiment.yaml                      the spec (:class:`ExperimentSpec`): rerunning it gives the same
    runs/<label>/seed-<s>/               one training run per (method or value, seed), a normal run folder
    eval/<label>/seed-<s>/results.json   its evaluation on the grid's held-out episodes (+ steps.csv)
    eval/<reference>/results.json        the references (do-nothing, greedy, ...)
    eval/<label>+shield<K>/seed-<s>/     the same run evaluated with the simulation shield's K (``shields``)
    tables.md, curves.png, results.json  the paper's tables and training curves (compare)
    ablation_<param>.md / .png           reward and survival against the value (ablate)

A job whose output exists is never recomputed; a training run with a checkpoint but no ``done.json``
(interrupted) is resumed.  Jobs are deterministic for their seeds, so a local pool (``workers``
processes, the default) and a Ray cluster (``ray=ADDRESS``, "" for a local Ray instance) give the same
numbers: the torch thread count of each training job is part of its configuration (``threads``,
else the preset's, 1), never derived from the machine's cores or from ``workers``, so another
``--workers`` or another machine gives the same numbers (tests/test_experiments.py).
A compare's method may carry a variant, ``<method>+<variant>`` (``configs/variants.yaml``: e.g.
``safety-sac+guided``), and every trained label is evaluated once per value of ``shields`` (0: the
pure policy), so one table shows each part's effect with and without it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import Field

from magrid.config import (
    CONFIG_DIR,
    DANGER_RHO_MAX,
    METHODS,
    EvalConfig,
    TrainConfig,
    _Strict,
    load_yaml,
    train_config,
    validated,
)
from magrid.errors import MagridInputError
from magrid.io import atomic_write_text

PARAM_ALIASES = {"r_thr": "refine.r_thr", "f": "refine.every", "N_LLM": "refine.n_llm", "K": "refine.tries"}
DONE = "done.json"


class ExperimentSpec(_Strict):
    """One compare or ablation experiment (``experiment.yaml``)."""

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
    teacher: str | None = Field(None, description="teacher data for the +teacher variants (magrid teach)")

    def eval_labels(self, label: str) -> list[str]:
        """The evaluation labels of one trained label: one per shield value."""
        return [shield_label(label, k) for k in self.shields]


def shield_label(label: str, k: int) -> str:
    """``safety-sac`` (the pure policy, K = 0) or ``safety-sac+shield16``."""
    return label if k == 0 else f"{label}+shield{k}"


def method_variant(label: str, teacher: str | None = None) -> tuple[str, dict[str, Any]]:
    """``<method>[+<variant>]`` -> the method and its variant's dotted overrides (configs/variants.yaml).

    ``$TEACHER`` in a variant stands for the experiment's teacher data (``--teacher``).
    """
    method, _, variant = label.partition("+")
    if method not in METHODS:
        raise MagridInputError(f"--methods {label}: unknown method; valid: {', '.join(METHODS)}")
    if not variant:
        return method, {}
    variants = load_yaml(CONFIG_DIR / "variants.yaml")
    if variant not in variants:
        valid = ", ".join(f"{method}+{v}" for v in variants)
        raise MagridInputError(f"--methods {label}: unknown variant {variant!r}; valid: {valid}")
    overrides = dict(variants[variant])
    for path, value in overrides.items():
        if value == "$TEACHER":
            if teacher is None:
                raise MagridInputError(
                    f"--methods {label}: needs teacher data (--teacher DIR, from magrid teach)"
                )
            overrides[path] = str(Path(teacher).resolve())
    return method, overrides


@dataclass(frozen=True)
class TrainJob:
    label: str
    seed: int
    config: dict[str, Any]
    run_dir: str


@dataclass(frozen=True)
class EvalJob:
    label: str
    agent: str  # a reference name or a run folder
    grid: str
    episodes: int
    seed: int
    out: str
    max_steps: int | None = None
    reference: bool = False  # a reference agent: needs no training run, so it can start at once
    shield: int | None = None  # trained runs: the shield's K (None: the run's own)


def _nested(path: str, value: Any) -> dict[str, Any]:
    keys = PARAM_ALIASES.get(path, path).split(".")
    out: dict[str, Any] = {keys[-1]: value}
    for key in reversed(keys[:-1]):
        out = {key: out}
    return out


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in extra.items():
        merged[key] = (
            _merge(merged[key], value)
            if isinstance(value, dict) and isinstance(merged.get(key), dict)
            else value
        )
    return merged


def apply_overrides(config: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``config`` (a dumped config) with ``{dotted.path: value}`` overrides merged in."""
    dotted: dict[str, Any] = {}
    for path, value in overrides.items():
        dotted = _merge(dotted, _nested(path, value))
    return _merge(config, dotted)


def plan(spec: ExperimentSpec, folder: Path) -> tuple[list[TrainJob], list[EvalJob]]:
    """The training and evaluation jobs of ``spec`` in ``folder``, with validated configurations."""
    for label in spec.methods:
        method_variant(label, spec.teacher)  # a bad method or variant: one line, before any folder is made
    # the thread count is part of each run's result: the spec's, else the preset's, never the machine's
    threads = spec.threads
    variants: list[tuple[str, str, dict[str, Any]]] = []  # (label, method, overrides)
    if spec.kind == "compare":
        variants = [(label, *method_variant(label, spec.teacher)) for label in spec.methods]
    else:
        if not spec.param or not spec.values:
            raise MagridInputError("ablate needs --param and --values")
        method = spec.methods[0]
        variants = [
            (ablation_label(method, spec.param, v), method, _nested(spec.param, _cast(v)))
            for v in spec.values
        ]
    train_jobs, eval_jobs = [], []
    for label, method, extra in variants:
        for seed in range(spec.seeds):
            base = train_config(
                grid=spec.grid, method=method, steps=spec.steps, seed=seed, preset=spec.preset,
                danger_rho=spec.danger_rho, threads=threads,
            ).model_dump(mode="json")  # fmt: skip
            config = apply_overrides(apply_overrides(base, spec.overrides), extra)
            validated(TrainConfig, config, f"{label} seed {seed}")
            run_dir = folder / "runs" / label / f"seed-{seed}"
            train_jobs.append(TrainJob(label, seed, config, str(run_dir)))
            for k in spec.shields:
                out = folder / "eval" / shield_label(label, k) / f"seed-{seed}"
                eval_jobs.append(
                    EvalJob(
                        shield_label(label, k),
                        str(run_dir),
                        spec.grid,
                        spec.episodes,
                        spec.eval_seed,
                        str(out),
                        spec.eval_max_steps,
                        shield=k,
                    )
                )
    if spec.kind == "compare":
        for ref in spec.references:
            eval_jobs.append(
                EvalJob(
                    ref,
                    ref,
                    spec.grid,
                    spec.episodes,
                    spec.eval_seed,
                    str(folder / "eval" / ref),
                    spec.eval_max_steps,
                    reference=True,
                )
            )
    return train_jobs, eval_jobs


def _cast(value: float) -> float | int:
    return int(value) if float(value).is_integer() else float(value)


def _fmt(value: float) -> str:
    return str(_cast(value))


def ablation_label(method: str, param: str, value: float) -> str:
    """The label (and run folder name) of one ablation value: ``ours-f=200``."""
    return f"{method}-{param}={_fmt(value)}"


# -- the jobs (top-level functions: they run in other processes) -------------------------------------
def run_train_job(job: TrainJob) -> str:
    from magrid.config import TrainConfig
    from magrid.training import CHECKPOINT, Trainer

    run_dir = Path(job.run_dir)
    if (run_dir / DONE).exists():
        return "cached"
    config = TrainConfig.model_validate(job.config)
    resume = (run_dir / CHECKPOINT).exists()
    trainer = Trainer(config, run_dir, resume=resume)
    try:
        row = trainer.run()
    finally:
        trainer.close()  # the training and the evaluation-during-training environments
    atomic_write_text(run_dir / DONE, json.dumps(row, default=float))
    return "resumed" if resume else "trained"


def run_eval_job(job: EvalJob) -> str:
    from magrid.evaluation import evaluate

    done = Path(job.out) / "results.json"
    # an evaluation stopped by Ctrl-C keeps its finished episodes, marked "interrupted": not a result
    if done.exists() and "interrupted" not in json.loads(done.read_text()):
        return "cached"
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    evaluate(
        EvalConfig(
            grid=job.grid,
            agents=[job.agent],
            episodes=job.episodes,
            seed=job.seed,
            out=job.out,
            max_steps=job.max_steps,
            shield=job.shield,
        )
    )
    return "evaluated"


def run_job(job: TrainJob | EvalJob) -> str:
    """One job of either kind: lets references share a pool with training (they need no run)."""
    return run_train_job(job) if isinstance(job, TrainJob) else run_eval_job(job)


def execute(
    jobs: list[Any],
    fn: Callable[[Any], str],
    workers: int,
    ray_address: str | None,
    done: Callable[[Any, str], None] | None = None,
) -> None:
    """Run ``fn`` over ``jobs``: in this process, a process pool, or Ray tasks."""
    if ray_address is not None:
        try:
            import ray
        except ImportError as error:
            raise MagridInputError("--ray needs Ray: pip install 'magrid[ray]'") from error
        if not ray.is_initialized():
            ray.init(address=ray_address or None, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(num_cpus=1)(fn)
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(ready[0])
            status = ray.get(ready[0])
            if done:
                done(job, status)
        return
    if workers == 1:
        for job in jobs:
            status = fn(job)
            if done:
                done(job, status)
        return
    import multiprocessing as mp

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(fn, job): job for job in jobs}
        from concurrent.futures import as_completed

        for future in as_completed(futures):
            status = future.result()
            if done:
                done(futures[future], status)


def run_experiment(
    spec: ExperimentSpec,
    folder: str | Path,
    ray_address: str | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> Path:
    """Train and evaluate every job of ``spec`` in ``folder`` (resuming), then write the tables."""
    folder = Path(folder)
    existing = folder / "experiment.yaml"
    if existing.exists():
        previous = validated(ExperimentSpec, load_yaml(existing), str(existing))  # corrupt: one line
        if previous.model_dump(exclude={"workers"}) != spec.model_dump(exclude={"workers"}):
            raise MagridInputError(
                f"{folder}: holds another experiment (see its experiment.yaml); use a new --out"
            )
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(existing, yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=False))
    train_jobs, eval_jobs = plan(spec, folder)
    total, count = len(train_jobs) + len(eval_jobs), 0

    def done(job: Any, status: str) -> None:
        nonlocal count
        count += 1
        if progress:
            which = f"seed {job.seed}" if isinstance(job, TrainJob) else f"evaluation {Path(job.out).name}"
            progress(f"{job.label} {which}: {status}", count, total)

    # References need no training run: they go first, beside the training jobs (the greedy expert is
    # the longest single job on ieee118), and the runs' evaluations follow once their runs exist.
    references = [job for job in eval_jobs if job.reference]
    run_evals = [job for job in eval_jobs if not job.reference]
    execute([*references, *train_jobs], run_job, spec.workers, ray_address, done)
    execute(run_evals, run_eval_job, spec.workers, ray_address, done)
    from magrid.report import write_ablation, write_tables

    if spec.kind == "compare":
        write_tables(folder)
    else:
        write_ablation(folder)
    return folder


def compare(
    grid: str = "ieee36",
    methods: list[str] | None = None,
    references: list[str] | None = None,
    seeds: int = 3,
    steps: int = 10_000,
    out: str | Path = "experiments/compare",
    ray_address: str | None = None,
    **settings: Any,
) -> Path:
    """Python twin of ``magrid compare``: trains and evaluates every method; returns the folder."""
    spec = validated(
        ExperimentSpec,
        {
            "kind": "compare",
            "grid": grid,
            "seeds": seeds,
            "steps": steps,
            **({"methods": methods} if methods else {}),
            **({"references": references} if references is not None else {}),
            **settings,
        },
        "compare",
    )
    return run_experiment(spec, out, ray_address)


def load_spec(folder: str | Path) -> ExperimentSpec:
    path = Path(folder) / "experiment.yaml"
    if not path.exists():
        raise MagridInputError(f"{folder}: not an experiment folder (no experiment.yaml)")
    return validated(ExperimentSpec, load_yaml(path), str(path))


def results(folder: str | Path) -> dict[str, dict[str, Any]]:
    """Per label: the per-seed evaluation means and their mean and std over seeds."""
    from magrid.evaluation import METRIC_KEYS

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
