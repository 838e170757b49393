"""Atomic writes and JSON conversion."""

import json
import os
import stat

import numpy as np
import pytest

from deafm.io import atomic_write_text, dump_json, to_jsonable


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    atomic_write_text(target, "first")
    atomic_write_text(target, "second")
    assert target.read_text() == "second"
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]
    # ordinary permissions (umask applied), not mkstemp's 0600
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask


def test_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "old")
    with pytest.raises(AttributeError):
        atomic_write_text(target, None)  # encode fails before anything is written
    assert target.read_text() == "old"
    assert len(list(tmp_path.iterdir())) == 1


def test_json_conversion_of_numpy_and_non_finite():
    obj = {"a": np.arange(3), "b": np.float64(1.5), "c": float("inf"), "d": (np.bool_(True), 2 + 1j)}
    text = dump_json(obj)
    back = json.loads(text)
    assert back == {"a": [0, 1, 2], "b": 1.5, "c": "inf", "d": [True, {"re": 2.0, "im": 1.0}]}
    assert to_jsonable(np.int64(4)) == 4 and isinstance(to_jsonable(np.int64(4)), int)
