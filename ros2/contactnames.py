"""The collision names a bag's contacts carry, and the map patterns that match none.

Gazebo's bumper plugin (gazebo_msgs/msg/ContactsState) names both bodies of each contact
state (``collision1_name``, ``collision2_name``, e.g. ``my_robot::base_link::collision``);
a map's ``[contacts]`` robot / ground / obstacle patterns (fnmatch) sort them. `climb doctor
BAG` lists the names it sees (`name_lines`), and with ``--ros2-map`` every pattern that
matches none of them is a problem (`unmatched_patterns`): the contacts it was meant for are
dropped, or the body was never touched, and the analysis would run without them.
"""

from __future__ import annotations

import fnmatch
from collections import Counter
from typing import Any, Iterable

from climb.ros2.bagmap import ContactsSource

#: How many names `name_lines` shows (most frequent first) before "... and N more".
SHOWN = 20


def collision_names(msgs: Iterable[tuple[int, Any]]) -> Counter[str]:
    """Collision name -> number of contact states naming it, over ContactsState messages."""
    out: Counter[str] = Counter()
    for _, m in msgs:
        for st in m.states:
            out[st.collision1_name] += 1
            if st.collision2_name != st.collision1_name:
                out[st.collision2_name] += 1
    return out


def unmatched_patterns(contacts: ContactsSource, names: Iterable[str]) -> list[tuple[str, str]]:
    """(role, pattern) of every robot / ground / obstacle pattern matching none of `names`."""
    names = list(names)
    return [(role, pat) for role, pats in (("robot", contacts.robot), ("ground", contacts.ground),
                                           ("obstacle", contacts.obstacle))
            for pat in pats if not any(fnmatch.fnmatchcase(n, pat) for n in names)]


def unmatched_problem(role: str, pattern: str, contacts: ContactsSource, names: Counter[str],
                      source: str) -> str:
    """The doctor's one line for a pattern that matches no collision name."""
    seen = ", ".join(n for n, _ in names.most_common(6)) or "no contact states at all"
    more = f" (and {len(names) - 6} more)" if len(names) > 6 else ""
    return (f"{source}: contacts.{role} pattern {pattern!r} matches no collision name on "
            f"{contacts.topic} (it has {seen}{more}; `climb doctor BAG` lists them): fix the "
            "pattern, or remove it if that body is never touched")


def name_lines(topic: str, names: Counter[str]) -> list[str]:
    """The doctor's listing of the collision names on `topic`, most frequent first."""
    if not names:
        return [f"  collision names on {topic}: none (no contact states)"]
    width = max(len(n) for n, _ in names.most_common(SHOWN))
    lines = [f"  collision names on {topic} (contact states naming each; map [contacts] "
             "patterns match these):"]
    lines += [f"    {n:{width}s}  {k:7d}" for n, k in names.most_common(SHOWN)]
    if len(names) > SHOWN:
        lines.append(f"    ... and {len(names) - SHOWN} more")
    return lines
