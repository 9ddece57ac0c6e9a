"""One error type for bad user input.

The CLI turns a :class:`MagridInputError` into a single line naming the input and what would be
valid, and exit code 2; library users catch it like any ``ValueError``.
"""

from __future__ import annotations


class MagridInputError(ValueError):
    """A user-supplied value (grid name, path, count, file) is not valid.

    The message must name the input and say what would be valid, in one line.
    """
