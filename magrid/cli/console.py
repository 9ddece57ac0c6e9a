"""Terminal output that stays readable in a pipe, a file or a CI log: tables as markdown when
stdout is not a terminal, progress as plain lines on stderr.
"""

from __future__ import annotations

import sys
from typing import Any


def plain(cell: Any) -> str:
    """A table cell as plain text (rich markup such as ``[b]mean[/b]`` removed)."""
    from rich.errors import MarkupError
    from rich.text import Text

    if isinstance(cell, Text):
        return cell.plain
    try:
        return Text.from_markup(str(cell)).plain
    except MarkupError:
        return str(cell)


def table_markdown(table: Any) -> str:
    """A rich ``Table`` as a markdown table: what is printed when stdout is not a terminal.

    rich sizes tables to the terminal, and to 80 columns without one, so a piped or logged table had
    its cells cut ("ie…") or folded over lines ("do-not/hing").  Markdown has no width: it reads in a
    file, a CI log or a pager, and renders on GitHub.  (rich keeps each column's cells in
    ``Column._cells``; there is no public accessor.)
    """
    headers = [plain(c.header) for c in table.columns]
    lines = [f"{plain(table.title)}", ""] if table.title else []
    lines.append("| " + " | ".join(headers) + " |")
    lines.append("|" + "|".join("---" for _ in headers) + "|")
    for row in zip(*(c._cells for c in table.columns), strict=True):
        lines.append("| " + " | ".join(plain(c).replace("|", "\\|") for c in row) + " |")
    return "\n".join(lines)


def print_table(table: Any) -> None:
    """A rich table on a terminal, a markdown table when stdout is a pipe or a file."""
    if sys.stdout.isatty():
        from rich.console import Console

        Console().print(table)
    else:
        print(table_markdown(table), flush=True)


def fit_line(text: str, console: Any, reserved: int) -> str:
    """``text`` cut to what is left of the console's width after ``reserved`` columns (a progress line
    that is wider than the terminal is cropped by rich, losing its end)."""
    room = max(12, console.width - reserved)
    return text if len(text) <= room else text[: room - 1] + "…"


def say(text: str) -> None:
    """One progress line on stderr, unwrapped, for logs (stderr is not a terminal: no live bar)."""
    print(text, file=sys.stderr, flush=True)
