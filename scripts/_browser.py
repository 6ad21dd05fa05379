"""Shared by the HTML scripts: find the system Chromium and drive it headless with Playwright.

Playwright's own browser download is not used: the scripts (like
``tests/test_report_html_browser.py``) launch the Chromium found first among
``PLANARGRASP_CHROMIUM``, ``chromium``, ``chromium-browser`` and ``/usr/bin/chromium``
(Debian's ``chromium`` package). ``python -m pip install ".[browser]"`` installs Playwright.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys

#: Chromium as root in a container: no sandbox, no GPU, none of its own network traffic.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]  # fmt: skip


def chromium_executable() -> str:
    """Return the path of the Chromium to drive; exit with the reason when there is none.

    Returns
    -------
    str
        An executable.
    """
    named = os.environ.get("PLANARGRASP_CHROMIUM")
    for name in [named] if named else ["chromium", "chromium-browser", "/usr/bin/chromium"]:
        found = shutil.which(name)
        if found:
            return found
    where = f"PLANARGRASP_CHROMIUM={named!r} is not an executable" if named else "no Chromium"
    sys.exit(f"{where}: apt-get install chromium (or set PLANARGRASP_CHROMIUM)")


@contextlib.contextmanager
def chromium():
    """Yield a headless Chromium (a Playwright ``Browser``), closed at the end.

    Yields
    ------
    playwright.sync_api.Browser
    """
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sys.exit('Playwright is not installed: python -m pip install ".[browser]"')
    exe = chromium_executable()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()
