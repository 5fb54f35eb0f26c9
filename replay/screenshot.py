"""Screenshot a replayed trial in a real browser (Debian's Chromium, headless, playwright).

    python -m climb.replay.screenshot data/runs/one.mcap docs/replay.png [--at SECONDS]

serves the trial on 127.0.0.1 (`replay.serve.Server`, free ports), opens the rerun web
viewer in Chromium (``/usr/bin/chromium``, software WebGL via SwiftShader, never a
browser downloaded by ``playwright install``), waits for it to draw, saves the PNG and
checks that the 3D view and the S panel are not blank. The browser test
(tests/replay/test_browser.py) runs the same `capture`.

Install the browser with ``.ci/install-browser.sh`` (as root: apt-get install chromium).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from climb.errors import ReplayError

CHROMIUM = Path("/usr/bin/chromium")
#: Flags from /work/shared/notes/browser-replay.md: headless, no network extras, SwiftShader.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = (1400, 800)
#: Seconds between screenshots while waiting for a `ready` condition (`capture`).
POLL_S = 2.0

#: Regions of the screenshot (fractions of width/height: left, top, right, bottom) where the
#: default layout puts the 3D view and the S panel (replay.layout.default_layout, with the
#: blueprint and selection panels collapsed).
REGION_3D = (0.05, 0.12, 0.55, 0.62)
REGION_S = (0.64, 0.08, 0.97, 0.20)


@dataclass(frozen=True)
class RegionStats:
    """Pixel variety of one crop: distinct colours (quantised to 4 bits) and spread."""

    distinct_colours: int
    luminance_std: float

    @property
    def drawn(self) -> bool:
        """Not a blank canvas: some variety of colour and brightness."""
        return self.distinct_colours >= 8 and self.luminance_std >= 4.0


def region_stats(png: Path, box: tuple[float, float, float, float]) -> RegionStats:
    """Pixel variety of the crop `box` (fractions) of the image `png`."""
    import numpy as np
    from PIL import Image

    with Image.open(png) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=np.int32)
    h, w, _ = rgb.shape
    x0, y0, x1, y1 = (int(box[0] * w), int(box[1] * h), int(box[2] * w), int(box[3] * h))
    crop = rgb[y0:y1, x0:x1]
    q = (crop >> 4).reshape(-1, 3)
    distinct = len(np.unique(q[:, 0] * 256 + q[:, 1] * 16 + q[:, 2]))
    lum = 0.299 * crop[..., 0] + 0.587 * crop[..., 1] + 0.114 * crop[..., 2]
    return RegionStats(int(distinct), float(lum.std()))


def colour_pixels(png: Path, box: tuple[float, float, float, float],
                  rgb: tuple[int, int, int], tol: int = 40) -> int:
    """How many pixels of the crop `box` are within `tol` (per channel) of colour `rgb`."""
    import numpy as np
    from PIL import Image

    with Image.open(png) as im:
        arr = np.asarray(im.convert("RGB"), dtype=np.int32)
    h, w, _ = arr.shape
    crop = arr[int(box[1] * h):int(box[3] * h), int(box[0] * w):int(box[2] * w)].reshape(-1, 3)
    return int((np.abs(crop - np.asarray(rgb)).max(axis=1) < tol).sum())


def time_bar(png: Path) -> tuple[int, int, int] | None:
    """(x_start, x_end, y) in pixels of the time panel's bar (the collapsed time panel at
    the bottom: a dark horizontal bar from the first to the last recorded time), or None."""
    import numpy as np
    from PIL import Image

    with Image.open(png) as im:
        lum = np.asarray(im.convert("L"), dtype=np.int32)
    h, w = lum.shape
    best = None
    for y in range(int(0.95 * h), h):
        dark = np.flatnonzero(lum[y, : int(0.9 * w)] < 60)
        if not len(dark):
            continue
        runs = np.split(dark, np.flatnonzero(np.diff(dark) > 1) + 1)  # contiguous dark runs
        run = max(runs, key=len)
        if len(run) > 0.4 * w and (best is None or len(run) > best[3]):
            best = (int(run[0]), int(run[-1]), y, len(run))
    return None if best is None else best[:3]


def capture(url: str, out_png: Path, *, wait_s: float = 25.0, timeout_s: float = 90.0,
            viewport: tuple[int, int] = VIEWPORT, executable: Path = CHROMIUM,
            at_fraction: float | None = None,
            ready: Callable[[Path], bool] | None = None) -> Path:
    """Open `url` in headless Chromium, let the viewer draw for `wait_s`, save `out_png`.

    `ready`: instead of one fixed wait, screenshot every `POLL_S` until ``ready(out_png)``
    holds, for at most `wait_s` (the last screenshot stays when it never does): the viewer
    takes as long as the machine's load makes it, and a caller that knows what a drawn
    page looks like waits for exactly that. `at_fraction` (0-1): first move the time
    cursor there (a click on the time bar, which spans the recording), then screenshot.
    Every wait is bounded: page load by `timeout_s`, the canvas by `timeout_s`.
    """
    if not executable.exists():
        raise ReplayError(f"{executable}: Chromium is not installed; run .ci/install-browser.sh "
                          "(as root: apt-get install -y chromium)")
    try:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise ReplayError("the playwright package is missing: pip install -e '.[test]'") from exc
    out_png.parent.mkdir(parents=True, exist_ok=True)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(executable), headless=True,
                                         args=CHROMIUM_ARGS, timeout=timeout_s * 1000)
            try:
                page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
                page.goto(url, wait_until="load", timeout=timeout_s * 1000)
                page.wait_for_selector("canvas", state="attached", timeout=timeout_s * 1000)
                if ready is None:
                    time.sleep(wait_s)
                    page.screenshot(path=str(out_png), timeout=timeout_s * 1000)
                else:
                    give_up = time.monotonic() + wait_s
                    while True:
                        page.screenshot(path=str(out_png), timeout=timeout_s * 1000)
                        if ready(out_png) or time.monotonic() >= give_up:
                            break
                        time.sleep(POLL_S)
                if at_fraction is not None:
                    bar = time_bar(out_png)
                    if bar is None:
                        raise ReplayError(f"{url}: no time bar found to move the time cursor")
                    x0, x1, y = bar
                    page.mouse.click(x0 + at_fraction * (x1 - x0), y)
                    time.sleep(3.0)
                    page.screenshot(path=str(out_png), timeout=timeout_s * 1000)
            finally:
                browser.close()
    except PlaywrightError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ReplayError(f"browser screenshot of {url} failed: {first}") from exc
    return out_png


def screenshot_trial(mcap: Path, out_png: Path, *, wait_s: float = 25.0,
                     log_path: Path | None = None, at_s: float | None = None,
                     ready: Callable[[Path], bool] | None = None,
                     timeout_s: float = 90.0) -> dict[str, RegionStats]:
    """Serve `mcap` on 127.0.0.1, screenshot it (at simulation time `at_s`, else at the
    end, where the viewer opens), return the pixel stats of both regions. `ready`,
    `wait_s`, `timeout_s`: as `capture` (with `ready`, `wait_s` is the longest wait)."""
    from climb.replay.load import load_replay
    from climb.replay.serve import Server, free_port

    data = load_replay(mcap)
    fraction = None
    if at_s is not None:
        end_s = data.end_t_ns / 1e9
        if not 0 <= at_s <= end_s:
            raise ReplayError(f"--at {at_s}: outside the recording (0 to {end_s:.2f} s)")
        fraction = at_s / end_s if end_s > 0 else 0.0
    with Server(web_port=free_port(), grpc_port=free_port(), log_path=log_path,
                startup_timeout_s=max(30.0, timeout_s)) as server:
        server.send(data)
        capture(server.url, out_png, wait_s=wait_s, timeout_s=timeout_s, at_fraction=fraction,
                ready=ready)
    return {"3d": region_stats(out_png, REGION_3D), "s": region_stats(out_png, REGION_S)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m climb.replay.screenshot", description=__doc__.split("\n")[0])
    ap.add_argument("mcap", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--wait", type=float, default=25.0, help="seconds to let the viewer draw")
    ap.add_argument("--at", type=float, default=None, metavar="SECONDS",
                    help="simulation time to show (default: the end, where the viewer opens)")
    args = ap.parse_args(argv)
    try:
        stats = screenshot_trial(args.mcap, args.png, wait_s=args.wait, at_s=args.at)
    except ReplayError as exc:
        print(f"climb.replay.screenshot: error: {exc}", file=sys.stderr)
        return 2
    for name, st in stats.items():
        print(f"{name}: {st.distinct_colours} colours, luminance std {st.luminance_std:.1f}, "
              f"{'drawn' if st.drawn else 'BLANK'}")
    print(args.png)
    return 0 if all(st.drawn for st in stats.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
