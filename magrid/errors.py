"""One error type for bad user input.

The CLI turns a :class:`MagridInputError` into a single line naming the input and what would be
valid, and exit code 2; library users catch it like any ``ValueError``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path


class MagridInputError(ValueError):
    """A user-supplied value (grid name, path, count, file) is not valid.

    The message must name the input and say what would be valid, in one line.
    """


def run_script(main: Callable[[], object]) -> None:
    """Run a script's ``main`` (``scripts/``) as ``magrid`` runs a command: bad input prints one line,
    ``<script>: error: ...``, and exits 2; Ctrl-C exits 130 without a traceback."""
    prog = Path(sys.argv[0]).name
    try:
        main()
    except MagridInputError as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
