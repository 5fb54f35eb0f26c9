"""Read a trial file for replay: the MCAP, and its analysis when one can be had.

``load_replay(path)`` -> `replay.columns.ReplayData`. It reads MCAP only, through
`climb.trialfile.read_trial` (damage-tolerant: a truncated file gives what it holds, with
``complete=False``). The analysis comes from `climb.analyze.metrics.analyze_recording`:
if it fails on this file the replay goes on without it and the log says why.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from climb.analyze.metrics import analyze_recording
from climb.errors import ClimbError, ReplayError
from climb.trialfile import TrialRecording, read_trial
from climb.replay.columns import ReplayData, replay_data

#: Topics the replay draws.
TOPICS = frozenset({"/tf", "/scene", "/contacts", "/stability", "/command", "/events"})


def analyze(rec: TrialRecording) -> tuple[dict[str, Any] | None, str | None]:
    """(analysis, None) or (None, one-line reason there is none)."""
    try:
        result = analyze_recording(rec)
    except Exception as exc:  # the analysis is an extra: never let it stop a replay
        text = " ".join(str(exc).split())[:160]
        return None, f"analyze_recording failed: {type(exc).__name__}: {text}"
    if result.get("status") == "error":
        return None, f"analysis error: {result.get('error') or 'unknown'}"
    return result, None


def load_replay(path: str | Path, *, with_analysis: bool = True) -> ReplayData:
    """Everything `climb replay` shows for the MCAP trial file at `path`.

    Raises `TrialFileError` (a `ClimbError`) for a file that is missing or not MCAP, and
    `ReplayError` for an MCAP that holds no trial data at all.
    """
    p = Path(path)
    rec = read_trial(p)  # every topic: the analysis may need more than the replay
    if not any(len(rec.topic(t)) for t in TOPICS):
        reason = f" ({rec.error})" if rec.error else ""
        raise ReplayError(f"{p}: no trial messages in this MCAP{reason}; "
                          "record one with `climb record`")
    analysis, note = analyze(rec) if with_analysis else (None, "not requested (--no-analysis)")
    try:
        return replay_data(rec, analysis=analysis, analysis_note=note)
    except ClimbError:
        raise
    except RecursionError as exc:  # a hostile, absurdly nested message
        raise ReplayError(f"{p}: a message is nested too deeply to decode; "
                          "is it a climb recording?") from exc
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ReplayError(f"{p}: messages do not match the climb schemas ({type(exc).__name__}: "
                          f"{exc}); is it a climb recording?") from exc
