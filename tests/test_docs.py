"""The documentation holds together: every relative link resolves, nothing speaks of how the
project was developed, and nothing points outside the repository for its design."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    missing = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+://", target) or target.startswith("#"):
            continue
        path = (page.parent / target.split("#")[0]).resolve()
        if not path.exists():
            missing.append(target)
    assert not missing, f"{page.name} links to missing files: {missing}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_development_history(page):
    text = page.read_text()
    diary = re.findall(r"[^.\n]*\b(?:session|issue \d+|deliver \d+)\b[^.\n]*", text,
                       flags=re.I)
    assert not diary, f"{page.name} speaks of the development: {diary[:3]}"


def test_no_reference_to_an_outside_design_file():
    offenders = [str(p.relative_to(ROOT)) for p in [*PAGES, *ROOT.glob("qpforce/**/*.py")]
                 if "DESIGN.md" in p.read_text()]
    assert not offenders, f"these refer to a DESIGN.md outside the repository: {offenders}"


def test_readme_is_user_sized():
    lines = (ROOT / "README.md").read_text().count("\n")
    assert lines <= 300, f"the README has {lines} lines; detail belongs in docs/"
