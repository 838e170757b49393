"""The dependency floors in pyproject.toml are the versions .ci/run tests (.ci/floors.txt)."""

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _pins():
    pins = {}
    for line in (ROOT / ".ci" / "floors.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            pins[name.strip().lower()] = version.strip()
    return pins


def test_floors_are_the_tested_versions():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = meta["dependencies"] + meta["optional-dependencies"]["test"]
    floors = {}
    for r in reqs:
        m = re.fullmatch(r"([A-Za-z0-9_.-]+)(\[([A-Za-z0-9_,.-]+)\])?>=([0-9][0-9A-Za-z.]*)", r.strip())
        assert m, f"requirement {r!r} must be 'name>=floor' or 'name[extra]>=floor'"
        floors[m.group(1).lower()] = m.group(4)
        for extra in (m.group(3) or "").split(","):  # dask[distributed]: the extra is pinned alike
            if extra:
                floors[extra.lower()] = m.group(4)
    assert floors == _pins()
