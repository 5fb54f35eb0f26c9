"""`climb doctor PATH...`: is each recording whole, and what does it hold?

For each file (a folder stands for the ``*.mcap`` and ``*.mcap.part`` files in it, at any
depth) one status line::

    ok|incomplete|corrupt|not mcap  PATH  (reason)

then a per-topic table (topic, schema, messages, start s, end s, rate Hz; times are log
times = simulation time). Exit 0 if every file is ok, 1 otherwise; errors name the file,
never a traceback. A folder entry named ``*.mcap`` that is a folder or a dangling link is
reported (``not mcap``), never skipped.

Statuses: ``ok`` = a valid footer, summary and closing magic, every chunk intact, every
message strict JSON (no NaN) with its schema's required fields, a known schema version;
``incomplete`` = readable but the data ends early (no footer: the writer crashed or is
still running); ``corrupt`` = damage found (a bad chunk, a bad length, garbage, messages
that are not JSON or miss their schema's fields, an unknown schema version) - the reason
says where and why; ``not a trial`` = a valid MCAP without climb's trial metadata (another
tool's file); ``not mcap`` = missing, empty or not an MCAP file. `climb analyze` uses the
same words for the same files.

``--recover`` writes, for every file that is not ok, a new valid indexed MCAP with every
message of every intact chunk (`climb.recover`: read in file order and through every
index that survives, the larger kept), beside it as ``NAME.recovered.mcap`` or at
``--out``, never overwriting anything, and says how many messages it saved and how many
were lost (or that the loss is unknown). ROS 2 bags are handed to their package
(`climb.formats`), folders' loose bag files included; it recovers a damaged bag as
``BAG.recovered/``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, TextIO

from climb.cliargs import HelpFormatter, examples
from climb.errors import TrialFileError
from climb.mcapscan import Scan, scan_mcap
from climb.terminal import printable
from climb.trialfile import PART_SUFFIX, RECOVERED_METADATA

@dataclass
class TopicRow:
    """One line of the per-topic table."""

    topic: str
    schema: str
    messages: int
    start_s: float | None
    end_s: float | None

    @property
    def rate_hz(self) -> float | None:
        if self.messages < 2 or self.start_s is None or self.end_s is None:
            return None
        span = self.end_s - self.start_s
        return (self.messages - 1) / span if span > 0 else None


@dataclass
class Diagnosis:
    """The doctor's finding for one file."""

    path: Path
    status: str
    """ok | incomplete | corrupt | not mcap"""
    reason: str | None
    rows: list[TopicRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    scan: Scan | None = None


# ------------------------------------------------------------------ content checks
def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _finite_float(text: str) -> float:
    value = float(text)
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"{text[:20]} is not a finite number")
    return value


#: JSON as the spec has it: no NaN/Infinity, no number that overflows to infinity.
_strict_loads: Callable[[str], Any] = json.JSONDecoder(parse_constant=_reject_constant,
                                                       parse_float=_finite_float).decode


def _required_fields(schema_name: str) -> tuple[str, ...] | None:
    """Top-level required fields of a schema this climb knows, else None."""
    from climb.schemas import schema_bytes
    try:
        schema = json.loads(schema_bytes(schema_name))
    except Exception:  # unknown schema name
        return None
    req = schema.get("required") if isinstance(schema, dict) else None
    return tuple(req) if isinstance(req, list) else ()


def _validator(schema_name: str) -> Callable[[Any], str | None] | None:
    """A full JSON Schema check (needs the ``jsonschema`` package), else None."""
    from climb.schemas import schema_bytes
    try:
        import jsonschema
    except ImportError:
        raise TrialFileError("--validate needs the jsonschema package: "
                             "pip install jsonschema (it is in the [test] extra)") from None
    try:
        schema = json.loads(schema_bytes(schema_name))
    except Exception:
        return None
    v = jsonschema.Draft202012Validator(schema)

    def check(value: Any) -> str | None:
        err = jsonschema.exceptions.best_match(v.iter_errors(value))
        if err is None:
            return None
        where = "/".join(str(p) for p in err.absolute_path) or "(top)"
        return f"{where}: {err.message}"
    return check


def check_messages(scan: Scan, *, validate: bool = False) -> list[str]:
    """One line per topic whose messages are not strict JSON objects with their fields."""
    from climb.schemas.messages import SCHEMA_VERSION, SCHEMA_VERSIONS, TOPICS

    problems: list[str] = []
    for cid, msgs in sorted(scan.messages.items()):
        ch = scan.channels[cid]
        sc = scan.schemas.get(ch.schema_id)
        schema_name = sc.name if sc else TOPICS.get(ch.topic, "")
        if ch.message_encoding != "json":
            problems.append(f"{ch.topic}: message encoding {ch.message_encoding!r}, "
                            "climb writes 'json'")
            continue
        required = _required_fields(schema_name)
        check = _validator(schema_name) if validate else None
        bad, first = 0, None
        for t_ns, raw in zip(msgs.log_time_ns, msgs.data):
            why = None
            try:
                value = _strict_loads(raw.decode("utf-8"))
            except UnicodeDecodeError:
                why = "not UTF-8"
            except RecursionError:
                why = "not JSON we accept (nested too deeply)"
            except ValueError as exc:
                why = f"not JSON ({str(exc).split(':')[0]})"
            else:
                if not isinstance(value, dict):
                    why = f"a JSON {type(value).__name__}, not an object"
                elif required and not all(k in value for k in required):
                    missing = [k for k in required if k not in value]
                    why = f"missing field {missing[0]!r} of {schema_name}"
                elif check is not None:
                    why = check(value)
            if why is not None:
                bad += 1
                if first is None:
                    first = f"first at t={t_ns / 1e9:.3f} s: {why}"
        if bad:
            problems.append(f"{ch.topic}: {bad} of {len(msgs.data)} messages bad ({first})")
    meta = dict(scan.metadata)
    trial = meta.get("trial") or meta.get("trial_config")
    if trial is not None:
        version = trial.get("schema_version")
        if version is not None and version not in SCHEMA_VERSIONS:
            problems.append(f"unknown schema version {version!r} (this climb reads "
                            f"{', '.join(map(repr, SCHEMA_VERSIONS))}; it writes {SCHEMA_VERSION!r}): "
                            "use the climb that wrote it")
    return problems


# --------------------------------------------------------------------- diagnosis
def diagnose(path: str | Path, *, validate: bool = False, keep_order: bool = False) -> Diagnosis:
    """Check one file. Never raises for a bad file (status ``not mcap`` instead)."""
    p = Path(path)
    try:
        scan = scan_mcap(p, keep_order=keep_order)
    except TrialFileError as exc:
        text = str(exc)
        prefix = f"{p}: "
        return Diagnosis(p, "not mcap", text[len(prefix):] if text.startswith(prefix) else text)
    status, reason = scan.status, scan.reason
    content = check_messages(scan, validate=validate)
    if content:
        if status != "corrupt":
            reason = content[0] if status == "ok" else f"{content[0]}; also {reason}"
        status = "corrupt"
    rows = []
    for cid, ch in sorted(scan.channels.items()):
        sc = scan.schemas.get(ch.schema_id)
        span = scan.time_span_ns.get(cid)
        rows.append(TopicRow(ch.topic, sc.name if sc else "?", scan.message_counts.get(cid, 0),
                             span[0] / 1e9 if span else None, span[1] / 1e9 if span else None))
    notes = [f"{scan.message_count} messages, {scan.chunks_read} chunks"
             + (f" ({scan.chunks_damaged} damaged)" if scan.chunks_damaged else "")
             + f", {scan.size_bytes} bytes"]
    if scan.messages_lost_in_damaged_chunks:
        notes.append(f"{scan.messages_lost_in_damaged_chunks} messages of the summary "
                     "were not readable")
    notes.extend(scan.notes)
    notes.extend(scan.problems[1:])
    notes.extend(content[1:] if status == "corrupt" and content and reason == content[0]
                 else content)
    meta = dict(scan.metadata)
    if RECOVERED_METADATA in meta:
        rec = meta[RECOVERED_METADATA]
        notes.append(f"a recovered copy of {rec.get('source', '?')} "
                     f"({rec.get('source_status', '?')}): the trial itself is incomplete")
    trial = meta.get("trial")
    if trial is not None:
        notes.append(f"trial {trial.get('trial_id', '?')}: ended by "
                     f"{trial.get('termination_reason', '?')}")
        if trial.get("termination_reason") == "error" and status == "ok":
            # the recorder stopped the trial on an error (e.g. a strategy's bad command):
            # a well-formed file, but not a trial that ran its course
            status, reason = "incomplete", f"the trial stopped on an error: {trial.get('error', '?')}"
    elif "trial_config" in meta:
        notes.append(f"trial {meta['trial_config'].get('trial_id', '?')}: no final `trial` "
                     "metadata (the recorder did not finish)")
    else:
        notes.append("no trial_config metadata: not a climb trial, or written by another tool")
        if status == "ok":
            status, reason = "not a trial", "a valid MCAP without climb's trial metadata (another tool's file?)"
    return Diagnosis(p, status, reason, rows, notes, scan)


def recordings_in(folder: Path) -> list[Path]:
    """The folder's ``*.mcap`` and ``*.mcap.part`` files (recursively, sorted), without the
    storage files of ROS 2 bags (folders with a metadata.yaml: `_main` hands those over)."""
    # every entry so named, also a folder or a dangling link (reported, not skipped)
    return sorted(q for q in folder.rglob("*")
                  if (q.name.endswith(".mcap") or q.name.endswith(".mcap" + PART_SUFFIX))
                  and not (q.parent / "metadata.yaml").is_file())


def expand_paths(paths: list[str]) -> list[Path]:
    """Files as given; a folder -> its ``*.mcap`` and ``*.mcap.part`` files, sorted.

    Raises `TrialFileError` (exit 2, nothing checked) for a path that does not exist or
    a folder without recordings, as `climb analyze` does."""
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = recordings_in(p)
            if not found:
                raise TrialFileError(f"{printable(str(p))}: no recordings (*.mcap, *.mcap.part) "
                                     "in this folder")
            out.extend(found)
        elif not p.exists() and not p.is_symlink():
            raise TrialFileError(f"{printable(str(p))}: no such file or folder")
        else:
            out.append(p)
    return out


# ------------------------------------------------------------------------ output
def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def format_diagnosis(d: Diagnosis) -> str:
    """The status line, notes and the per-topic table of one file."""
    head = f"{d.status}  {printable(str(d.path))}"
    if d.reason:
        head += f"  ({printable(d.reason)})"
    lines = [head]
    lines.extend(f"    {printable(n)}" for n in d.notes)
    if d.rows:
        cells = [("topic", "schema", "messages", "start s", "end s", "rate Hz")]
        for r in d.rows:
            cells.append((printable(r.topic), printable(r.schema), str(r.messages),
                          _fmt(r.start_s, ".3f"), _fmt(r.end_s, ".3f"), _fmt(r.rate_hz, ".1f")))
        widths = [min(40, max(len(c[i]) for c in cells)) for i in range(6)]
        for c in cells:
            left = [c[i].ljust(widths[i]) for i in range(2)]
            right = [c[i].rjust(widths[i]) for i in range(2, 6)]
            lines.append("    " + "  ".join(left + right).rstrip())
    return "\n".join(lines)


def run(paths: list[str], *, recover: bool = False, out: str | None = None,
        validate: bool = False, stdout: TextIO | None = None,
        stderr: TextIO | None = None) -> int:
    """The `climb doctor` command; returns the exit code."""
    from climb.recover import recover_file

    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    files = expand_paths(paths)
    out_path = Path(out) if out else None
    # `--out dir/`: a folder, never a file
    if out_path is not None and out and out.endswith(("/", os.sep)) and recover:
        try:
            out_path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise TrialFileError(f"--out {out}: cannot create the folder "
                                 f"({exc.strerror or exc})") from exc
    if out_path is not None and len(files) > 1 and not out_path.is_dir():
        raise TrialFileError(f"{out_path}: --out with several files must be an existing "
                             "folder")
    all_ok = True
    for path in files:
        d = diagnose(path, validate=validate, keep_order=recover)
        print(format_diagnosis(d), file=stdout)
        if d.status == "ok":
            continue
        all_ok = False
        if not recover or d.scan is None:
            continue
        dst = None
        if out_path is not None:
            from climb.recover import default_output
            dst = out_path / default_output(path).name if out_path.is_dir() else out_path
        try:
            res = recover_file(path, dst, scan=d.scan)
        except TrialFileError as exc:
            print(f"climb doctor: error: {printable(str(exc))}", file=stderr)
            continue
        lost = (", how many were lost is unknown (no summary survived to count them)"
                if res.messages_lost is None else f", {res.messages_lost} lost")
        print(f"recovered  {printable(str(res.output))}  ({res.messages_saved} messages saved"
              f"{lost}; {res.metadata_saved} metadata, {res.attachments_saved} attachment(s); "
              f"from {printable(str(path))})", file=stdout)
    return 0 if all_ok else 1


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "doctor", help="check recordings (ok / incomplete / corrupt / not mcap), recover crashed ones",
        formatter_class=HelpFormatter,
        description="Check each MCAP recording: one status line (ok, incomplete, corrupt, "
                    "not mcap) with the reason, then per-topic message counts, time span "
                    "and rate. Exit 0 if all are ok, 1 otherwise.",
        epilog=examples(
            "climb doctor data/samples",
            "climb doctor data/runs --validate            # also check every message's schema",
            "climb doctor --recover data/runs/NAME.mcap.part   # writes NAME.recovered.mcap"))
    p.add_argument("paths", nargs="+", metavar="PATH",
                   help="recording files or folders (folders: every *.mcap and *.mcap.part)")
    p.add_argument("--recover", action="store_true",
                   help="for each file that is not ok, write a new valid MCAP with every "
                        "readable message (NAME.recovered.mcap; the original is not touched)")
    p.add_argument("--out", metavar="PATH",
                   help="with --recover: the output file (one input) or an existing folder")
    p.add_argument("--validate", action="store_true",
                   help="also validate every message against its full JSON Schema (slower)")
    p.add_argument("--ros2-map", metavar="MAP.toml",
                   help="for ROS 2 bags: also check that this map's topics and frames are there")
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    from climb.formats import format_of, formats

    handed: dict[str, list[str]] = {}  # other formats (climb.formats, e.g. ROS 2 bags) report on theirs
    paths = []
    for p in args.paths:
        fmt = format_of(p)
        if fmt is None:
            paths.append(p)
        else:
            handed.setdefault(fmt.name, []).append(p)
    for p in list(paths):  # and on theirs inside folders: bag folders and loose bag files,
        if Path(p).is_dir():  # said of as `climb doctor FILE` says of them
            claimed: set[Path] = set()
            for fmt in formats():
                found = fmt.find_in(p)
                handed.setdefault(fmt.name, []).extend(found)
                claimed.update(Path(f).absolute() for f in found)
            if claimed:
                at = paths.index(p)
                paths[at:at + 1] = [str(q) for q in recordings_in(Path(p))
                                    if q.absolute() not in claimed]
    try:
        code = 0
        for fmt in formats():
            if handed.get(fmt.name):
                code = max(code, fmt.doctor(handed[fmt.name], getattr(args, fmt.map_option, None),
                                            recover=args.recover, out=args.out))
        if paths:
            code = max(code, run(paths, recover=args.recover, out=args.out, validate=args.validate))
        return code
    except BrokenPipeError:  # `climb doctor ... | head`: stop quietly
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
