"""Text from files made safe for a terminal: the one sanitizer every command prints through.

A recording's name, topic, schema or error text can hold anything, including terminal
escapes (``ESC [2J``), C1 controls, bidirectional overrides or NUL. `printable` escapes
every character Python does not call printable, as ``repr`` writes it (``\\x1b``,
``\\u202e``); ``lines=True`` keeps newlines and tabs, for multi-line tables and reports.
"""

from __future__ import annotations


def printable(text: str, *, lines: bool = False) -> str:
    """`text` with its non-printable characters escaped (``\\x1b``, ``\\n``, ``\\u202e``);
    with `lines`, newlines and tabs stay as they are."""
    if text.isprintable():
        return text
    keep = "\n\t" if lines else ""
    return "".join(c if c.isprintable() or c in keep else repr(c)[1:-1] for c in text)
