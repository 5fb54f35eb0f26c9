"""Identity check: two folders of recordings hold the same messages, byte for byte.

    python benchmarks/same_messages.py BEFORE_DIR AFTER_DIR [--skip-timeout]

For every ``*.mcap`` under BEFORE_DIR (recursively, matched in AFTER_DIR by folder and
trial id, the 12 hex digits a trial's file name ends in, so recordings named before the
engine entered file names (issue 33: ``fa_y-0.0425_s0_ID.mcap``) match today's
(``fa_ode_y-0.0425_s0_ID.mcap``); other names by relative path): every topic has the same number of messages, with the same log times and the
same payload bytes, in the same order; the metadata records match too, apart from the
keys that say when, how fast or by which code the file was made (`VOLATILE`). Prints one
line per differing file and a summary (files, messages, payload bytes compared); exit
status 1 if anything differs or a file is missing on either side. A speed change to
record/ must leave this at 0 differences on all 54 `climb paper` files (docs/benchmarks.md).
``--skip-timeout``: leave out (and count) the files that either side ended at the
wall-clock limit (``termination_reason = timeout``: cut by the machine's load, not by the
simulation, so not reproducible).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.trialfile import read_trial  # noqa: E402
from climb.trialnames import trial_id_of  # noqa: E402

#: Metadata keys that depend on the run, not on the trial: wall time, the code's hash and
#: version strings, and the `config` JSON (checked separately without its volatile parts).
VOLATILE = {"wall_time_s", "model_sha256", "climb_version", "strategy_sha256", "strategy_sources",
            "mcap_version",
            "python_version", "physics_engine_version", "pybullet_version", "mujoco_version",
            "wall_limit_s"}


def compare(a: Path, b: Path) -> tuple[list[str], int, int]:
    """(differences, messages compared, payload bytes compared) of two recordings."""
    ra, rb = read_trial(a), read_trial(b)
    diffs: list[str] = []
    n = size = 0
    if ra.status != rb.status:
        diffs.append(f"status {ra.status} vs {rb.status}")
    for topic in sorted(set(ra.topics) | set(rb.topics)):
        ta, tb = ra.topic(topic), rb.topic(topic)
        if len(ta) != len(tb):
            diffs.append(f"{topic}: {len(ta)} vs {len(tb)} messages")
            continue
        if ta.log_time_ns != tb.log_time_ns:
            diffs.append(f"{topic}: log times differ")
        for i, (da, db) in enumerate(zip(ta.data, tb.data)):
            if da != db:
                diffs.append(f"{topic}: message {i} (t = {ta.log_time_ns[i]} ns) differs: "
                             f"{da[:120]!r} vs {db[:120]!r}")
                break
        n += len(ta)
        size += sum(len(d) for d in ta.data)
    for name in sorted(set(ra.metadata) | set(rb.metadata)):
        ma, mb = ra.metadata.get(name, {}), rb.metadata.get(name, {})
        for key in sorted((set(ma) | set(mb)) - VOLATILE):
            if ma.get(key) != mb.get(key):
                diffs.append(f"metadata {name}.{key}: {str(ma.get(key))[:80]!r} vs "
                             f"{str(mb.get(key))[:80]!r}")
    if ra.attachments != rb.attachments:
        diffs.append("attachments differ")
    return diffs, n, size


def _timed_out(path: Path) -> bool:
    return read_trial(path, topics=set()).trial_meta.get("termination_reason") == "timeout"


def _by_trial(root: Path) -> tuple[dict[tuple[str, str], Path], list[Path]]:
    """Every ``*.mcap`` under `root` by (folder, trial id or, for other names, the name),
    as paths relative to `root`; and the files whose key an earlier one had already."""
    out: dict[tuple[str, str], Path] = {}
    twice: list[Path] = []
    for p in sorted(root.rglob("*.mcap")):
        rel = p.relative_to(root)
        key = (str(rel.parent), trial_id_of(rel.name) or rel.name)
        if key in out:
            twice.append(rel)
        else:
            out[key] = rel
    return out, twice


def main(argv: list[str]) -> int:
    skip_timeout = "--skip-timeout" in argv
    argv = [a for a in argv if a != "--skip-timeout"]
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    before, after = Path(argv[0]), Path(argv[1])
    bad = 0
    files_a, twice_a = _by_trial(before)
    files_b, twice_b = _by_trial(after)
    for folder, twice in ((before, twice_a), (after, twice_b)):
        for rel in twice:
            print(f"{rel}: a second file of the same trial id in {folder}")
            bad += 1
    for key in sorted(files_a.keys() ^ files_b.keys()):
        rel = files_a.get(key) or files_b[key]
        print(f"{rel}: only in {before if key in files_a else after}")
        bad += 1
    total_n = total_bytes = 0
    skipped = 0
    for key in sorted(files_a.keys() & files_b.keys()):
        a, b = before / files_a[key], after / files_b[key]
        if skip_timeout and (_timed_out(a) or _timed_out(b)):
            skipped += 1
            continue
        diffs, n, size = compare(a, b)
        total_n += n
        total_bytes += size
        if diffs:
            bad += 1
            shown = files_a[key] if files_a[key] == files_b[key] else f"{files_a[key]} vs {files_b[key]}"
            print(f"{shown}: " + "; ".join(diffs[:5]))
    common = len(files_a.keys() & files_b.keys()) - skipped
    print(f"same_messages: {common} files, {total_n} messages, {total_bytes} payload bytes "
          f"compared; {bad} file(s) differ or are missing"
          + (f"; {skipped} left out (timeout on either side)" if skip_timeout else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
