"""The two renderers of an `analyze.document.Document`: Markdown (summary.md, report.md) and
one self-contained HTML page (report.html: figures embedded as base64 PNG, no external
links). All escaping is here: every string of the document is plain text, escaped for
HTML with html.escape, table cells for Markdown ("|" and newlines); text in `backticks`
is code in both.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Sequence
from pathlib import Path

from climb.analyze.document import Block, Bullets, Document, Figure, Paragraph, Section, Table
from climb.errors import ClimbError

_CODE = re.compile(r"`([^`\n]+)`")


# ------------------------------------------------------------------ Markdown
def _md_cell(v: str) -> str:
    return v.replace("|", "\\|").replace("\n", " ")


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table; "|" in a cell is escaped and a newline becomes a space."""
    out = ["| " + " | ".join(_md_cell(h) for h in header) + " |",
           "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _md_blocks(blocks: Sequence[Block], level: int) -> list[str]:
    out: list[str] = []
    for b in blocks:
        if isinstance(b, Paragraph):
            out.append(f"**{b.text}**" if b.style in ("verdict", "strong") else b.text)
        elif isinstance(b, Bullets):
            out.append("\n".join(f"- {item}" for item in b.items))
        elif isinstance(b, Table):
            out.append(markdown_table(b.header, b.rows))
        elif isinstance(b, Figure):
            out.append(f"![{b.alt or b.name}](figures/{b.name}.png)")
        elif isinstance(b, Section):
            out.append(f"{'#' * level} {b.title}")
            out += _md_blocks(b.blocks, level + 1)
    return out


def to_markdown(doc: Document) -> str:
    """The document as Markdown: '# title', the lead, '## ' per section, '### ' below."""
    parts = [f"# {doc.title}", *_md_blocks(doc.lead, 2), *_md_blocks(doc.sections, 2)]
    return "\n\n".join(parts) + "\n"


# ------------------------------------------------------------------ HTML
def _text(s: str) -> str:
    """Plain text -> HTML: escaped, `code` -> <code>code</code>."""
    return _CODE.sub(lambda m: f"<code>{m.group(1)}</code>", html.escape(s))


def html_table(header: Sequence[str], rows: Sequence[Sequence[str]],
               row_styles: Sequence[str] = ()) -> str:
    """An HTML table; every header and cell is escaped."""
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    for i, r in enumerate(rows):
        style = row_styles[i] if i < len(row_styles) else ""
        cls = f' class="verdict-{esc(style.replace(" ", "-"))}"' if style else ""
        body.append(f"<tr{cls}>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def figure_html(fig: Figure) -> str:
    data = base64.b64encode(fig.png).decode("ascii")
    return (f'<figure><img alt="{html.escape(fig.alt or fig.name)}" '
            f'src="data:image/png;base64,{data}"></figure>')


def _html_blocks(blocks: Sequence[Block], level: int) -> list[str]:
    out: list[str] = []
    for b in blocks:
        if isinstance(b, Paragraph):
            cls = {"verdict": ' class="verdict"', "strong": ' class="strong"'}.get(b.style, "")
            out.append(f"<p{cls}>{_text(b.text)}</p>")
        elif isinstance(b, Bullets):
            cls = f' class="{html.escape(b.style)}"' if b.style else ""
            out.append(f"<ul{cls}>" + "".join(f"<li>{_text(i)}</li>" for i in b.items) + "</ul>")
        elif isinstance(b, Table):
            out.append(html_table(b.header, b.rows, b.row_styles))
        elif isinstance(b, Figure):
            out.append(figure_html(b))
        elif isinstance(b, Section):
            h = f"h{min(level, 6)}"
            out.append(f"<{h}>{_text(b.title)}</{h}>")
            out += _html_blocks(b.blocks, level + 1)
    return out


CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.85em}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}th{background:#f3f3f3}
img{max-width:100%;border:1px solid #eee}.strong{font-weight:bold}
.provenance{color:#555;font-size:0.85em}.verdict{font-weight:bold;font-size:1.1em}
.verdict-agrees{background:#e4f5e0}.verdict-disagrees{background:#fbe3e3}"""


def to_html(doc: Document) -> str:
    """The document as one self-contained HTML page."""
    title = html.escape(doc.title)
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{title}</title><style>{CSS}</style></head><body>", f"<h1>{title}</h1>",
             *_html_blocks(doc.lead, 2), *_html_blocks(doc.sections, 2), "</body></html>"]
    return "\n".join(parts)


def blocks_markdown(blocks: Sequence[Block], level: int = 2) -> str:
    """Blocks (a section's, or sections) as Markdown, sections at heading `level`."""
    return "\n\n".join(_md_blocks(blocks, level))


def blocks_html(blocks: Sequence[Block], level: int = 2) -> str:
    """Blocks as an HTML fragment, sections at <h`level`>."""
    return "\n".join(_html_blocks(blocks, level))


def write_document(doc: Document, out_dir: str | Path, *, md_name: str, md_what: str,
                   html_what: str, error: type[ClimbError]) -> Path:
    """Write `doc` into `out_dir`: figures/NAME.png, `md_name` (Markdown) and report.html,
    each whole or not at all (climb/outfiles.py; `error` with `md_what` / `html_what` names
    a failure). Returns report.html's path."""
    from climb.outfiles import write_bytes, write_text

    out_dir = Path(out_dir)
    for fig in doc.figures():
        write_bytes(out_dir / "figures" / f"{fig.name}.png", fig.png, what="a figure", error=error)
    write_text(out_dir / md_name, to_markdown(doc), what=md_what, error=error)
    report = out_dir / "report.html"
    write_text(report, to_html(doc), what=html_what, error=error)
    return report
