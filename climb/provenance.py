"""Where a report comes from: climb's version, the git commit of the code (when it runs
from a git checkout), the date, the command, and the engines with their versions.

`provenance(...)` returns plain data; `provenance_lines` formats it for a report. Nothing
here fails: an unknown value is reported as unknown.
"""

from __future__ import annotations

import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from climb import __version__

@dataclass(frozen=True)
class Provenance:
    climb_version: str
    git_commit: str | None
    """Short commit hash, with "+ local changes" when the work tree differs; None outside git."""
    date_utc: str
    command: str
    engines: dict[str, str] = field(default_factory=dict)
    """Engine used by the trials -> its version here (``"not installed"`` if missing)."""
    recorded_with: tuple[str, ...] = ()
    """The climb versions the recordings themselves name (their metadata)."""


def git_commit(where: Path | None = None) -> str | None:
    """Short commit of the checkout holding `where` (default: this package), or None."""
    where = where or Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(where), "rev-parse", "--short=12", "HEAD"],
                              capture_output=True, text=True, timeout=5)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(where), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    commit = head.stdout.strip()
    return f"{commit} + local changes" if dirty.returncode == 0 and dirty.stdout.strip() else commit


def engine_version(engine: str) -> str:
    """The engine's version installed here, or why it is not (`climb.engines.installed_version`)."""
    from climb.engines import installed_version

    return installed_version(engine)


def command_line(argv: list[str] | None = None) -> str:
    """The command as typed, program name shortened (``climb paper --out data/paper``)."""
    argv = list(sys.argv if argv is None else argv)
    if argv and Path(argv[0]).name in ("climb", "cli.py", "__main__.py"):
        argv[0] = "climb"
    return shlex.join(argv) if argv else "(unknown)"


def provenance(engines: list[str] | tuple[str, ...] = (), recorded_with: list[str] | tuple[str, ...] = (),
               argv: list[str] | None = None, now: datetime | None = None) -> Provenance:
    now = now or datetime.now(timezone.utc)
    return Provenance(
        climb_version=__version__, git_commit=git_commit(),
        date_utc=now.strftime("%Y-%m-%d %H:%M UTC"), command=command_line(argv),
        engines={e: engine_version(e) for e in sorted({str(e) for e in engines if e})},
        recorded_with=tuple(sorted({str(v) for v in recorded_with if v})))


def provenance_lines(p: Provenance) -> list[str]:
    """One line per fact, for the report's header."""
    engines = ", ".join(f"{e} {v}" for e, v in p.engines.items()) or "none named by the recordings"
    lines = [f"climb {p.climb_version}"
             + (f", git commit {p.git_commit}" if p.git_commit else " (not a git checkout)"),
             f"made {p.date_utc} by `{p.command}`",
             f"engines (versions installed here): {engines}"]
    if p.recorded_with and p.recorded_with != (p.climb_version,):
        lines.append(f"recordings written by climb {', '.join(p.recorded_with)}")
    return lines
