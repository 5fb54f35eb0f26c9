#!/usr/bin/env bash
# Install Debian's Chromium for the browser test (tests/replay/test_browser.py) and the
# replay screenshot script (python -m climb.replay.screenshot). Run as root; idempotent.
# The Python `playwright` package drives /usr/bin/chromium directly: never run
# `playwright install` (it would download a browser of its own).
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
    echo "install-browser: /usr/bin/chromium already present: $(/usr/bin/chromium --version 2>/dev/null || true)"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install-browser: /usr/bin/chromium is missing and this is not root; run as root:" >&2
    echo "    apt-get update && apt-get install -y chromium" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y chromium
/usr/bin/chromium --version
