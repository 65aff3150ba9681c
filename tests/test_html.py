"""index.html: a run's page from its results.json and the files in its folder (relative links only)."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

from d2a_bench.evaluation.html import write_page

REPO = Path(__file__).resolve().parents[1]


class Elements(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def test_page_has_the_summary_every_case_and_its_videos(tmp_path):
    """One row per case, the summary table, a video element where the run holds a case's MP4 (with
    its GIF as the fallback), only relative links, no script from elsewhere."""
    results = json.loads((REPO / "benchmarks/results/ours/smoke.json").read_text())
    run = tmp_path / "run"
    first = results["cases"][0]["case_id"]
    (run / "cases" / first).mkdir(parents=True)
    for name in ("generated.mp4", "generated.gif", "replay.mp4", "reference.png"):
        (run / "cases" / first / name).write_bytes(b"x")
    page = write_page([(run, results)], tmp_path / "report", plot_file="results.png")
    parser = Elements()
    parser.feed(page.read_text())
    rows = [a for t, a in parser.tags if t == "tr" and "data-reason" in a]
    assert len(rows) == results["n_cases"]
    assert {a["data-reason"] for a in rows} >= {"success"}
    videos = [t for t, _ in parser.tags if t == "video"]
    sources = [a["src"] for t, a in parser.tags if t == "source"]
    assert len(videos) == 2 and all(s.startswith("../run/cases/") for s in sources)
    links = [
        a.get("src") or a.get("href") for t, a in parser.tags if t in ("img", "source", "script", "link")
    ]
    assert all(link is None or "://" not in link for link in links)
    assert ("table", {"id": "summary"}) in parser.tags and ("table", {"id": "cases"}) in parser.tags
