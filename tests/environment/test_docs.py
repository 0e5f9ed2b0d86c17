"""The documentation holds together: every relative link of README.md and
docs/*.md resolves (file and heading), docs/index.md lists every page, the
README stays a newcomer's page, and the sweep file shown in docs/sweeps.md is
one the sweep command accepts."""

import re
from pathlib import Path

import pytest

from repro.sweeps.spec import sweep_from_dict

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
README_LINES = 300
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)


def _prose(page: Path) -> str:
    """The page without its fenced blocks (code is not linked)."""
    return FENCE.sub("", page.read_text())


def anchors(page: Path) -> set[str]:
    """The heading anchors of a Markdown page, as GitHub makes them."""
    found: set[str] = set()
    for heading in re.findall(r"^#+ (.+)$", _prose(page), re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        n, unique = 0, slug
        while unique in found:
            n += 1
            unique = f"{slug}-{n}"
        found.add(unique)
    return found


def _links(page: Path) -> list[str]:
    return [
        target
        for target in LINK.findall(_prose(page))
        if not re.match(r"[a-z]+:", target)  # http:, https:, mailto:
    ]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_resolves(page):
    for target in _links(page):
        path, _, anchor = target.partition("#")
        linked = (page.parent / path).resolve() if path else page
        assert linked.exists(), f"{page.name}: {target}"
        if anchor:
            assert linked.suffix == ".md", f"{page.name}: {target}"
            assert anchor in anchors(linked), f"{page.name}: {target}"


def test_the_anchors_are_made_as_github_makes_them(tmp_path):
    page = tmp_path / "p.md"
    page.write_text(
        "# Reproducing the paper: `nox -s reproduce`\n## The claims' counts\n"
        "## Size\n## Size\n```\n# not a heading\n```\n"
    )
    assert anchors(page) == {
        "reproducing-the-paper-nox--s-reproduce",
        "the-claims-counts",
        "size",
        "size-1",
    }


def test_the_index_lists_every_page_once():
    index = ROOT / "docs" / "index.md"
    listed = [t for t in _links(index) if t.endswith(".md")]
    pages = sorted(p.name for p in PAGES[1:] if p.name != "index.md")
    assert sorted(listed) == pages
    assert len(listed) == len(set(listed))


def test_the_readme_is_short_and_links_the_index():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_LINES
    assert "(docs/index.md)" in text


def test_the_example_sweep_files_are_accepted():
    import tomllib

    text = (ROOT / "docs" / "sweeps.md").read_text()
    grid, one_at_a_time = re.findall(r"^```toml\n(.*?)^```", text, re.M | re.S)
    sweep = sweep_from_dict(tomllib.loads(grid), "example")
    assert len(sweep.cells()) == 2 * 5 * 5 * 2  # scenario x gamma x theta_ev x speeds
    sweep = sweep_from_dict(tomllib.loads(one_at_a_time), "example")
    assert len(sweep.cells()) == 2 * (1 + 2 + 1)  # methods x (centre + knob values)


def test_every_benchmark_the_docs_name_exists_and_ci_runs_them_all():
    """`nox -s bench-smoke` (in .ci/run) runs all of `benchmarks/` and the
    profiler once at a tiny size, so each command the docs give is tried."""
    named = {
        path
        for page in PAGES
        for path in re.findall(r"benchmarks/[\w/]+\.py", page.read_text())
    }
    assert "benchmarks/profile_episode.py" in named
    for path in named:
        assert (ROOT / path).is_file(), path
    assert " bench-smoke" in (ROOT / ".ci" / "run").read_text()
    assert '"benchmarks/profile_episode.py"' in (ROOT / "noxfile.py").read_text()
