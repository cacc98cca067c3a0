"""Open a page in headless Chromium: console errors, images that do not decode, layout facts.

The page is copied with a small script injected at the top of ``<head>``; it records
error events (script errors and resources that fail to load or decode) and
``console.error`` calls, and on ``load`` writes its findings as JSON into the document
title, which ``chromium --headless --dump-dom`` prints. A second run takes a screenshot.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--disable-dev-shm-usage",
]

PROBE = "<script>\n" + (Path(__file__).parent / "probe.js").read_text() + "</script>\n"
#: Headless Chromium's narrowest window (px); a narrower viewport is a frame of that width.
MIN_WINDOW = 500


def _framed(page: str, width: int, height: int) -> str:
    """``page`` inside an ``<iframe srcdoc>`` of ``width`` px: a phone-width viewport.

    The frame shares the outer page's origin, so the probe can write its findings into
    the outer page's title.
    """
    return (
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>frame</title></head>'
        '<body style="margin:0">'
        f'<iframe style="border:0;width:{width}px;height:{height}px" srcdoc="{html.escape(page)}">'
        "</iframe></body></html>"
    )


def find_chromium() -> str | None:
    """The path of a Chromium binary, or None."""
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(binary: str, args: list[str], profile: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, HOME=profile)
    return subprocess.run(
        [binary, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )


def probe_page(
    page: Path, screenshot: Path | None = None, *, width: int = 1280, height: int = 2600
) -> dict[str, Any]:
    """Load ``page`` in headless Chromium and return what the probe found.

    Keys: ``images``, ``bad_images``, ``errors``, ``headings``, ``th``, ``td``,
    ``viewport``, ``toc``, ``scripts`` (scripts of the page itself, the probe excluded),
    ``overflow`` (the page is wider than the window), ``inner_width`` and
    ``scroll_width`` (px), ``header_width`` (right edge of the header's widest part) and
    ``ref_cells`` (the paper's cells: their left and right edges and those of their
    scrolling table box, and the box's ``overflow-x``). A ``width`` under
    :data:`MIN_WINDOW` (a phone) loads the page in a frame that wide.
    """
    binary = find_chromium()
    if binary is None:
        raise RuntimeError("no chromium installed")
    text = Path(page).read_text(encoding="utf-8")
    probed = re.sub(r"<head>", "<head>\n" + PROBE, text, count=1)
    window = max(width, MIN_WINDOW)
    if width < MIN_WINDOW:
        probed = _framed(probed, width, height)
    with tempfile.TemporaryDirectory(prefix="probe-") as tmp:
        copy = Path(tmp) / "page.html"
        copy.write_text(probed, encoding="utf-8")
        profile = str(Path(tmp) / "profile")
        res = _run(
            binary,
            ["--virtual-time-budget=10000", f"--window-size={window},{height}", "--dump-dom", copy.as_uri()],
            profile,
        )
        m = re.search(r"<title>PROBE:(.*?)</title>", res.stdout, re.S)
        if m is None:
            raise AssertionError(f"the probe did not run (rc {res.returncode}): {res.stderr[-2000:]}")
        found = json.loads(html.unescape(m.group(1)))
        found["scripts"] -= 1
        if screenshot is not None:
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            shown = Path(page).resolve().as_uri()
            if width < MIN_WINDOW:
                (Path(tmp) / "framed.html").write_text(_framed(text, width, height), encoding="utf-8")
                shown = (Path(tmp) / "framed.html").as_uri()
            args = [
                f"--screenshot={screenshot}",
                f"--window-size={window},{height}",
                "--virtual-time-budget=10000",
                shown,
            ]
            shot = _run(binary, args, profile)
            if not screenshot.is_file():
                raise AssertionError(f"no screenshot (rc {shot.returncode}): {shot.stderr[-2000:]}")
    return found
