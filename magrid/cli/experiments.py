"""``magrid compare``, ``magrid ablate`` and ``magrid report``: experiment folders."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, get_args

from magrid.cli.console import fit_line, say
from magrid.cli.flags import (
    SPLIT_HELP,
    acting_options,
    add_acting_flags,
    field_help,
    integer,
    nonnegative_int,
    number_list,
    overrides,
    positive_int,
    resolve_env,
    set_flag,
    teacher_path,
)
from magrid.config import METHODS
from magrid.errors import MagridInputError


def add_compare_ablate(sub: Any) -> None:
    from magrid.config import ChoiceSpec

    for name, helptext in (
        ("compare", "train and evaluate methods over seeds; the paper's tables and training curves"),
        ("ablate", "train and evaluate one method over values of a parameter (r_thr, f, N_LLM, K, or a.b.c)"),
    ):
        ex = sub.add_parser(name, help=helptext)
        ex.add_argument("--env", default="ieee36", help="grid name or Grid2Op dataset path")
        ex.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)
        if name == "compare":
            ex.add_argument(
                "--methods",
                default="sac,pgrl,ace,ace-safety,ours",
                help="comma-separated methods, each optionally <method>+<variant> (configs/variants.yaml)",
            )
            ex.add_argument("--references", default="do-nothing,greedy", help="comma-separated, or ''")
            ex.add_argument(
                "--teacher",
                nargs="+",
                default=None,
                metavar="DIR",
                help="teacher data (magrid teach) for the <method>+teacher variants; several folders are "
                "pooled (aggregated DAgger)",
            )
            ex.add_argument(
                "--shields",
                default="0",
                help="the simulation shield's K each run is evaluated with, comma-separated (0: pure policy)",
            )
            add_acting_flags(ex)
            ex.add_argument(
                "--choose",
                action="append",
                default=[],
                metavar="OPTION=V1,V2",
                help="also hold out each method's runs acting as their training episodes choose among "
                "these values (magrid choose; repeatable, every combination a candidate): the rows "
                "<method>+chosen",
            )
            ex.add_argument(
                "--choose-episodes",
                type=positive_int("--choose-episodes"),
                default=None,
                help="--choose: " + field_help(ChoiceSpec, "episodes"),
            )
            ex.add_argument(
                "--choose-screen",
                type=positive_int("--choose-screen"),
                default=None,
                metavar="M",
                help="--choose: " + field_help(ChoiceSpec, "screen"),
            )
            ex.add_argument(
                "--choose-rule",
                choices=list(get_args(ChoiceSpec.model_fields["rule"].annotation)),
                default=None,
                help="--choose: " + field_help(ChoiceSpec, "rule"),
            )
            ex.add_argument(
                "--choose-augment",
                default=None,
                metavar="YAML",
                help="perturb the --choose training episodes as training augmentation does, e.g. "
                "'{scale_jitter: 0.1, noise: 0.02, offset_jitter: 72}' (docs/grids.md)",
            )
        else:
            ex.add_argument("--method", default="ours", choices=list(METHODS))
            ex.add_argument("--param", required=True, help="r_thr, f, N_LLM, K, or a dotted config path")
            ex.add_argument("--values", required=True, help="comma-separated values, e.g. 0.1,0.3,0.5,0.7")
        ex.add_argument("--seeds", type=positive_int("--seeds"), default=3, help="training seeds 0..n-1")
        ex.add_argument("--steps", type=positive_int("--steps"), default=10_000, help="grid steps per run")
        ex.add_argument(
            "--episodes", type=positive_int("--episodes"), default=9, help="held-out episodes per evaluation"
        )
        ex.add_argument("--preset", default="cpu")
        ex.add_argument("--danger-rho", type=float, default=None)
        ex.add_argument(
            "--checkpoint",
            choices=["last", "best"],
            default="last",
            help="the checkpoint each trained run is evaluated with: last.pt, or best.pt (the best "
            "evaluation during training; on training windows unless eval.split=eval)",
        )
        set_flag(ex, "refine.every=25")
        ex.add_argument(
            "--workers", type=positive_int("--workers"), default=1, help="parallel jobs (local pool)"
        )
        ex.add_argument(
            "--ray",
            nargs="?",
            const="",
            default=None,
            metavar="ADDRESS",
            help="run the jobs on Ray (no ADDRESS: local)",
        )
        ex.add_argument("--out", default=None, help="experiment folder (default experiments/<kind>-<grid>)")
        ex.add_argument("--json", action="store_true", help="print results.json instead of the tables")


def add_report(sub: Any) -> None:
    rp = sub.add_parser("report", help="one markdown report with PNGs of an experiment folder")
    rp.add_argument("experiment", help="folder written by magrid compare / ablate")


def cmd_experiment(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from magrid.config import validated
    from magrid.experiments.runner import run_experiment
    from magrid.experiments.spec import ExperimentSpec

    resolve_env(args.env, args.split)
    data: dict[str, Any] = {
        "kind": args.command,
        "grid": args.env,
        "seeds": args.seeds,
        "steps": args.steps,
        "episodes": args.episodes,
        "preset": args.preset,
        "danger_rho": args.danger_rho,
        "overrides": overrides(args.set),
        "workers": args.workers,
        "checkpoint": args.checkpoint,
    }
    if args.command == "compare":
        data["methods"] = [m for m in args.methods.split(",") if m]
        data["references"] = [r for r in args.references.split(",") if r]
        data["shields"] = [nonnegative_int("--shields")(k) for k in args.shields.split(",") if k.strip()]
        data["teacher"] = teacher_path(args.teacher)
        data.update(acting_options(args))
        data["choose"] = tried_values(args.choose, "--choose")
        if args.choose_episodes is not None:
            data["choose_episodes"] = args.choose_episodes
        if args.choose_screen is not None:
            data["choose_screen"] = args.choose_screen
        if args.choose_rule is not None:
            data["choose_rule"] = args.choose_rule
        if args.choose_augment is not None:
            data["choose_augment"] = {
                "enabled": True,
                **yaml_mapping("--choose-augment", args.choose_augment),
            }
    else:
        data.update(methods=[args.method], param=args.param, values=number_list("--values", args.values))
    spec = validated(ExperimentSpec, data, f"magrid {args.command}")
    out = args.out or f"experiments/{args.command}-{Path(args.env).name}"
    from magrid.io import check_output_dir

    check_output_dir(out, "--out")  # before the first job: a bad folder would lose every run
    console = Console(stderr=True)
    columns = [
        TextColumn("{task.description}"),
        BarColumn(bar_width=20),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    ]
    live = console.is_terminal  # in a log: the job lines alone, no bar redrawn
    with Progress(*columns, console=console, disable=not live) as progress:
        task = progress.add_task("jobs", total=None)

        def show(text: str, done: int, total: int) -> None:
            progress.update(task, completed=done, total=total, description=fit_line(text, console, 40))
            if live:
                progress.console.print(f"  {text}", highlight=False, overflow="ignore", crop=False)
            else:
                say(f"  [{done}/{total}] {text}")

        try:
            folder = run_experiment(spec, out, args.ray, show)
        except KeyboardInterrupt:
            say(f"interrupted: finished jobs are kept; rerun the same command to resume ({out})")
            return 130
    from magrid.experiments.report import write_report

    report = write_report(folder)
    if args.json:
        from magrid.experiments.spec import results

        print(json.dumps(results(folder), indent=2))
    elif spec.kind == "compare":
        print((folder / "tables.md").read_text())
    else:
        print(next(folder.glob("ablation_*.md")).read_text())
    print(f"report: {report}", file=sys.stderr if args.json else sys.stdout)  # stdout stays JSON
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from magrid.experiments.report import write_report
    from magrid.experiments.spec import load_spec

    load_spec(args.experiment)
    print(f"report: {write_report(args.experiment)}")
    return 0


def add_choose(sub: Any) -> None:
    from magrid.config import ChoiceSpec, PolicyOptions

    ch = sub.add_parser(
        "choose",
        help="choose how trained runs act (acting options) on training episodes, beside doing nothing",
    )
    ch.add_argument("--env", required=True, help="grid name or Grid2Op dataset path")
    ch.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)
    ch.add_argument(
        "--agent", required=True, help="trained run folders, comma-separated (e.g. a method's seeds)"
    )
    ch.add_argument(
        "--try",
        dest="tries",
        action="append",
        default=[],
        metavar="OPTION=V1,V2",
        help="values of an acting option to try (repeatable; every combination is a candidate, the base "
        "setting first: the runs' own, or --set's), e.g. --try act_rho=0.85,0.95 --try gate=reward,actor; "
        f"options: {', '.join(PolicyOptions.model_fields)}",
    )
    ch.add_argument(
        "--episodes",
        type=positive_int("--episodes"),
        default=None,
        help=field_help(ChoiceSpec, "episodes"),
    )
    ch.add_argument(
        "--screen",
        type=positive_int("--screen"),
        default=None,
        metavar="M",
        help=field_help(ChoiceSpec, "screen"),
    )
    ch.add_argument("--seed", type=integer("--seed"), default=None, help=field_help(ChoiceSpec, "seed"))
    ch.add_argument("--workers", type=positive_int("--workers"), default=None, help="parallel processes")
    ch.add_argument(
        "--max-steps", type=positive_int("--max-steps"), default=None, help="cut every episode (quick looks)"
    )
    ch.add_argument(
        "--rule",
        choices=list(get_args(ChoiceSpec.model_fields["rule"].annotation)),
        default=None,
        help=field_help(ChoiceSpec, "rule"),
    )
    set_flag(ch, "safe_reconnect=false")
    ch.add_argument("--out", required=True, help="folder for the choice (resumes with the same command)")


def tried_values(items: list[str], flag: str = "--try") -> dict[str, list[Any]]:
    """``--try OPTION=V1,V2`` -> option -> values, each value read as YAML (null, true, 0.95, actor)."""
    import yaml

    tries: dict[str, list[Any]] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name or not text.strip():
            raise MagridInputError(f"{flag} {item}: give OPTION=V1,V2, e.g. {flag} act_rho=0.85,0.95")
        if name.strip() in tries:
            raise MagridInputError(
                f"{flag} {item}: {name.strip()} is tried twice; give its values once, comma-separated"
            )
        try:
            tries[name.strip()] = [yaml.safe_load(v) for v in text.split(",") if v.strip()]
        except yaml.YAMLError:
            raise MagridInputError(f"{flag} {item}: not YAML values (quote strings)") from None
    return tries


def yaml_mapping(flag: str, text: str) -> dict[str, Any]:
    """A flag's YAML mapping (``{noise: 0.02}``), or one line saying what to give."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = None
    if not isinstance(value, dict):
        raise MagridInputError(
            f"{flag} {text}: give a YAML mapping, e.g. '{{noise: 0.02, offset_jitter: 72}}'"
        )
    return value


def cmd_choose(args: argparse.Namespace) -> int:
    from magrid.config import ChoiceSpec, apply_overrides, validated
    from magrid.experiments.choose import check_choice, choose, option_text, paired_lead

    resolve_env(args.env, args.split)
    given = {
        "episodes": args.episodes,
        "screen": args.screen,
        "seed": args.seed,
        "workers": args.workers,
        "max_steps": args.max_steps,
        "rule": args.rule,
    }
    data = {
        "grid": args.env,
        "agents": [a.strip() for a in args.agent.split(",") if a.strip()],
        "tries": tried_values(args.tries),
        "split": None if args.split is None else str(Path(args.split).resolve()),
        **{k: v for k, v in given.items() if v is not None},
    }
    data = apply_overrides(data, overrides(args.set))
    spec = validated(ChoiceSpec, data, "magrid choose")
    count = 0

    def episode(result: Any) -> None:
        nonlocal count
        count += 1
        if count % 10 == 0:
            say(f"  {count} episodes played")

    def candidate(label: str, row: dict[str, Any]) -> None:
        say(
            f"{label}: survival {row['survival_steps']:.1f} ± {row['survival_std']:.1f}, SafetyCost "
            f"{row['safety_cost']:.3f}; of {row['run_episodes']} run-episodes "
            f"{row['run_episodes_shorter_than_do_nothing']} shorter and "
            f"{row['run_episodes_longer_than_do_nothing']} longer than doing nothing"
            + (
                ""
                if row["label"] == plan[0][0]
                else "; paired lead over the base: " + paired_lead(row["versus_base"])
            )
        )

    plan = check_choice(spec, Path(args.out))  # one line on bad input, before anything is played
    say(
        f"choosing among {len(plan)} settings on {spec.episodes} training episodes of {args.env}"
        + (f" (of {spec.screen} doing nothing plays first, where it survives least)" if spec.screen else "")
        + ", for "
        f"{len(spec.agents)} run{'s' if len(spec.agents) > 1 else ''}, beside doing nothing"
    )
    try:
        choice = choose(spec, args.out, on_episode=episode, on_candidate=candidate)
    except KeyboardInterrupt:
        say(f"interrupted: finished candidates are kept; rerun the same command to resume ({args.out})")
        return 130
    print((Path(args.out) / "choice.md").read_text())  # with a line where nothing outlives doing nothing
    options = " ".join(f"--set {k}={option_text(v)}" for k, v in choice["chosen"].items()) or "none set"
    print(f"chosen: {choice['chosen_label']} ({options}); held out: magrid evaluate --acting {args.out} ...")
    return 0
