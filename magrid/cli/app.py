"""The ``magrid`` command.  Each sub-command is a thin call into the library layers; the commands
live one group per module (grids, evaluate, train, inspect, experiments), their shared flags in
:mod:`magrid.cli.flags` and terminal output in :mod:`magrid.cli.console`.  The CLI is the one layer
that imports lazily (inside the commands), so that ``magrid --help`` stays fast.

Bad input never shows a traceback: it prints one line naming the input and what would be valid, and
exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from magrid.cli import evaluate, experiments, grids, inspect, train
from magrid.cli.flags import Parser
from magrid.errors import MagridInputError


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="magrid", description="Safe, LLM-guided multi-agent topology control on Grid2Op.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    grids.add_envs(sub)
    evaluate.add_evaluate(sub)
    train.add_train(sub)
    inspect.add_inspect_policy(sub)
    inspect.add_inspect(sub)
    experiments.add_compare_ablate(sub)
    train.add_teach(sub)
    evaluate.add_export(sub)
    experiments.add_report(sub)
    experiments.add_choose(sub)
    grids.add_actions(sub)
    grids.add_calibrate(sub)
    return parser


COMMANDS = {
    "envs": grids.cmd_envs,
    "teach": train.cmd_teach,
    "actions": grids.cmd_actions,
    "calibrate": grids.cmd_calibrate,
    "compare": experiments.cmd_experiment,
    "ablate": experiments.cmd_experiment,
    "report": experiments.cmd_report,
    "choose": experiments.cmd_choose,
    "export": evaluate.cmd_export,
    "inspect": inspect.cmd_inspect,
    "evaluate": evaluate.cmd_evaluate,
    "train": train.cmd_train,
    "inspect-policy": inspect.cmd_inspect_policy,
}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except MagridInputError as error:
        print(f"magrid: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("magrid: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
