"""Flags shared by the commands, and their one-line errors: argparse with one-line messages,
number types that name the flag, ``--set PATH=VALUE`` overrides, ``--env`` / ``--split`` resolution.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Literal, NoReturn, get_args, get_origin

from magrid.errors import MagridInputError


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (argparse prints the usage block first)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def positive_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} {text!r}: not an integer") from None
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{name} {value}: must be a positive integer")
        return value

    return parse


def checkpoint_flag(parser: argparse.ArgumentParser, default: str | None = "last") -> None:
    """``--checkpoint last|best``: which of a trained run's checkpoints is loaded (RunDir.checkpoint).
    ``default`` None where another source may set it (``magrid evaluate --acting``): the typed
    config's default, last, applies after that source."""
    parser.add_argument(
        "--checkpoint",
        choices=["last", "best"],
        default=default,
        help="trained runs: checkpoints/last.pt, or best.pt (the best evaluation during training; "
        + ("default last)" if default else "default last, or the --acting choice's)"),
    )


def nonnegative_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise MagridInputError(f"{name} {text}: not an integer; give a count >= 0") from None
        if value < 0:
            raise MagridInputError(f"{name} {text}: must be >= 0")
        return value

    return parse


def yes_no(name: str):
    """A switch given as true or false (as ``--set`` writes booleans)."""

    def parse(text: str) -> bool:
        if text.lower() not in ("true", "false"):
            raise argparse.ArgumentTypeError(f"{name} {text!r}: give true or false")
        return text.lower() == "true"

    return parse


def share(name: str):
    """A share in [0, 1]."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} {text!r}: not a number; give a share in [0, 1]"
            ) from None
        if not 0.0 <= value <= 1.0:
            raise argparse.ArgumentTypeError(f"{name} {value}: give a share in [0, 1]")
        return value

    return parse


def integer(name: str):
    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} {text!r}: not an integer") from None

    return parse


SPLIT_HELP = (
    "dataset paths: YAML of chronic names, 'eval: [...]' and optionally 'train: [...]' "
    "(default: chronics sorted, the last fifth evaluates; docs/grids.md)"
)


def build_flags(parser: argparse.ArgumentParser) -> None:
    """Flags of an action-set build; unset ones take ``dataset_builds`` of configs/grids.yaml."""
    from magrid.config import DatasetBuildConfig, dataset_build_defaults

    def helped(name: str) -> str:
        return field_help(DatasetBuildConfig, name, dataset_build_defaults())

    parser.add_argument("--states", type=positive_int("--states"), default=None, help=helped("states"))
    parser.add_argument(
        "--keep-all-below",
        type=positive_int("--keep-all-below"),
        default=None,
        help=helped("keep_all_below"),
    )
    parser.add_argument(
        "--max-configs",
        type=positive_int("--max-configs"),
        default=None,
        help=helped("max_configs"),
    )
    parser.add_argument("--workers", type=positive_int("--workers"), default=None, help=helped("workers"))
    parser.add_argument("--chronics", type=positive_int("--chronics"), default=None, help=helped("chronics"))
    parser.add_argument("--seeds", type=positive_int("--seeds"), default=None, help=helped("seeds"))


def resolve_env(env: str, split: str | None = None) -> Any:
    """``--env`` (and ``--split``) resolved, failing fast with one line on bad input.

    A split file is handed on through ``$MAGRID_SPLIT``, so that every later resolution of the same
    path, in this process and in the workers it spawns, uses the same episodes.
    """
    import os

    from magrid.config import known_grids
    from magrid.grid.datasets import SPLIT_ENV, resolve_grid

    if split is not None:
        if env in known_grids():
            raise MagridInputError(
                f"--split {split}: only for a dataset path; the named grid {env} has its splits in "
                "configs/grids.yaml"
            )
        if not Path(split).is_file():
            raise MagridInputError(
                f"--split {split}: no such file (a YAML of chronic names, see docs/grids.md)"
            )
        os.environ[SPLIT_ENV] = str(Path(split).resolve())
    return resolve_grid(env)


def build_settings(args: argparse.Namespace) -> Any:
    from magrid.config import DatasetBuildConfig, dataset_build_defaults, validated

    given = {
        k: getattr(args, k, None)
        for k in (
            "states",
            "keep_all_below",
            "max_configs",
            "workers",
            "chronics",
            "seeds",
            "target",
            "reconnect_episodes",
        )
    }
    data = {**dataset_build_defaults().model_dump(), **{k: v for k, v in given.items() if v is not None}}
    return validated(DatasetBuildConfig, data, f"magrid {args.command}")


def unresolved(args: argparse.Namespace) -> Any:
    """The grid of ``--env`` without a first-use build: the explicit build commands make it themselves."""
    from magrid.config import known_grids
    from magrid.grid.datasets import resolve_unbuilt

    if args.split is not None and (args.env in known_grids() or not Path(args.split).is_file()):
        resolve_env(args.env, args.split)  # the one-line error of a misplaced or missing --split
    return resolve_unbuilt(args.env, args.split)


def number_list(flag: str, text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise MagridInputError(f"{flag} {text}: give comma-separated numbers, e.g. 0.1,0.3,0.5") from None


def overrides(items: list[str]) -> dict[str, Any]:
    import yaml

    out = {}
    for item in items:
        path, sep, value = item.partition("=")
        if not sep or not path:
            raise MagridInputError(f"--set {item}: give PATH=VALUE, e.g. refine.every=25")
        try:
            out[path] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise MagridInputError(f"--set {item}: {value!r} is not a YAML value (quote strings)") from None
    return out


def section(**values: Any) -> dict[str, Any] | None:
    """The flags that were given, as a config section (None when none was)."""
    given = {k: v for k, v in values.items() if v is not None}
    return given or None


def acting_flags() -> list[str]:
    """Every :class:`magrid.config.ActingOptions` field but ``checkpoint`` (its own flag, beside
    ``--seeds`` and the rest): a field added there gets its flag here."""
    from magrid.config import ActingOptions

    return [name for name in ActingOptions.model_fields if name != "checkpoint"]


def add_acting_flags(parser: argparse.ArgumentParser) -> None:
    """``--act-rho``, ``--gate``, ``--shield-*``: how trained runs act in the evaluations, each flag's
    type, range and help from :class:`magrid.config.ActingOptions` (validated there, one line)."""
    from magrid.config import ActingOptions

    for name in acting_flags():
        field = ActingOptions.model_fields[name]
        flag = "--" + name.replace("_", "-")
        help_text = (field.description or name).replace("%", "%%")  # argparse formats help
        options = (field.annotation, *get_args(field.annotation))  # Literal[...] or Literal[...] | None
        literal = next((a for a in options if get_origin(a) is Literal), None)
        if literal is not None:  # the gate, the shield's choice: one of their values
            parser.add_argument(flag, choices=list(get_args(literal)), default=field.default, help=help_text)
        elif bool in options:  # a switch, or a switch whose None default means the run's own
            parser.add_argument(
                flag, type=yes_no(flag), default=field.default, metavar="{true,false}", help=help_text
            )
        else:
            kind = nonnegative_int(flag) if int in get_args(field.annotation) else float
            parser.add_argument(flag, type=kind, default=field.default, help=help_text)


def acting_options(args: argparse.Namespace) -> dict[str, Any]:
    """The values of :func:`add_acting_flags`' flags, by their ``ActingOptions`` names."""
    return {name: getattr(args, name) for name in acting_flags()}


def teacher_path(folders: list[str] | None) -> str | list[str] | None:
    """``--teacher DIR [DIR ...]`` as ``teacher.path``: one folder as a string (as runs recorded it
    before several were allowed), several as a list."""
    if not folders:
        return None
    return folders[0] if len(folders) == 1 else list(folders)


def set_flag(parser: argparse.ArgumentParser, example: str) -> None:
    """``--set PATH=VALUE`` (repeatable): any field of the command's typed config, by its dotted path."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help=f"override a config value by its dotted path, e.g. --set {example} (repeatable)",
    )


def with_overrides(model: Any, config: Any, items: list[str], aliases: dict[str, str] | None = None) -> Any:
    """``config`` (a ``model`` instance) with the ``--set`` items applied, validated again."""
    from magrid.config import apply_overrides, validated

    if not items:
        return config
    merged = apply_overrides(config.model_dump(mode="json"), overrides(items), aliases)
    return validated(model, merged, "--set")


def field_help(model: Any, name: str, defaults: Any = None) -> str:
    """A flag's help from the typed config it sets: the field's description and its default (from
    ``defaults``, e.g. the YAML-loaded settings, else the model's own), so no default is written twice."""
    field = model.model_fields[name]
    value = getattr(defaults, name) if defaults is not None else field.default
    return f"{field.description or name} (default {value})".replace("%", "%%")  # argparse formats help
