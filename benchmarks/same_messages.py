"""Identity check: two folders of recordings hold the same messages, byte for byte.

    python benchmarks/same_messages.py BEFORE_DIR AFTER_DIR [--skip-timeout] [--ignore-field FIELD]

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

A trial that one side's recorder ended by a heuristic end rule (record/scene.py,
``riding_steady``) and the other did not (recorded before the rule, or with ``stop_rules
= ""``: match such folders with ``--ignore-field stop_rules``, which leaves the field out
of the trial id) is compared up to the earlier end: every topic of the shorter recording
must be the start of the other's (its last /events message, the "end: ..." line, aside),
and the metadata apart from the end's own keys. Such files are counted and listed as
"ended early", not as differences.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from climb.record.scene import HEURISTIC_RULES  # noqa: E402
from climb.trialfile import read_trial  # noqa: E402
from climb.trialnames import trial_id_of  # noqa: E402

#: Metadata keys of a trial's end: they differ when a rule ended one side earlier.
END_KEYS = {"termination_reason", "sim_duration_s", "recorder_outcome", "motion_switches",
            "front_guard_fired"}

#: Metadata keys that depend on the run, not on the trial: wall time, the code's hash and
#: version strings, and the `config` JSON (checked separately without its volatile parts).
VOLATILE = {"wall_time_s", "model_sha256", "climb_version", "strategy_sha256", "strategy_sources",
            "strategy_reference",  # where the code of a built-in lives (climb/strategies/ since issue 31)
            "mcap_version",
            "python_version", "physics_engine_version", "pybullet_version", "mujoco_version",
            "wall_limit_s"}


def ended_early(ra, rb) -> str | None:
    """The heuristic rule that ended one of two recordings of a trial and not the other
    ("riding_steady at t = 12.350 s"), or None."""
    ea = ra.trial_meta.get("termination_reason")
    eb = rb.trial_meta.get("termination_reason")
    for mine, other, rec in ((ea, eb, ra), (eb, ea, rb)):
        if mine in HEURISTIC_RULES and other != mine:
            return f"{mine} at t = {float(rec.trial_meta.get('sim_duration_s', 'nan')):.3f} s"
    return None


def compare(a: Path, b: Path) -> tuple[list[str], int, int]:
    """(differences, messages compared, payload bytes compared) of two recordings; a
    trial one side ended early by a heuristic rule is compared up to that end (module
    docstring): its first item is then "ended early: RULE at t = ..."."""
    ra, rb = read_trial(a), read_trial(b)
    diffs: list[str] = []
    n = size = 0
    early = ended_early(ra, rb)
    if ra.status != rb.status:
        diffs.append(f"status {ra.status} vs {rb.status}")
    for topic in sorted(set(ra.topics) | set(rb.topics)):
        ta, tb = ra.topic(topic), rb.topic(topic)
        if early:  # the shorter recording is the start of the other, its "end:" line aside
            k = min(len(ta), len(tb)) - (1 if topic == "/events" else 0)
            if topic != "/events" and max(len(ta), len(tb)) and k == 0:
                diffs.append(f"{topic}: no message on one side")
                continue
            ta = type(ta)(ta.schema_name, ta.log_time_ns[:k], ta.data[:k])
            tb = type(tb)(tb.schema_name, tb.log_time_ns[:k], tb.data[:k])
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
    skip = VOLATILE | (END_KEYS if early else set())
    for name in sorted(set(ra.metadata) | set(rb.metadata)):
        ma, mb = ra.metadata.get(name, {}), rb.metadata.get(name, {})
        for key in sorted((set(ma) | set(mb)) - skip):
            if key == "config" and IGNORED and _config_without(ma.get(key)) == _config_without(mb.get(key)):
                continue
            if key == "trial_id" and IGNORED:
                continue
            if ma.get(key) != mb.get(key):
                diffs.append(f"metadata {name}.{key}: {str(ma.get(key))[:80]!r} vs "
                             f"{str(mb.get(key))[:80]!r}")
    if ra.attachments != rb.attachments:
        diffs.append("attachments differ")
    return ([f"ended early: {early}"] if early else []) + diffs, n, size


#: Config fields left out when matching and comparing (``--ignore-field``).
IGNORED: set[str] = set()


def _config_without(raw: str | None) -> str | None:
    """A recording's config JSON without the `IGNORED` top-level fields."""
    import json

    if raw is None:
        return None
    try:
        d = json.loads(raw)
    except ValueError:
        return raw
    return json.dumps({k: v for k, v in d.items() if k not in IGNORED}, sort_keys=True)


def _key_of(path: Path, rel: Path) -> str:
    """What matches a file across the folders: its trial id, or with `IGNORED` fields
    the hash of its config without them."""
    if not IGNORED:
        return trial_id_of(rel.name) or rel.name
    import hashlib

    cfg = read_trial(path, topics=set()).trial_meta.get("config")
    return hashlib.sha256((_config_without(cfg) or rel.name).encode()).hexdigest()[:12]


def _timed_out(path: Path) -> bool:
    return read_trial(path, topics=set()).trial_meta.get("termination_reason") == "timeout"


def _by_trial(root: Path) -> tuple[dict[tuple[str, str], Path], list[Path]]:
    """Every ``*.mcap`` under `root` by (folder, trial id or, for other names, the name),
    as paths relative to `root`; and the files whose key an earlier one had already."""
    out: dict[tuple[str, str], Path] = {}
    twice: list[Path] = []
    for p in sorted(root.rglob("*.mcap")):
        rel = p.relative_to(root)
        key = (str(rel.parent), _key_of(p, rel))
        if key in out:
            twice.append(rel)
        else:
            out[key] = rel
    return out, twice


def main(argv: list[str]) -> int:
    skip_timeout = "--skip-timeout" in argv
    argv = [a for a in argv if a != "--skip-timeout"]
    while "--ignore-field" in argv:
        i = argv.index("--ignore-field")
        IGNORED.add(argv[i + 1])
        del argv[i:i + 2]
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
    early: list[str] = []
    for key in sorted(files_a.keys() & files_b.keys()):
        a, b = before / files_a[key], after / files_b[key]
        if skip_timeout and (_timed_out(a) or _timed_out(b)):
            skipped += 1
            continue
        diffs, n, size = compare(a, b)
        total_n += n
        total_bytes += size
        if diffs and diffs[0].startswith("ended early: "):
            early.append(f"{files_a[key]}: {diffs[0][len('ended early: '):]}")
            diffs = diffs[1:]
        if diffs:
            bad += 1
            shown = files_a[key] if files_a[key] == files_b[key] else f"{files_a[key]} vs {files_b[key]}"
            print(f"{shown}: " + "; ".join(diffs[:5]))
    common = len(files_a.keys() & files_b.keys()) - skipped
    for line in early:
        print(f"{line} (ended early, identical before)")
    print(f"same_messages: {common} files, {total_n} messages, {total_bytes} payload bytes "
          f"compared; {bad} file(s) differ or are missing"
          + (f"; {len(early)} ended early by a heuristic end rule, identical up to that end" if early else "")
          + (f"; {skipped} left out (timeout on either side)" if skip_timeout else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
