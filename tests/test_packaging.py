"""What the wheel installs, read from pyproject.toml (no wheel is built here): the folder
verification/ installs as ``deafm_verify``, never as a top-level ``verification`` (a PyPI project
of that name exists, issue 19); every folder holding an ``__init__.py`` is a listed package, so
none is left out of the wheel; no module imports the old name.

Checked by hand once (issue 19): ``pip wheel --no-deps`` gave the top-level names deafm, deafm_fe,
deafm_rom, deafm_verify and the dist-info, and ``deafm verify --quick --only mms`` passed from that
wheel in a fresh virtual environment, run outside the checkout.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())
SETUPTOOLS = CONFIG["tool"]["setuptools"]


def _folder(package: str) -> Path:
    """The folder setuptools takes ``package`` from (the longest package-dir prefix)."""
    dirs = SETUPTOOLS["package-dir"]
    parts = package.split(".")
    for n in range(len(parts), 0, -1):
        head = ".".join(parts[:n])
        if head in dirs:
            return ROOT / dirs[head] / Path(*parts[n:])
    return ROOT / dirs[""] / Path(*parts)


def _on_disk() -> set[str]:
    """The package names of every folder with an __init__.py, under the names they install as."""
    roots = {name: ROOT / d for name, d in SETUPTOOLS["package-dir"].items() if name}
    out = set()
    for init in (ROOT / SETUPTOOLS["package-dir"][""]).rglob("__init__.py"):
        out.add(".".join(init.parent.relative_to(ROOT / SETUPTOOLS["package-dir"][""]).parts))
    for name, folder in roots.items():
        for init in folder.rglob("__init__.py"):
            out.add(".".join((name, *init.parent.relative_to(folder).parts)))
    return out


def test_no_top_level_verification_is_installed():
    packages = SETUPTOOLS["packages"]
    assert isinstance(packages, list), "packages must be listed (a find would install verification/ by its folder name)"
    tops = {p.split(".")[0] for p in packages}
    assert "verification" not in tops and tops == {"deafm", "deafm_rom", "deafm_fe", "deafm_verify"}, tops
    assert SETUPTOOLS["package-dir"]["deafm_verify"] == "verification"
    commands = CONFIG["project"]["entry-points"]["deafm.commands"]
    assert commands["verify"] == "deafm_verify.cli:register"
    assert not any(v.split(".")[0] == "verification" for v in commands.values())


def test_every_package_folder_is_listed_and_every_listed_one_exists():
    listed = set(SETUPTOOLS["packages"])
    assert all((_folder(p) / "__init__.py").is_file() for p in listed), listed
    assert _on_disk() == listed  # a new subpackage left out of the list would be missing from the wheel


def test_no_module_imports_the_old_name():
    bad = []
    for path in sorted([*ROOT.glob("src/**/*.py"), *ROOT.glob("verification/**/*.py"), *ROOT.glob("tests/**/*.py"),
                        *ROOT.glob("tools/**/*.py")]):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            bad += [f"{path.relative_to(ROOT)}:{node.lineno}" for n in names if n.split(".")[0] == "verification"]
    assert not bad, bad
