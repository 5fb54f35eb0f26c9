"""A replayed trial in a real browser: Debian's Chromium, headless, driven by playwright.

Serves the synthetic trial on 127.0.0.1 (free ports), loads the rerun web viewer, and
checks that the 3D view and the S panel are drawn (pixel variety in both regions, not a
blank canvas). Skipped, saying why, when Chromium or playwright is missing: install the
browser with `.ci/install-browser.sh` (as root).
"""

from __future__ import annotations

import importlib.util

import pytest

from climb.replay.rerun_io import SERIES_RGBA
from climb.replay.screenshot import (CHROMIUM, REGION_3D, REGION_S, colour_pixels, region_stats,
                               screenshot_trial)

#: The synthetic robot body's colour (climb/testing/replay_trial.py: rgb 0.9 0.5 0.1).
ROBOT_RGB = (230, 128, 26)


def _skip_without_browser() -> None:
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not found: run .ci/install-browser.sh (as root) to install "
                    "Debian's Chromium for the browser test")
    if importlib.util.find_spec("playwright") is None:
        pytest.skip("the playwright package is missing: pip install -e '.[test]' "
                    "(then .ci/install-browser.sh for Chromium)")


@pytest.mark.browser
def test_web_viewer_draws_the_3d_view_and_the_s_panel(trial_path, tmp_path):
    _skip_without_browser()
    png = tmp_path / "replay.png"
    # The viewer draws when the machine lets it (20 s on a quiet one, longer beside other
    # jobs): screenshots are taken until the page shows what this test asserts, for up to
    # 5 minutes, instead of one after a fixed wait (issue 33 item 1).
    stats = screenshot_trial(trial_path, png, wait_s=300.0, timeout_s=300.0, ready=_shows_the_trial,
                             log_path=tmp_path / "rerun.log")
    assert png.stat().st_size > 10_000
    assert stats["3d"].drawn, f"3D view looks blank: {stats['3d']}"
    assert stats["s"].drawn, f"S panel looks blank: {stats['s']}"
    assert _shows_the_data(png)


def _shows_the_data(png) -> bool:
    """The robot body in the 3D view, the S line (more than its legend dot) in the S panel."""
    return (colour_pixels(png, REGION_3D, ROBOT_RGB, tol=60) > 1000
            and colour_pixels(png, REGION_S, SERIES_RGBA["s"]) > 300)


def _shows_the_trial(png) -> bool:
    return (region_stats(png, REGION_3D).drawn and region_stats(png, REGION_S).drawn
            and _shows_the_data(png))


def test_region_check_tells_blank_from_drawn(tmp_path):
    """The blank-canvas check itself: one flat colour fails, a drawn pattern passes."""
    from PIL import Image, ImageDraw

    flat = tmp_path / "flat.png"
    Image.new("RGB", (200, 100), (30, 30, 30)).save(flat)
    assert not region_stats(flat, REGION_3D).drawn and not region_stats(flat, REGION_S).drawn
    drawn = tmp_path / "drawn.png"
    im = Image.new("RGB", (200, 100), (255, 255, 255))
    d = ImageDraw.Draw(im)
    for i in range(0, 200, 7):
        d.line([(i, 0), (200 - i, 100)], fill=(i, 255 - i, (3 * i) % 255), width=2)
    im.save(drawn)
    assert region_stats(drawn, REGION_3D).drawn and region_stats(drawn, REGION_S).drawn
