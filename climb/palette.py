"""One colour per strategy, everywhere: report figures, the paper comparison, the
benchmark plots and the replay's robot trajectory all take it from here.

Colours are the Okabe–Ito palette (distinguishable with the common colour-vision
deficiencies; its yellow left out, unreadable as text on white), plus two of Tol's. The built-in strategies have fixed colours; any other name (a registered
strategy, your own ``file.py:Class``) gets one of the rest, chosen from a hash of its
short label (`climb.strategy.strategy_label`), so the same strategy has the same colour in
every figure and every run; `strategy_colours` resolves collisions within one figure.
"""

from __future__ import annotations

import hashlib

#: Fixed colours of the built-in strategies (hex RGB).
BUILTIN_COLOURS: dict[str, str] = {
    "baseline": "#D55E00",    # vermillion: driving straight
    "fa": "#0072B2",          # blue: the paper's Fig. 7
    "fa_dwell": "#56B4E9",    # sky blue: fa with a dwell time (ours)
    "edge_steer": "#009E73",  # bluish green: ours
    "robust": "#CC79A7",      # reddish purple: ours, found by climb tune
}
#: Colours for any other strategy, in order of preference.
OTHER_COLOURS = ("#CC79A7", "#E69F00", "#000000", "#882255", "#8C564B", "#44AA99")
#: The paper's own result, where a figure draws it beside ours.
PAPER_COLOUR = "#7F7F7F"


def label(name: str) -> str:
    """The short display name of a strategy (``/a/b/my.py:Cls`` -> ``my.Cls``)."""
    from climb.strategies.registry import strategy_label

    return strategy_label(str(name))


def strategy_colour(name: str) -> str:
    """Hex colour of one strategy (a built-in name, a label or a full reference)."""
    short = label(name)
    if short in BUILTIN_COLOURS:
        return BUILTIN_COLOURS[short]
    h = int.from_bytes(hashlib.sha256(short.encode()).digest()[:4], "big")
    return OTHER_COLOURS[h % len(OTHER_COLOURS)]


def strategy_colours(names: list[str]) -> dict[str, str]:
    """Name -> colour for the strategies of one figure: `strategy_colour`, except that a
    non-built-in strategy whose colour is already taken gets the next free one."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for n in sorted(names, key=lambda n: (label(n) not in BUILTIN_COLOURS, label(n))):
        c = strategy_colour(n)
        if c in used and label(n) not in BUILTIN_COLOURS:
            free = [o for o in OTHER_COLOURS if o not in used]
            c = free[0] if free else c
        out[n] = c
        used.add(c)
    return out


def rgb255(hex_colour: str) -> tuple[int, int, int]:
    """``"#0072B2"`` -> (0, 114, 178) (rerun takes 0–255 channels)."""
    h = hex_colour.lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)
