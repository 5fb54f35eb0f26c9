"""Compare the reports of two trees: every table cell, the sections, the figures, trials.csv.

    python benchmarks/compare_reports.py BEFORE_DIR AFTER_DIR [NAME ...]   # folders of report folders

Per report folder: the tables of summary.md (before) must each be in summary.md (after)
with the same header and the same rows (as a multiset); a table whose header gained
split columns (analyze.pooling) is checked by summing its count columns over them.
summary.md and report.html (after) must have the same headings and tables in the same
order. Figures: same names and bytes. trials.csv: same columns (pybullet_version ->
engine_version) and the same values.
"""

from __future__ import annotations

import re
import sys
from collections import Counter
from html.parser import HTMLParser
from pathlib import Path

import polars as pl

SPLIT_COLS = {"physics.engine", "scenario", "robot.lateral_friction_ratio", "trials"}


def md_blocks(text: str):
    """[(kind, value)]: ("h", (level, title)) and ("t", (header, rows))."""
    out = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        m = re.match(r"^(#{1,6}) (.*)$", ln)
        if m:
            out.append(("h", (len(m.group(1)), m.group(2).strip())))
            i += 1
            continue
        if ln.startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            header = tuple(_cells(ln))
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("| "):
                rows.append(tuple(_cells(lines[i])))
                i += 1
            out.append(("t", (header, tuple(rows))))
            continue
        i += 1
    return out


def _cells(line: str) -> list[str]:
    body = line.strip()[2:-2]
    parts = re.split(r"(?<!\\) \| ", body)
    return [p.replace("\\|", "|").strip() for p in parts]


class _HTML(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.blocks = []
        self._cell = None
        self._row = None
        self._rows = None
        self._header = None
        self._h = None
        self._text = ""

    def handle_starttag(self, tag, attrs):
        if re.fullmatch(r"h[1-6]", tag):
            self._h = int(tag[1])
            self._text = ""
        elif tag == "table":
            self._rows, self._header = [], None
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = ""

    def handle_endtag(self, tag):
        if self._h is not None and tag == f"h{self._h}":
            self.blocks.append(("h", (self._h, self._text.strip())))
            self._h = None
        elif tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr":
            if self._header is None:
                self._header = tuple(self._row)
            else:
                self._rows.append(tuple(self._row))
        elif tag == "table":
            self.blocks.append(("t", (self._header, tuple(self._rows))))

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        if self._h is not None:
            self._text += data


def html_blocks(text: str):
    p = _HTML()
    p.feed(text)
    return p.blocks


def tables(blocks):
    return [v for k, v in blocks if k == "t"]


def _int(v):
    try:
        return int(v)
    except ValueError:
        return None


KEYS = ("strategy", "y0_m", "motion", "failure_mode", "item")


def merged(header, rows, drop):
    """Sum the integer columns over the dropped (split) columns, keyed by the index columns."""
    keep = [i for i, h in enumerate(header) if h not in drop]
    out = {}
    for r in rows:
        key = tuple(r[i] for i in keep if header[i] in KEYS)
        acc = out.setdefault(key, {})
        for i in keep:
            if _int(r[i]) is not None and header[i] not in KEYS:
                acc[header[i]] = acc.get(header[i], 0) + int(r[i])
    return out


def compare_dir(before: Path, after: Path) -> list[str]:
    notes = []
    bmd = (before / "summary.md").read_text().replace(str(before), str(after))
    amd = (after / "summary.md").read_text()
    bb, ab = md_blocks(bmd), md_blocks(amd)
    bt, at = tables(bb), tables(ab)
    # 1. summary.md and report.html (after): the same headings and tables in order
    ah = html_blocks((after / "report.html").read_text())
    md_seq = [(k, v) for k, v in ab if not (k == "h" and v[0] == 1)]
    html_seq = [(k, v) for k, v in ah if not (k == "h" and v[0] == 1)]
    same_order = md_seq == html_seq
    notes.append(f"after: summary.md and report.html hold the same {sum(1 for k, _ in md_seq if k == 'h')} "
                 f"headings and {len(at)} tables in the same order: {'yes' if same_order else 'NO'}")
    if not same_order:
        for i, (x, y) in enumerate(zip(md_seq, html_seq)):
            if x != y:
                notes.append(f"  first difference at block {i}: md {x!r:.200} vs html {y!r:.200}")
                break
    # 2. every table of before in after
    pool = Counter(at)
    equal = changed = split = 0
    for t in bt:
        if pool[t] > 0:
            pool[t] -= 1
            equal += 1
            continue
        header, rows = t
        same_header = [u for u in at if u[0] == header]
        # a split table: after's header = before's plus split columns
        grown = [u for u in at if set(header) <= set(u[0]) and set(u[0]) - set(header) <= SPLIT_COLS
                 and [h for h in u[0] if h in header] == list(header) and u[0] != header]
        if grown:
            u = grown[0]
            extra = set(u[0]) - set(header)
            mb, ma = merged(header, rows, set()), merged(u[0], u[1], extra)
            split += 1
            if "trials" in extra:  # the agreement per group: its rows are the groups' own
                notes.append(f"  SPLIT table {header[:3]}...: after per group of trials "
                             f"({len(rows)} rows -> {len(u[1])}): not summable, intended")
                continue
            ok = mb == ma
            notes.append(f"  SPLIT table {header[:3]}...: after adds {sorted(extra)}; counts summed "
                         f"over it {'equal' if ok else 'DIFFER'} ({len(rows)} rows -> {len(u[1])})")
            if not ok:
                for k in sorted(set(mb) | set(ma), key=str):
                    if mb.get(k) != ma.get(k):
                        notes.append(f"    {k}: before {mb.get(k)} after {ma.get(k)}")
            continue
        changed += 1
        notes.append(f"  CHANGED table {header!r:.160}")
        if same_header:
            u = max(same_header, key=lambda u: sum((Counter(rows) & Counter(u[1])).values()))
            rb, ra = Counter(rows), Counter(u[1])
            for r in (rb - ra):
                notes.append(f"    before only: {r!r:.300}")
            for r in (ra - rb):
                notes.append(f"    after only:  {r!r:.300}")
        else:
            notes.append("    (no table with this header after)")
    new = [t for t, c in pool.items() for _ in range(c)]
    notes.insert(0, f"tables: {len(bt)} before, {len(at)} after; {equal} equal cell for cell, "
                    f"{split} split (checked by their sums), {changed} changed; "
                    f"{len(new)} new after")
    for t in new:
        if not any(set(b[0]) <= set(t[0]) for b in bt):
            notes.append(f"  NEW table {t[0]!r:.160} ({len(t[1])} rows)")
    # 3. headings
    hb = [v for k, v in bb if k == "h"]
    ha = [v for k, v in ab if k == "h"]
    gone = [h for h in hb if h not in ha]
    added = [h for h in ha if h not in hb]
    notes.append(f"headings: {len(hb)} before, {len(ha)} after; only before: {gone}; only after: {added}")
    # 4. figures
    fb = {p.name: p.read_bytes() for p in (before / "figures").glob("*.png")}
    fa = {p.name: p.read_bytes() for p in (after / "figures").glob("*.png")}
    same = [n for n in fb if n in fa and fb[n] == fa[n]]
    notes.append(f"figures: {len(fb)} before, {len(fa)} after, {len(same)} byte-identical; "
                 f"differ: {sorted(n for n in fb if n in fa and fb[n] != fa[n])}; "
                 f"only before: {sorted(set(fb) - set(fa))}; only after: {sorted(set(fa) - set(fb))}")
    # 5. trials.csv
    for name in ("trials.csv", "motions.csv"):
        if not (before / name).exists():
            continue
        cb = pl.read_csv(before / name, infer_schema_length=None)
        ca = pl.read_csv(after / name, infer_schema_length=None)
        if name == "trials.csv":
            cb = cb.rename({"pybullet_version": "engine_version"}) if "pybullet_version" in cb.columns else cb
            diff_cols = [c for c in cb.columns if c in ca.columns and c != "engine_version"
                         and not cb[c].equals(ca[c], check_names=False)] if cb.height == ca.height else ["(rows)"]
            ev = (cb["engine_version"].to_list(), ca["engine_version"].to_list()) \
                if "engine_version" in ca.columns else None
            notes.append(f"{name}: {cb.height} rows; columns only before {sorted(set(cb.columns) - set(ca.columns))}, "
                         f"only after {sorted(set(ca.columns) - set(cb.columns))}; columns whose values differ: "
                         f"{diff_cols}; engine_version before(pybullet_version) {Counter(ev[0]) if ev else '-'} "
                         f"after {Counter(ev[1]) if ev else '-'}")
        else:
            shared = [c for c in cb.columns if c in ca.columns]
            if cb.height == ca.height and cb.select(shared).equals(ca.select(shared)):
                notes.append(f"{name}: {cb.height} rows, the shared columns equal; only after: "
                             f"{sorted(set(ca.columns) - set(cb.columns))}")
            else:
                notes.append(f"{name}: {cb.height} rows before, {ca.height} after; only after: "
                             f"{sorted(set(ca.columns) - set(cb.columns))} (split rows)")
    return notes


def main() -> None:
    before, after = Path(sys.argv[1]), Path(sys.argv[2])
    names = sys.argv[3:] or sorted(p.name for p in before.iterdir() if (p / "summary.md").exists())
    for n in names:
        print(f"=== {n}")
        for line in compare_dir(before / n, after / n):
            print(" ", line)
    tb, ta = before / "tune" / "report.md", after / "tune" / "report.md"
    if tb.exists() and ta.exists():
        xb, xa = tables(md_blocks(tb.read_text())), tables(md_blocks(ta.read_text()))
        print(f"=== tune: {len(xb)} tables before, {len(xa)} after, equal: {xb == xa}")
        hb = [v for k, v in md_blocks(tb.read_text()) if k == "h"]
        ha = [v for k, v in md_blocks(ta.read_text()) if k == "h"]
        print(f"  headings equal: {hb == ha}")


if __name__ == "__main__":
    main()
