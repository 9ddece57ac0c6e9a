"""LLM answer -> ``{line_id: new_bus_id}``, and the grammar that constrained decoding follows.

:func:`parse_answer` never raises: whatever the model (or a hostile server) sends -- nothing, bytes
that are not UTF-8, megabytes, prose with instructions injected, ids out of range -- it returns a
:class:`ParsedAnswer` whose ``reason`` says what was wrong.  Only the text inside the braces after
the *last* ``proposed LINE changes:`` marker is read (else the last brace pair holding ``id : bus``
pairs), so instructions written anywhere else in the answer have no effect; a change is at most an
integer pair, checked against the grid.

:class:`AnswerGrammar` describes the canonical answer ``{L : B, L : B}`` (``L`` one of the lines valid
in this state, ``B`` 0 or 1, each line once, at most ``max_changes`` pairs) as a prefix test, which the
in-process backend uses to mask the tokens that would leave it (see :mod:`magrid.llm.backends`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

MAX_ANSWER_CHARS = 20_000
MARKER = re.compile(r"proposed\s+line\s+changes\s*:?", re.IGNORECASE)
PAIR = re.compile(r"""["']?(-?\d+)["']?\s*:\s*["']?(-?\d+)["']?""")
BRACES = re.compile(r"\{([^{}]*)\}")


@dataclass
class ParsedAnswer:
    changes: dict[int, int] = field(default_factory=dict)
    dropped: dict[int, str] = field(default_factory=dict)  # line -> why its change was dropped
    reason: str = ""  # why the answer as a whole gave nothing ("" when it parsed)
    found_marker: bool = False

    @property
    def parsed(self) -> bool:
        return not self.reason


def decode_answer(raw: str | bytes | None) -> tuple[str, str]:
    """(text, reason): the answer as text, or why it cannot be read."""
    if raw is None:
        return "", "empty answer"
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError as error:
            return "", f"answer is not UTF-8 ({error.reason} at byte {error.start})"
    if not raw.strip():
        return "", "empty answer"
    if len(raw) > MAX_ANSWER_CHARS:
        return "", f"answer of {len(raw)} characters is over the {MAX_ANSWER_CHARS} limit"
    return raw, ""


def parse_answer(
    raw: str | bytes | None,
    n_line: int,
    allowed_lines: Iterable[int] | None = None,
    max_changes: int = 4,
) -> ParsedAnswer:
    """Read the proposed changes of an answer; ``allowed_lines`` (if given) limits which lines count."""
    text, reason = decode_answer(raw)
    if reason:
        return ParsedAnswer(reason=reason)
    markers = list(MARKER.finditer(text))
    body = None
    if markers:
        after = text[markers[-1].end() :]
        match = BRACES.search(after)
        body = match.group(1) if match else None
    if body is None:  # no marker (or none followed by braces): the last brace pair with pairs in it
        bodies = [m.group(1) for m in BRACES.finditer(text) if PAIR.search(m.group(1))]
        body = bodies[-1] if bodies else None
    answer = ParsedAnswer(found_marker=bool(markers))
    if body is None:
        answer.reason = "no {line_id : new_bus_id} changes found in the answer"
        return answer
    pairs = [(int(a), int(b)) for a, b in PAIR.findall(body)]
    if not pairs:
        if body.strip():
            answer.reason = f"could not read {{{body.strip()[:60]}}} as line_id : new_bus_id pairs"
        return answer  # "{}" is a valid answer: change nothing
    allowed = set(allowed_lines) if allowed_lines is not None else None
    for line, bus in pairs:
        if not 0 <= line < n_line:
            answer.dropped[line] = f"line {line} does not exist (0..{n_line - 1})"
        elif bus not in (0, 1):
            answer.dropped[line] = f"bus {bus} for line {line} is not 0 or 1"
        elif allowed is not None and line not in allowed:
            answer.dropped[line] = (
                f"line {line} is not one the prompt allows (cooling or not at a crucial sub)"
            )
        else:
            answer.changes[line] = bus
    if len(answer.changes) > max_changes:
        answer.reason = f"{len(answer.changes)} changes proposed, at most {max_changes} allowed"
        answer.changes = {}
    elif not answer.changes:
        answer.reason = "no valid change: " + "; ".join(answer.dropped.values())
    return answer


class AnswerGrammar:
    """Prefix test for the canonical answer body after ``{``: ``L : B, L : B}``.

    ``forbid`` (a set of ``(line, bus)`` pairs, or None) excludes exactly that answer: the refiner's
    ``forbid_repeat`` passes the executed action's changes, the ``Avoid: {...}`` of the prompt (``()``
    when the agents kept the topology: then the empty answer ``{}`` is excluded).  Only that exact set
    is excluded, not each of its changes: a subset or superset of the executed changes maps to a
    different action, which may be the better one.  A prefix is accepted only when it can still be
    completed to an answer that is not excluded, so decoding never gets stuck.
    """

    ALPHABET = frozenset("0123456789 :,}")

    def __init__(
        self,
        lines: Iterable[int],
        max_changes: int = 4,
        forbid: Iterable[tuple[int, int]] | None = None,
    ) -> None:
        self.lines = {str(int(line)) for line in lines}
        self.max_changes = max_changes
        self.forbid = (
            None if forbid is None else frozenset((str(int(line)), str(int(bus))) for line, bus in forbid)
        )

    def is_prefix(self, text: str) -> bool:
        """Whether ``text`` (the answer after ``{``) can still be completed to a valid answer."""
        if not set(text) <= self.ALPHABET:
            return False
        if "}" in text:
            return text.endswith("}") and text.count("}") == 1 and self.is_complete(text)
        items = text.split(", ")
        if len(items) > self.max_changes:
            return False
        done: list[tuple[str, str]] = []
        for item in items[:-1]:
            pair = self._pair(item)
            if pair is None or pair[0] in {line for line, _ in done}:
                return False
            done.append(pair)
        if text == "":  # "}" now (the empty answer) or a first change
            return self._allowed(frozenset()) or bool(self.lines)
        more = len(items) < self.max_changes
        return any(self._completes(done, pair, close, more) for pair, close in self._items(items[-1], done))

    def is_complete(self, text: str) -> bool:
        if not text.endswith("}"):
            return False
        body = text[:-1]
        if body == "":
            return self._allowed(frozenset())
        items = body.split(", ")
        pairs = [self._pair(item) for item in items]
        if None in pairs or len(items) > self.max_changes:
            return False
        lines = [pair[0] for pair in pairs if pair is not None]
        return len(set(lines)) == len(lines) and self._allowed(frozenset(p for p in pairs if p is not None))

    def _allowed(self, pairs: frozenset[tuple[str, str]]) -> bool:
        return self.forbid is None or pairs != self.forbid

    def _pair(self, item: str) -> tuple[str, str] | None:
        line, sep, bus = item.partition(" : ")
        return (line, bus) if sep and line in self.lines and bus in ("0", "1") else None

    def _items(self, item: str, done: list[tuple[str, str]]) -> list[tuple[tuple[str, str], bool]]:
        """The changes a partial last item can still become, each with whether the answer may close
        right after it (False once its trailing comma is written)."""
        used = {line for line, _ in done}
        if " " not in item:
            return [
                ((ln, b), True) for ln in self.lines if ln.startswith(item) and ln not in used for b in "01"
            ]
        line, _, rest = item.partition(" ")
        if line not in self.lines or line in used:
            return []
        out = []
        for bus in "01":
            tail = f": {bus}"
            if tail.startswith(rest):
                out.append(((line, bus), True))
            elif rest == tail + ",":
                out.append(((line, bus), False))
        return out

    def _completes(self, done: list[tuple[str, str]], pair: tuple[str, str], close: bool, more: bool) -> bool:
        """Whether ``done`` + ``pair`` closes to an allowed answer, or can be extended to one (another
        unused line, with two buses, gives two answers of which at most one is excluded)."""
        pairs = frozenset([*done, pair])
        if close and self._allowed(pairs):
            return True
        return more and len(self.lines) > len(pairs)

    def to_gbnf(self) -> str:
        """The grammar as llama.cpp GBNF, with the ``proposed LINE changes: {`` prefix.

        GBNF has no compact way to say "each line once" or "not this one set", so this grammar is
        wider than :meth:`is_prefix` (a repeated line, or the excluded answer, passes it); the
        llama.cpp engine uses the exact token mask of :meth:`is_prefix` and this is for comparison
        (``scripts/bench_llm.py``).
        """
        lines = " | ".join(f'"{line}"' for line in sorted(self.lines, key=int)) or '"-"'
        more = f'(", " item){{0,{self.max_changes - 1}}}' if self.max_changes > 1 else ""
        return "\n".join(
            [
                'root ::= "proposed LINE changes: {" body',
                f'body ::= "}}" | item {more} "}}"'.replace("  ", " "),
                'item ::= line " : " bus',
                f"line ::= {lines}",
                'bus ::= "0" | "1"',
                "",
            ]
        )
