"""The documentation site builds with warnings as errors, has the pages a reader looks for (one per env id, per
benchmark task, per study's report, per module), and no internal link or image of it points nowhere."""

from __future__ import annotations

import json
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

from ropesway_gym.experiments import catalog
from ropesway_gym.experiments.bench import BENCH

ROOT = Path(__file__).resolve().parents[1]


class _Links(HTMLParser):
    """The page's ids, and its links (``a href``) and images (``img src``)."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(str(a["id"]))
        if tag == "a" and a.get("href"):
            self.links.append(str(a["href"]))
        if tag == "img" and a.get("src"):
            self.links.append(str(a["src"]))
        self.tables += tag == "table"


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(errors="replace"))
    return p


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    build = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "docs", str(out)],
                           capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-6000:]
    return out


def test_the_site_has_the_pages_a_reader_looks_for(site: Path) -> None:
    pages = ["index", "getting-started", "environment", "model", "building", "car-trip", "references",
             "leaderboard", "reproduction", "learned", "training", "speed", "faults", "architecture", "changelog",
             "generated/envs/index", "generated/envs/docstring", "generated/tasks/index", "generated/results/index",
             "generated/api/index"]  # fmt: skip
    pages += [f"generated/envs/{r['id']}" for r in catalog.env_ids()]
    pages += [f"generated/tasks/{n}" for n in BENCH]
    pages += [f"generated/results/{p.stem}" for p in catalog.RESULTS.glob("*.md")]
    pages += [f"generated/api/{m}" for m in catalog.modules()]
    missing = [p for p in pages if not (site / f"{p}.html").is_file()]
    assert not missing, missing
    assert len(pages) > 100


def test_no_internal_link_or_image_points_nowhere(site: Path) -> None:
    parsed = {p: _parse(p) for p in site.rglob("*.html")}
    broken = []
    for page, links in parsed.items():
        for href in links.links:
            url = urlsplit(href)
            if url.scheme or url.netloc or href.startswith("mailto:"):
                continue
            target = (page.parent / unquote(url.path)).resolve() if url.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                broken.append(f"{page.relative_to(site)} -> {href}")
            elif url.fragment and target.suffix == ".html":
                ids = parsed[target].ids if target in parsed else _parse(target).ids
                if unquote(url.fragment) not in ids:
                    broken.append(f"{page.relative_to(site)} -> {href} (no such anchor)")
    assert not broken, broken[:20]


def test_the_leaderboard_page_shows_the_table_and_its_figure(site: Path) -> None:
    page = _parse(site / "leaderboard.html")
    assert page.tables >= 1 + len(BENCH)  # the summary and one table per task
    assert any(src.endswith("leaderboard.png") for src in page.links)
    text = (site / "leaderboard.html").read_text()
    assert "negative stiffness" in text and "decay_1m" in text


def test_each_task_page_gives_its_leaderboard_rows(site: Path) -> None:
    for name in BENCH:
        text = (site / "generated" / "tasks" / f"{name}.html").read_text()
        assert "best passive" in text and "<table" in text, name
    # the tasks with an oracle result give it, with a link to the ceiling's report
    text = (site / "generated" / "tasks" / "paper_disturbed.html").read_text()
    assert "The semi-active ceiling" in text and "results/ceiling.html" in text


def test_a_task_page_gives_its_ceiling_results(tmp_path: Path) -> None:
    """One row per oracle result of ``ceiling.json`` on the task (not its quick runs, not other tasks'); none
    without one."""
    result = {"task": "wind_1200s", "metric": "steady_rms", "horizon_s": 10.0, "seeds": [1, 2], "mean": 3.275,
              "mean_damping": [9e5, 1e6], "forecast": "exact", "measure": "first"}  # fmt: skip
    path = tmp_path / "ceiling.json"
    path.write_text(json.dumps({"results": [result, {**result, "quick": True, "mean": 9.0},
                                            {**result, "task": "decay_1m", "mean": 8.0}]}))  # fmt: skip
    lines = catalog.ceiling_lines("wind_1200s", path)
    rows = [line for line in lines if line.startswith("| exact")]
    assert rows == ["| exact | first | 10 | 2 | 3.275 | 950 |"]
    assert catalog.ceiling_lines("paper_ood", path) == [] and catalog.ceiling_lines("x", tmp_path / "none") == []


def test_the_api_reference_documents_the_public_names(site: Path) -> None:
    text = (site / "generated" / "api" / "ropesway_gym.config.html").read_text()
    assert 'id="ropesway_gym.config.EnvConfig"' in text
    text = (site / "generated" / "api" / "ropesway_gym.control.policies.html").read_text()
    assert 'id="ropesway_gym.control.policies.make_reference"' in text
