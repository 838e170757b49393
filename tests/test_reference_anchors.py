"""Every anchor of docs/reference.md cited in the code, the tests and README exists in the document."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reference.md"
CITE = re.compile(r"docs/reference\.md#([A-Za-z0-9_-]+)")


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def anchors(text: str) -> set[str]:
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.M)}


def citations() -> dict[str, list[str]]:
    found = {}
    files = [ROOT / "README.md", *ROOT.glob("src/**/*.py"), *ROOT.glob("verification/**/*.py"),
             *ROOT.glob("tests/**/*.py")]
    for f in files:
        for m in CITE.finditer(f.read_text(encoding="utf-8")):
            found.setdefault(m.group(1), []).append(str(f.relative_to(ROOT)))
    return found


def test_slug_rules():
    assert _slug("Natural boundary condition") == "natural-boundary-condition"
    assert _slug("E10") == "e10"
    assert anchors("# A b\ntext\n## E4\n### Weak forms, again\n") == {"a-b", "e4", "weak-forms-again"}


def test_every_cited_anchor_exists():
    have = anchors(DOC.read_text(encoding="utf-8"))
    cited = citations()
    assert len(cited) >= 10  # the code does cite the document (the scan is not vacuous)
    missing = {a: files for a, files in cited.items() if a not in have}
    assert not missing, f"anchors cited but not in docs/reference.md: {missing}"


def test_every_erratum_has_its_anchor():
    have = anchors(DOC.read_text(encoding="utf-8"))
    assert {f"e{i}" for i in range(1, 11)} <= have
    assert {"conventions", "weak-forms", "paper", "variational", "natural-boundary-condition"} <= have


def test_no_reference_to_the_papers_notes_file():
    stale = [str(f.relative_to(ROOT)) for f in [ROOT / "README.md", *ROOT.glob("src/**/*.py"),
                                                 *ROOT.glob("verification/**/*.py")]
             if "NOTES.md" in f.read_text(encoding="utf-8")]
    assert not stale


def test_document_ships_as_package_data():
    """``deafm/reference.md`` (a symlink in the source tree) is what the wheel carries."""
    from importlib.resources import files

    assert (files("deafm") / "reference.md").read_text(encoding="utf-8") == DOC.read_text(encoding="utf-8")
