"""The ``magrid`` command: one module per command group, each a thin call into the library layers."""

from magrid.cli.app import build_parser, main

__all__ = ["build_parser", "main"]
