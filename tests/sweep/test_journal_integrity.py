"""Journal integrity (issue 18, Reliability): a lock on the journal, records bound to the sweep's
identity and validated on read, foreign or damaged journals refused with the file named.

Each test reproduces a probe of the issue: two sweeps on one ``--out``, a stale or unrelated lock,
a deleted ``manifest.json``, a second process opening a running sweep's journal, a record edited,
a NaN or a wrong shape in an "ok" record, an empty, truncated or random record, a plain array, a
list manifest, a journal owned by another user."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from deafm.sweeps import sweep
from deafm.sweeps.journal import LOCK_NAME, Journal, journal_dir

GRID = {"phi_dc": [0.0, 10.0]}


def _run(out, grid=GRID):
    return sweep("equilibrium", grid, model="rom", out=out, progress=None)


def _cli(out, capsys, grid="phi_dc=0,10"):
    from deafm.cli import main

    code = main(["sweep", "equilibrium", "--model", "rom", "--grid", grid, "--out", str(out), "--quiet"])
    return code, capsys.readouterr().err


def _identity(out, grid=GRID):
    """The identity the engine gives the journal of ``_run(out, grid)``."""
    from deafm.sweeps.engine import sweep_identity

    return sweep_identity("equilibrium", grid, model="rom")


# -- the lock ---------------------------------------------------------------------------------------
def test_a_second_sweep_on_a_journal_in_use_is_refused_naming_folder_and_holder(tmp_path):
    out = tmp_path / "a.nc"
    folder = journal_dir(out)
    holder = Journal(folder, _identity(out))  # a sweep of this grid, running
    try:
        for grid in (GRID, {"phi_dc": [0.0, 20.0]}):  # the same sweep or another one: both wait their turn
            with pytest.raises(ValueError) as exc:
                _run(out, grid)
            msg = str(exc.value)
            assert str(folder) in msg and "in use" in msg and f"pid {os.getpid()}" in msg
        assert not list(folder.glob("p*.npy"))  # the refused sweeps wrote nothing
    finally:
        holder.close()
    ds = _run(out)  # the lock is released with its holder
    assert (ds.status == "ok").all()


@pytest.mark.slow  # two command-line processes: ~14 s at load 11; the lock itself is tested above in-process
def test_two_sweeps_of_different_grids_started_together_on_one_out(tmp_path):
    # the probe of the issue, as two processes: exactly one sweep runs, the other is refused (in use,
    # or -- if the first was already done -- a different sweep); the journal holds one sweep's records
    from deafm.sweeps import load

    out = tmp_path / "race.nc"
    base = [sys.executable, "-m", "deafm.cli", "sweep", "equilibrium", "--model", "rom", "--out", str(out), "--quiet"]
    grids = ["phi_dc=0:150:6", "phi_dc=10:160:6"]
    procs = [subprocess.Popen(base + ["--grid", g], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for g in grids]
    try:
        results = [(p.wait(120), p.stderr.read()) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)
            p.stderr.close()
    codes = sorted(c for c, _ in results)
    assert codes == [0, 2], results
    err = next(e for c, e in results if c == 2)
    assert "in use by another sweep" in err or "different sweep" in err, err
    winner = grids[[c for c, _ in results].index(0)]
    ds = load(out)
    lo = float(winner.split("=")[1].split(":")[0])
    assert ds.phi_dc.values[0] == lo and (ds.status == "ok").all()
    j = Journal.open(journal_dir(out))
    assert all(j.read(i)["status"] == "ok" for i in range(6))  # every record bound to the winner's manifest


def test_a_lock_dies_with_its_holder_and_a_pid_in_the_file_does_not_block(tmp_path):
    out = tmp_path / "b.nc"
    folder = journal_dir(out)
    folder.mkdir()
    lock = folder / LOCK_NAME
    # a holder that is killed (SIGKILL: no clean-up of its own) while it holds the lock
    code = ("import fcntl, sys, time; f = open(sys.argv[1], 'a+'); fcntl.flock(f, fcntl.LOCK_EX); "
            "f.write('pid 999999'); f.flush(); print('locked', flush=True); time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(lock)], stdout=subprocess.PIPE, text=True)
    try:
        import select

        assert select.select([proc.stdout], [], [], 60)[0], "the lock holder did not start in 60 s"
        assert proc.stdout.readline().strip() == "locked"
        with pytest.raises(ValueError, match="in use"):
            _run(out)
        proc.kill()
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
        proc.stdout.close()
    assert (_run(out).status == "ok").all()  # the dead holder's lock is taken over
    # a lock file that names a live process (pid 1) but is not locked blocks nothing
    lock.write_text(json.dumps({"pid": 1, "host": os.uname().nodename}))
    assert (_run(out).status == "ok").all()  # returns: the lock is non-blocking and names no pid to wait on


def test_opening_a_journal_in_use_keeps_the_running_sweeps_temporary_files(tmp_path):
    out = tmp_path / "c.nc"
    folder = journal_dir(out)
    holder = Journal(folder, _identity(out))
    try:
        tmp = folder / ".p00000001.npy.abc123.tmp"  # the running sweep's record being written
        tmp.write_bytes(b"partial")
        Journal.open(folder)  # a reader
        with pytest.raises(ValueError, match="in use"):  # a second sweep
            _run(out)
        assert tmp.exists()
    finally:
        holder.close()
    _run(out)  # the next holder clears what a killed writer left
    assert not tmp.exists()


# -- foreign or damaged journals ----------------------------------------------------------------------
def test_a_journal_whose_manifest_was_deleted_is_not_reused(tmp_path, capsys):
    out = tmp_path / "d.nc"
    _run(out)
    (journal_dir(out) / "manifest.json").unlink()
    for grid in ("phi_dc=0,10", "phi_dc=0,20"):
        code, err = _cli(out, capsys, grid)
        assert code == 2 and str(journal_dir(out)) in err and "manifest.json" in err, err


def _record_path(out, i=0):
    return journal_dir(out) / f"p{i:08d}.npy"


def _edit(path, **fields):
    rec = np.load(path, allow_pickle=False)
    for k, v in fields.items():
        rec[k] = v
    buf = io.BytesIO()
    np.save(buf, rec, allow_pickle=False)
    path.write_bytes(buf.getvalue())


def _drop_field(path):
    rec = np.load(path, allow_pickle=False)
    names = [n for n in rec.dtype.names if n != "v_gap"]
    new = np.empty((), dtype=np.dtype([(n, rec.dtype[n]) for n in names]))
    for n in names:
        new[n] = rec[n]
    buf = io.BytesIO()
    np.save(buf, new, allow_pickle=False)
    path.write_bytes(buf.getvalue())


def _plain_array(path):
    buf = io.BytesIO()
    np.save(buf, np.arange(3.0), allow_pickle=False)
    path.write_bytes(buf.getvalue())


def _journal_write(out, index, **values):
    """A record written by the journal's own writer (so its digest is right) with bad values."""
    j = Journal(journal_dir(out), _identity(out))
    try:
        from deafm.sweeps.grid import make_grid
        from deafm import presets

        point = make_grid(GRID, presets.paper()).point(index)
        vals = {"tip": np.float64(1e-9), "gap": np.float64(1e-8), "stable": np.bool_(True)}
        vals.update(values)
        j.write({"index": index, "status": "ok", "message": "", "elapsed": 0.0, "values": vals}, point)
    finally:
        j.close()


DAMAGE = {
    "edited value": lambda out: _edit(_record_path(out), v_tip=12.345),
    "edited status": lambda out: _edit(_record_path(out), status="failed"),
    "nan in an ok record": lambda out: _journal_write(out, 0, tip=np.float64(np.nan)),
    "scalar of the wrong shape": lambda out: _journal_write(out, 1, gap=np.zeros(3)),
    "empty record": lambda out: _record_path(out).write_bytes(b""),
    "missing field": lambda out: _drop_field(_record_path(out)),
    "plain array": lambda out: _plain_array(_record_path(out)),
    "truncated record": lambda out: _record_path(out).write_bytes(_record_path(out).read_bytes()[:150]),
    "random bytes": lambda out: _record_path(out).write_bytes(bytes(range(256)) * 3),
    "pickled object": lambda out: _record_path(out).write_bytes(
        b"\x93NUMPY\x01\x00v\x00{'descr': '|O', 'fortran_order': False, 'shape': (), }" + b" " * 53 + b"\n"),
    "foreign index": lambda out: _record_path(out, 7).write_bytes(_record_path(out).read_bytes()),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_record_is_refused_naming_the_file(tmp_path, capsys, damage):
    out = tmp_path / "e.nc"
    _run(out)
    DAMAGE[damage](out)
    code, err = _cli(out, capsys)
    assert code == 2, err  # a usage error, not "internal error" (3) nor a silent reuse (0)
    assert str(journal_dir(out)) in err and "p0000000" in err, err
    assert "allow_pickle" not in err and "internal error" not in err


@pytest.mark.parametrize("manifest", ["[1, 2]", "{}", '{"key": 5, "identity": []}', "not json", ""])
def test_a_damaged_manifest_is_refused_naming_the_file(tmp_path, capsys, manifest):
    out = tmp_path / "f.nc"
    _run(out)
    (journal_dir(out) / "manifest.json").write_text(manifest)
    code, err = _cli(out, capsys)
    assert code == 2 and "manifest.json" in err and str(journal_dir(out)) in err, err
    assert "internal error" not in err


def test_a_manifest_that_is_a_fifo_or_a_symlink_is_refused_without_blocking(tmp_path, capsys):
    out = tmp_path / "m.nc"
    _run(out)
    manifest = journal_dir(out) / "manifest.json"
    target = tmp_path / "elsewhere.json"
    target.write_bytes(manifest.read_bytes())
    manifest.unlink()
    manifest.symlink_to(target)
    code, err = _cli(out, capsys)
    assert code == 2 and "not a regular file" in err, err
    manifest.unlink()
    os.mkfifo(manifest)  # reading it would block for good
    code, err = _cli(out, capsys)
    assert code == 2 and "not a regular file" in err, err


def test_a_manifest_edited_to_match_another_grid_is_refused(tmp_path, capsys):
    # the records of grid (0, 10) under a manifest that claims grid (0, 20): the digests (bound to
    # the manifest's key) say no, even for the point phi_dc = 0 that both grids share
    out = tmp_path / "g.nc"
    _run(out)
    other = tmp_path / "h.nc"
    _run(other, {"phi_dc": [0.0, 20.0]})
    (journal_dir(out) / "manifest.json").write_bytes((journal_dir(other) / "manifest.json").read_bytes())
    code, err = _cli(out, capsys, "phi_dc=0,20")
    assert code == 2 and "p00000000.npy" in err and "does not belong to this sweep" in err, err


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown needs root")
def test_a_journal_owned_by_another_user_is_refused(tmp_path, capsys):
    out = tmp_path / "i.nc"
    _run(out)
    os.chown(journal_dir(out), 12345, 12345)
    code, err = _cli(out, capsys)
    assert code == 2 and "owned by uid 12345" in err and str(journal_dir(out)) in err, err


def test_a_record_written_by_another_user_is_refused(tmp_path, capsys):
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("chown needs root")
    out = tmp_path / "j.nc"
    _run(out)
    os.chown(_record_path(out), 12345, 12345)
    code, err = _cli(out, capsys)
    assert code == 2 and "p00000000.npy" in err and "uid 12345" in err, err


def test_a_sound_journal_is_still_reused_bitwise(tmp_path):
    out = tmp_path / "k.nc"
    first = _run(out)
    before = {p.name: p.read_bytes() for p in journal_dir(out).glob("p*.npy")}
    again = _run(out)
    assert again.identical(first)
    assert {p.name: p.read_bytes() for p in journal_dir(out).glob("p*.npy")} == before


def test_a_reader_checks_records_against_the_manifests_own_grid(tmp_path):
    out = tmp_path / "l.nc"
    ds = sweep("equilibrium", {"phi_dc": [0.0, 10.0], "Z": [50e-9, 60e-9]}, model="rom", out=out, progress=None)
    j = Journal.open(journal_dir(out))
    assert j.point(3) == {"phi_dc": 10.0, "Z": 60e-9}
    assert [j.read(i)["values"]["tip"].item() for i in range(4)] == ds.tip.values.ravel().tolist()
    _edit(_record_path(out, 2), v_tip=12.345)
    with pytest.raises(ValueError, match="p00000002.npy does not belong"):
        j.read(2)


def test_a_file_system_without_locks_runs_the_sweep_with_a_warning(tmp_path, monkeypatch):
    import errno
    import fcntl

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    with pytest.warns(UserWarning, match="does not lock files"):
        ds = _run(tmp_path / "n.nc")
    assert (ds.status == "ok").all()


def test_a_journal_of_the_previous_format_is_refused_as_another_sweep(tmp_path, capsys):
    # format 3 had no digests: its manifest differs in "format", which the message names
    from deafm.sweeps.journal import identity_hash

    out = tmp_path / "o.nc"
    _run(out)
    manifest = journal_dir(out) / "manifest.json"
    old = json.loads(manifest.read_text())["identity"]
    old["format"] = 3
    manifest.write_text(json.dumps({"key": identity_hash(old), "identity": old}))
    code, err = _cli(out, capsys)
    assert code == 2 and "different sweep" in err and "format" in err, err
