"""Experiments: compare methods and ablate a parameter, on a local process pool or a Ray cluster.

The folder's format is :mod:`magrid.experiments.spec`.  A job whose output exists is never
recomputed; a training run with a checkpoint but no ``done.json`` (interrupted) is resumed.  Jobs are
deterministic for their seeds, so a local pool (``workers`` processes, the default) and a Ray cluster
(``ray=ADDRESS``, "" for a local Ray instance) give the same numbers: the torch thread count of each
training job is part of its configuration (``threads``, else the preset's, 1), never derived from the
machine's cores or from ``workers``, so another ``--workers`` or another machine gives the same numbers
(tests/test_experiments.py).  Every trained label is evaluated once per value of ``shields`` (0: the
pure policy), so one table shows each part's effect with and without it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from magrid.config import (
    SHIELD_OPTIONS,
    ActingOptions,
    ChoiceSpec,
    EvalConfig,
    PolicyOptions,
    TrainConfig,
    apply_overrides,
    load_yaml,
    train_config,
    validated,
)
from magrid.errors import MagridInputError
from magrid.evaluation.runner import evaluate
from magrid.experiments.choose import candidates, choose
from magrid.experiments.report import write_ablation, write_tables
from magrid.experiments.spec import (
    DONE,
    PARAM_ALIASES,
    ExperimentSpec,
    ablation_label,
    cast_value,
    choice_folder,
    chosen_label,
    eval_folder,
    method_variant,
    run_folder,
    shield_label,
    spec_file,
)
from magrid.io import atomic_write_text, stop_with_parent, unless_orphaned
from magrid.runs.rundir import RunDir
from magrid.runs.teacher import check_teacher
from magrid.runs.trainer import Trainer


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
    # trained runs: how they act (checkpoint, shield K, ...; None: the run's own); references ignore it
    policy: PolicyOptions = field(default_factory=PolicyOptions)
    acting: str | None = None  # the magrid choose folder whose choice ``policy`` is (results.json says)


def plan(spec: ExperimentSpec, folder: Path) -> tuple[list[TrainJob], list[EvalJob]]:
    """The training and evaluation jobs of ``spec`` in ``folder``, with validated configurations."""
    for label in spec.methods:
        method_variant(label, spec.teacher)  # a bad method or variant: one line, before any folder is made
    # the thread count is part of each run's result: the spec's, else the preset's, never the machine's
    threads = spec.threads
    # (label, method, the variant's overrides, the ablated value): a variant's settings go under the
    # user's --set (which wins over them), the ablated value over both
    variants: list[tuple[str, str, dict[str, Any], dict[str, Any]]] = []
    if spec.kind == "compare":
        variants = [(label, *method_variant(label, spec.teacher), {}) for label in spec.methods]
    else:
        if not spec.param or not spec.values:
            raise MagridInputError("ablate needs --param and --values")
        method = spec.methods[0]
        variants = [
            (ablation_label(method, spec.param, v), method, {}, {spec.param: cast_value(v)})
            for v in spec.values
        ]
    train_jobs, eval_jobs = [], []
    trained_safe_mode = _trained_safe_mode(folder)
    for label, method, variant, ablated in variants:
        for seed in range(spec.seeds):
            base = train_config(
                grid=spec.grid, method=method, steps=spec.steps, seed=seed, preset=spec.preset,
                danger_rho=spec.danger_rho, threads=threads,
            ).model_dump(mode="json")  # fmt: skip
            if spec.gate is not None:  # the runs' own gate: best.pt's choice, and how they are evaluated
                base["eval"]["gate"] = spec.gate
            config = apply_overrides(base, variant, PARAM_ALIASES)
            config = apply_overrides(config, spec.overrides, PARAM_ALIASES)
            config = apply_overrides(config, ablated, PARAM_ALIASES)
            if config.get("safe_reconnect") is None and trained_safe_mode is not None:
                config["safe_reconnect"] = trained_safe_mode  # a resumed experiment stays one safe mode
            checked = validated(TrainConfig, config, f"{label} seed {seed}")
            run_dir = run_folder(folder, label, seed)
            if not RunDir(run_dir).last.exists():  # a started run has its teacher's data in its checkpoint
                for teacher in checked.teacher.folders:
                    check_teacher(teacher, checked)  # a bad --teacher folder: one line, before any folder
            train_jobs.append(TrainJob(label, seed, config, str(run_dir)))
            for k in spec.shields:
                out = eval_folder(folder, shield_label(label, k), seed)
                eval_jobs.append(
                    EvalJob(
                        shield_label(label, k),
                        str(run_dir),
                        spec.grid,
                        spec.episodes,
                        spec.eval_seed,
                        str(out),
                        spec.eval_max_steps,
                        policy=PolicyOptions(
                            **{
                                **{name: getattr(spec, name) for name in ActingOptions.model_fields},
                                # a run without the forecast has nothing to act on: it acts as it is
                                "act_forecast": spec.act_forecast if config["sac"]["forecast"] else None,
                                "shield": k,
                                # the shield's options reach its shielded evaluations only
                                **{name: getattr(spec, name) if k else None for name in SHIELD_OPTIONS},
                            }
                        ),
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
                    str(eval_folder(folder, ref)),
                    spec.eval_max_steps,
                    reference=True,
                )
            )
    return train_jobs, eval_jobs


def choice_specs(spec: ExperimentSpec, train_jobs: list[TrainJob]) -> dict[str, ChoiceSpec]:
    """Per trained label, the ``magrid choose`` of its runs (``spec.choose``, validated: a bad option or
    value is one line before any folder is made): the compare's acting options as the base, pure
    (shield 0) unless the shield is among the options tried, on the grid's training episodes."""
    if not spec.choose:
        return {}
    if spec.kind != "compare":
        raise MagridInputError("--choose: compare only (an ablation's rows are its values)")
    by_label: dict[str, list[TrainJob]] = {}
    for job in train_jobs:
        by_label.setdefault(job.label, []).append(job)
    specs = {}
    for label, jobs in by_label.items():
        base = {name: getattr(spec, name) for name in ActingOptions.model_fields}
        # runs without the forecast have nothing to act on: they act as they are (as in plan)
        base["act_forecast"] = spec.act_forecast if jobs[0].config["sac"]["forecast"] else None
        data = {
            **base,
            "shield": 0,
            "grid": spec.grid,
            "agents": [job.run_dir for job in jobs],
            "tries": spec.choose,
            "episodes": spec.choose_episodes,
            "screen": spec.choose_screen,
            "rule": spec.choose_rule,
            "workers": spec.workers,
            "max_steps": spec.eval_max_steps,
            "augment": None if spec.choose_augment is None else spec.choose_augment.model_dump(),
        }
        specs[label] = validated(ChoiceSpec, data, f"--choose ({label})")
        candidates(specs[label])
    return specs


# -- the jobs (top-level functions: they run in other processes) -------------------------------------
def run_train_job(job: TrainJob) -> str:
    run_dir = Path(job.run_dir)
    if (run_dir / DONE).exists():
        return "cached"
    config = TrainConfig.model_validate(job.config)
    resume = RunDir(run_dir).last.exists()
    trainer = Trainer(config, run_dir, resume=resume)
    try:
        row = trainer.run()
    finally:
        trainer.close()  # the training and the evaluation-during-training environments
    atomic_write_text(run_dir / DONE, json.dumps(row, default=float))
    return "resumed" if resume else "trained"


def run_eval_job(job: EvalJob) -> str:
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
            acting=job.acting,
            **job.policy.model_dump(),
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

    # a worker whose parent is killed stops (a run checkpoints) instead of training on unseen
    with ProcessPoolExecutor(
        workers, mp_context=mp.get_context("spawn"), initializer=stop_with_parent, initargs=(os.getpid(),)
    ) as pool:
        futures = {pool.submit(unless_orphaned, fn, job): job for job in jobs}
        from concurrent.futures import as_completed

        for future in as_completed(futures):
            status = future.result()
            if done:
                done(futures[future], status)


def _trained_safe_mode(folder: Path) -> bool | None:
    """Whether the runs an experiment folder already holds trained reconnecting lines out of danger
    (None: no run yet, or runs that differ).

    A run's safe mode is its grid's unless set (``TrainConfig.safe_reconnect``), and an unknown
    network's is decided in its cache, so the seeds a resumed experiment adds could otherwise train
    with another one than the seeds before them (runs from before the option trained reconnecting).
    """
    seen = {
        RunDir(path.parent).config().trained_reconnecting()
        for path in sorted(folder.glob("runs/*/seed-*/config.yaml"))
    }
    return seen.pop() if len(seen) == 1 else None


def run_experiment(
    spec: ExperimentSpec,
    folder: str | Path,
    ray_address: str | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> Path:
    """Train and evaluate every job of ``spec`` in ``folder`` (resuming), then write the tables."""
    folder = Path(folder)
    existing = spec_file(folder)
    if existing.exists():
        previous = validated(ExperimentSpec, load_yaml(existing), str(existing))  # corrupt: one line
        before, now = previous.model_dump(exclude={"workers"}), spec.model_dump(exclude={"workers"})
        if before != now:
            keys = ", ".join(sorted(k for k in now if before.get(k) != now[k]))
            raise MagridInputError(
                f"{folder}: holds another experiment ({keys} differ from its experiment.yaml); use a new "
                "--out"
            )
    train_jobs, eval_jobs = plan(spec, folder)  # bad input: one line, before the folder exists
    choices = choice_specs(spec, train_jobs)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(existing, yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=False))
    total = len(train_jobs) + len(eval_jobs) + len(choices) + (len(train_jobs) if choices else 0)
    count = 0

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
    # then each label's acting options chosen on training episodes, and its runs held out as chosen
    chosen_jobs = []
    for label, choice_spec in choices.items():
        choice = choose(choice_spec, choice_folder(folder, label))
        count += 1
        if progress:
            progress(f"{label} acting chosen on training episodes: {choice['chosen_label']}", count, total)
        policy = PolicyOptions(**choice["chosen"])
        for job in (job for job in train_jobs if job.label == label):
            chosen_jobs.append(
                EvalJob(
                    chosen_label(label),
                    job.run_dir,
                    spec.grid,
                    spec.episodes,
                    spec.eval_seed,
                    str(eval_folder(folder, chosen_label(label), job.seed)),
                    spec.eval_max_steps,
                    policy=policy,
                    acting=str(choice_folder(folder, label)),
                )
            )
    execute(chosen_jobs, run_eval_job, spec.workers, ray_address, done)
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
