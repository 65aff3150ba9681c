"""The run page in a real browser: headless Chromium opens the index.html of a smoke run."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from d2a_bench.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def chromium(*args: str) -> subprocess.CompletedProcess:
    assert CHROMIUM is not None
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--autoplay-policy=no-user-gesture-required"]
    return subprocess.run([CHROMIUM, *flags, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium on this machine (Debian: apt-get install chromium)")
def test_smoke_run_page_plays_in_chromium(tmp_path):
    """The DOM after the page's scripts ran: the summary table, one row per case of the smoke
    suite, and at least one video element that played; and a screenshot of it."""
    out = tmp_path / "smoke"
    assert (
        main(["evaluate", "--method", "oracle", "--suite", "smoke", "--out", str(out), "--workers", "2"]) == 0
    )
    page = (out / "index.html").as_uri()
    dom = chromium("--virtual-time-budget=5000", "--dump-dom", page).stdout
    assert 'id="summary"' in dom and 'id="cases"' in dom
    assert len(re.findall(r"<tr data-reason=", dom)) == 10
    assert re.search(r"<video[^>]*data-playing=\"1\"", dom), "no video played"
    shot = tmp_path / "page.png"
    chromium("--virtual-time-budget=3000", "--window-size=1400,1000", f"--screenshot={shot}", page)
    assert shot.is_file() and shot.stat().st_size > 10_000
