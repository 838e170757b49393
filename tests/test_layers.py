"""The import graph has floors: deafm (core) -> deafm_rom, deafm_fe -> deafm_verify (the folder verification/).

Every import statement in every module (top level or inside a function) is read with ``ast``; a
module may import its own package and the floors below it, never a floor above or its sibling.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"deafm": ROOT / "src" / "deafm", "deafm_rom": ROOT / "src" / "deafm_rom",
            "deafm_fe": ROOT / "src" / "deafm_fe", "deafm_verify": ROOT / "verification"}
ALLOWED = {"deafm": {"deafm"}, "deafm_rom": {"deafm", "deafm_rom"}, "deafm_fe": {"deafm", "deafm_fe"},
           "deafm_verify": {"deafm", "deafm_rom", "deafm_fe", "deafm_verify"}}


def imported_packages(path: Path, package: str) -> set[tuple[str, int]]:
    """(top-level project package, line) for each import in ``path``; relative imports resolve to
    ``package`` (they cannot leave it: the packages are not nested)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {(a.name.split(".")[0], node.lineno) for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            out.add((package if node.level else (node.module or "").split(".")[0], node.lineno))
    return {(name, line) for name, line in out if name in PACKAGES}


def test_scanner_sees_lazy_and_relative_imports(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("from . import x\ndef f():\n    import deafm_fe.beam\n    from deafm_verify.checks import Check\n")
    assert imported_packages(src, "deafm_rom") == {("deafm_rom", 1), ("deafm_fe", 3), ("deafm_verify", 4)}


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_no_import_upward_or_sideways(package):
    bad = []
    files = sorted(PACKAGES[package].rglob("*.py"))
    assert files, f"no modules found for {package}"
    for path in files:
        for name, line in imported_packages(path, package):
            if name not in ALLOWED[package]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "\n".join(bad)
