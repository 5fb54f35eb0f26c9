"""The closest names for a typo (``did you mean robot.lateral_friction_ratio?``): a leaf
module, imported by config, strategies, engines and the commands alike."""

from __future__ import annotations

import difflib


def closest(name: str, candidates: list[str] | tuple[str, ...], n: int = 3) -> list[str]:
    """Up to `n` candidates closest to `name`, best first: difflib's ratio of the last
    dotted parts when the sections agree (or `name` has none), else of the whole names;
    at least 0.6 and within 0.1 of the best. A candidate whose last part equals `name`'s
    scores 1 (``lateral_friction_ratio`` -> ``robot.lateral_friction_ratio``)."""
    name = str(name)
    leaf = name.rpartition(".")[2]

    section = name.rpartition(".")[0]

    def score(c: str) -> float:
        c_section, _, c_leaf = c.rpartition(".")
        if c_leaf == leaf:
            return 1.0
        if not section or section == c_section:  # compare the field names only
            return difflib.SequenceMatcher(None, leaf, c_leaf).ratio()
        return difflib.SequenceMatcher(None, name, c).ratio()

    scored = sorted(((score(c), c) for c in candidates if c != name), key=lambda t: -t[0])
    if not scored or scored[0][0] < 0.6:
        return []
    best = scored[0][0]
    return [c for sc, c in scored if sc >= max(0.6, best - 0.1)][:n]


def did_you_mean(name: str, candidates: list[str] | tuple[str, ...]) -> str:
    """``"did you mean a?"`` / ``"did you mean a or b?"``, or "" when nothing is close."""
    hits = closest(name, candidates)
    if not hits:
        return ""
    if len(hits) == 1:
        return f"did you mean {hits[0]}?"
    return f"did you mean {', '.join(hits[:-1])} or {hits[-1]}?"
