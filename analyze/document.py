"""The reports' document model: a `Document` is a title, a lead and `Section`s; a section
is a title and blocks (paragraphs, lists, tables, figures, sub-sections).

Every report (`climb analyze`, `climb sweep`/`paper`, ROS 2 bags, `climb tune`) is built
as one of these and written by `analyze.render` as Markdown and as HTML, so summary.md
and report.html hold the same sections in the same order. Plain data: no HTML or
Markdown in here (text in `backticks` is code in both renderers); every string is
escaped by the renderer.

    >>> Section("Outcomes", (Paragraph("Per strategy."), Table(("strategy", "n"), (("fa", "3"),))))
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Union


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text. style: "" | "verdict" (the report's lead line, bold) |
    "strong"."""

    text: str
    style: str = ""


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain-text items. style: "" | "provenance" (the header's facts)."""

    items: tuple[str, ...]
    style: str = ""


@dataclass(frozen=True)
class Table:
    """A table of strings. row_styles: one per row ("" for none; the agreement table's
    "agrees"/"disagrees"), used by the HTML renderer only."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    row_styles: tuple[str, ...] = ()

    @classmethod
    def of(cls, header: Sequence[str], rows: Sequence[Sequence[Any]],
           row_styles: Sequence[str] = ()) -> "Table":
        """From any sequences; cells become strings (None -> "")."""
        return cls(tuple(str(h) for h in header),
                   tuple(tuple("" if c is None else str(c) for c in r) for r in rows),
                   tuple(row_styles))


@dataclass(frozen=True)
class Figure:
    """A PNG figure: written to figures/<name>.png, linked from Markdown, embedded in HTML."""

    name: str
    png: bytes
    alt: str = ""


@dataclass(frozen=True)
class Section:
    """A titled part of a report; a Section among the blocks is a sub-section."""

    title: str
    blocks: tuple["Block", ...] = ()


Block = Union[Paragraph, Bullets, Table, Figure, Section]


@dataclass(frozen=True)
class Document:
    """A whole report: the title, the lead (provenance, the verdict line) and the sections."""

    title: str
    lead: tuple[Block, ...] = ()
    sections: tuple[Section, ...] = ()

    def figures(self) -> Iterator[Figure]:
        """Every figure of the document, in order."""
        yield from _figures(self.lead)
        for s in self.sections:
            yield from _figures(s.blocks)


def _figures(blocks: Sequence[Block]) -> Iterator[Figure]:
    for b in blocks:
        if isinstance(b, Figure):
            yield b
        elif isinstance(b, Section):
            yield from _figures(b.blocks)


def section(title: str, *blocks: Block | None) -> Section:
    """A Section of the blocks that are not None."""
    return Section(title, tuple(b for b in blocks if b is not None))
