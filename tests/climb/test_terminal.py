"""climb.terminal.printable: the one sanitizer every command prints file-derived text through."""

import pytest

from climb.terminal import printable


@pytest.mark.parametrize("raw, shown", [
    ("run\x1b[2J.mcap", "run\\x1b[2J.mcap"),      # a terminal escape (ESC)
    ("a\x9bb", "a\\x9bb"),                        # a C1 control (CSI on some terminals)
    ("x\u202eyz", "x\\u202eyz"),                  # a bidirectional override
    ("nul\x00bell\x07cr\r", "nul\\x00bell\\x07cr\\r"),
    ("two\nlines\ttab", "two\\nlines\\ttab"),    # one line unless lines=True
    ("café 中 ✓", "café 中 ✓"),                    # printable text stays as it is
])
def test_printable_escapes_what_a_terminal_would_act_on(raw, shown):
    assert printable(raw) == shown
    assert printable(raw).isprintable()


def test_lines_keeps_newlines_and_tabs_only():
    assert printable("a\tb\nc\x1b[31m\r", lines=True) == "a\tb\nc\\x1b[31m\\r"
