"""Argument helpers shared by every ``deafm`` subcommand.

* :class:`Parser` -- an ``argparse.ArgumentParser`` that reads ``-6e-4``, ``-1E3`` and ``-inf`` as
  values, not as options, and reports every usage error as ``deafm: error: ...`` (exit 2).
* :func:`add_input_args` -- ``--preset``, ``--params FILE``, ``--set KEY=VALUE`` (Params fields
  and the command's model keys: ``--set n_modes=2``, the spelling of a sweep's ``--grid``) and the
  run options ``--quiet`` / ``--progress`` / ``--traceback`` (also accepted before the subcommand);
  :func:`add_params_args` adds ``--json``, ``--csv FILE``, ``--plot FILE``.
* :func:`params_from_args` -- the resolved :class:`~deafm.params.Params`: preset, then the file,
  then ``--set`` (each overrides the one before); :func:`model_options` -- the model keys.
* :func:`progress_wanted` -- whether progress lines go to stderr (a terminal, or ``--progress``;
  never with ``--quiet``).
* :func:`emit` -- the JSON (with the resolved parameters) on stdout, and the CSV file.
* :func:`output_file`, :func:`output_dir`, :func:`input_file` -- ``type=`` checkers that refuse a
  path that cannot be written or read at parse time, before anything is computed.

Lengths on the command line are metres, times and frequencies nondimensional (Eq. 18) unless the
option name says otherwise.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import re
import stat
import sys
from pathlib import Path

import numpy as np

from . import presets
from . import validate
from .io import atomic_write_text, dump_json, file_kind, output_kind, to_jsonable
from .params import Params

__all__ = ["Parser", "add_input_args", "add_params_args", "add_run_args", "params_from_args", "parse_set",
           "model_options", "progress_wanted", "read_params_file",
           "read_regular_file", "MAX_PARAMS_BYTES", "emit", "highest_frequency", "dominant_frequency_report",
           "output_points", "check_step_output", "output_file", "output_dir", "input_file", "fmt", "positive_int",
           "int_at_least", "PLOT_SUFFIXES"]

#: Figure formats of :func:`deafm.plots.save_figure`.
PLOT_SUFFIXES = (".png", ".pdf", ".svg")

# a number with an optional exponent, or inf / nan: a value, never an option
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """ArgumentParser for ``deafm``: negative numbers in any float syntax are values; errors are
    ``deafm: error: <command>: <message>`` after the usage line, exit 2."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.print_usage(sys.stderr)
        where = "" if self.prog == "deafm" else f"{self.prog}: "
        self.exit(2, f"deafm: error: {where}{message}\n")


def fmt(x) -> str:
    """A number as a user reads it: ``-1.2e-08``, never ``np.float64(-1.2e-08)``."""
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.10g}"
    if isinstance(x, (complex, np.complexfloating)):
        return f"{complex(x).real:.10g}{complex(x).imag:+.10g}j"
    return str(x)


# -- paths, checked at parse time -----------------------------------------------------------------

def _writable_target(path: Path, what: str) -> None:
    """The nearest existing ancestor of ``path`` must be a writable folder."""
    parent = path.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{str(path)!r}: {str(parent)!r} is a file, not a folder; "
                                         f"give a path inside a folder for the {what}")
    why = _cannot_create_in(parent)
    if why:
        raise argparse.ArgumentTypeError(f"{str(path)!r}: the folder {str(parent)!r} is not writable: no file "
                                         f"can be created there ({why})")


def _cannot_create_in(folder: Path) -> str | None:
    """Why no file can be created in ``folder`` (the system's reason: permission, read-only file
    system, no space left ...), or None when one can (tried: permission bits do not tell for /proc,
    read-only mounts or root)."""
    import tempfile

    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".deafm-probe-"):
            return None
    except OSError as exc:
        return exc.strerror or type(exc).__name__


def output_file(what: str = "output", suffixes=None):
    """``type=`` for an output file: not a folder, in a writable folder, with one of ``suffixes``."""

    def check(value: str) -> Path:
        if not value or value.endswith(("/", os.sep)):
            raise argparse.ArgumentTypeError(f"{value!r} names a folder; give a file name for the {what}")
        path = Path(value)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{value!r} is a folder; give a file name for the {what}")
        if suffixes is not None and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{value!r}: the {what} must end in {', '.join(suffixes)}")
        try:
            kind = output_kind(path)  # a device or FIFO is written in place, a socket refused (deafm.io)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{exc} for the {what}") from None
        if path.exists() and not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f"{value!r} exists and is not writable")
        if kind == "atomic":
            _writable_target(path, what)
        return path

    return check


def output_dir(what: str = "output folder"):
    """``type=`` for an output folder: a writable folder, or a path that can be created as one."""

    def check(value: str) -> Path:
        path = Path(value)
        if path.exists():
            if not path.is_dir():
                raise argparse.ArgumentTypeError(f"{value!r} is a file; the {what} must be a folder")
            why = _cannot_create_in(path)
            if why:
                raise argparse.ArgumentTypeError(f"{value!r}: the {what} is not writable: no file can be created "
                                                 f"there ({why})")
            return path
        _writable_target(path, what)
        return path

    return check


def input_file(what: str = "input file"):
    """``type=`` for a file to read: it exists, is a file and is readable."""

    def check(value: str) -> Path:
        path = Path(value)
        if not path.exists():
            raise argparse.ArgumentTypeError(f"{value!r}: no such file (the {what})")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{value!r} is a folder; the {what} must be a file")
        kind = file_kind(path.stat().st_mode)  # follows symlinks; never opens (a FIFO would block)
        if kind != "regular file":
            raise argparse.ArgumentTypeError(f"{value!r} is a {kind}, not a regular file (the {what})")
        if not os.access(path, os.R_OK):
            raise argparse.ArgumentTypeError(f"{value!r}: the {what} is not readable")
        return path

    return check


#: Largest parameter file read (bytes): a Params table is well under a kilobyte, the --json output
#: of a long run (which is accepted, it replays the run) a few megabytes at most.
MAX_PARAMS_BYTES = 64 << 20


def read_regular_file(path, source: str, limit: int | None = None) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit``); ValueError starting with
    ``source`` for a FIFO, a device, a folder (refused before reading: opened without blocking,
    then checked) or a larger file (default :data:`MAX_PARAMS_BYTES`)."""
    limit = MAX_PARAMS_BYTES if limit is None else int(limit)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
    except OSError as exc:
        raise ValueError(f"{source}: cannot be read ({exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{source}: is a {file_kind(st.st_mode)}, not a regular file")
        if st.st_size > limit:
            raise ValueError(f"{source}: the file is larger than {limit} bytes ({st.st_size})")
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while True:
            b = os.read(fd, 1 << 20)
            if not b:
                break
            total += len(b)
            if total > limit:  # grew while read
                raise ValueError(f"{source}: the file is larger than {limit} bytes")
            chunks.append(b)
        return b"".join(chunks)
    except OSError as exc:
        raise ValueError(f"{source}: cannot be read ({exc.strerror})") from None
    finally:
        os.close(fd)


def positive_int(value: str) -> int:
    """``type=`` for a count >= 1."""
    return int_at_least(1)(value)


def int_at_least(least: int, what: str = ""):
    """``type=`` for an integer >= ``least`` (argparse names the option in its error)."""
    extra = f" ({what})" if what else ""

    def check(value: str) -> int:
        try:
            n = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {least}{extra}, got {value!r}") from None
        if n < least:
            raise argparse.ArgumentTypeError(f"expected an integer >= {least}{extra}, got {value!r}")
        return n

    check.__name__ = "integer"
    return check


# -- options --------------------------------------------------------------------------------------

def add_run_args(parser: argparse.ArgumentParser, suppress: bool = False) -> None:
    """``--quiet``, ``--progress``, ``--traceback``: on the top-level parser (``suppress=False``)
    and on each subcommand (``suppress=True``: given there, they override the top level)."""
    kw = {"default": argparse.SUPPRESS} if suppress else {"default": False}
    parser.add_argument("--quiet", action="store_true", help="no progress and no warnings on stderr", **kw)
    parser.add_argument("--progress", action="store_true",
                        help="show progress on stderr even when it is not a terminal", **kw)
    parser.add_argument("--traceback", action="store_true",
                        help="on an error, print the full Python stack as well", **kw)


def progress_wanted(args, stream=None) -> bool:
    """Whether a command writes its progress lines to ``stream`` (stderr): the rule of
    :func:`deafm.progress.for_run` -- on a terminal or with ``--progress``, never with ``--quiet``."""
    from .progress import for_run

    return for_run(args, "", stream) is not None


def add_input_args(parser: argparse.ArgumentParser, model_keys=None) -> None:
    """``--preset``, ``--params FILE``, ``--set KEY=VALUE`` and the run options (:func:`add_run_args`).
    ``--set`` takes the Params fields and the command's ``model_keys`` ({key: default}; a default
    of None: the value is passed on as text), the one spelling of a model key on every command, as
    in a sweep's ``--grid``: ``--set n_modes=2``, ``--set n_elements=16``, ``--set formulation=variational``."""
    keys = dict(model_keys or {})
    parser.add_argument("--preset", default="paper", choices=sorted(presets.PRESETS),
                        help="built-in parameter set (default: paper)")
    parser.add_argument("--params", metavar="FILE", default=None, type=input_file("parameter file"),
                        help="parameter file, .toml or .json: Params fields in SI units (top level or a "
                             "[params] table; the --json output of any run is accepted, which replays it); "
                             "overrides the preset")
    model = f", or a model key ({', '.join(f'{k}={v}' if v is not None else k for k, v in keys.items())})" \
        if keys else ""
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help=f"a Params field in SI units{model}; repeatable, e.g. --set phi_dc=50; "
                             "overrides --preset and --params")
    parser.set_defaults(model_key_defaults=keys)
    add_run_args(parser, suppress=True)


def add_params_args(parser: argparse.ArgumentParser, plot: bool = True, model_keys=None) -> None:
    """:func:`add_input_args`, then the outputs ``--json``, ``--csv FILE`` and (``plot``) ``--plot FILE``."""
    add_input_args(parser, model_keys)
    parser.add_argument("--json", action="store_true",
                        help="print machine-readable JSON (SI, the unit in the key; with the resolved parameters)")
    parser.add_argument("--csv", metavar="FILE", default=None, type=output_file("CSV file", (".csv",)),
                        help="write the result table to FILE.csv (atomically; SI, the unit in the column name)")
    if plot:
        parser.add_argument("--plot", metavar="FILE", default=None,
                            type=output_file("figure", PLOT_SUFFIXES),
                            help="write a figure (.png, .pdf or .svg)")


def _set_items(items):
    """(key, value text) of each ``--set KEY=VALUE``."""
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        yield tuple(s.strip() for s in item.split("=", 1))


def parse_set(items, model_keys=()) -> dict:
    """['phi_dc=50', 'stretching=false'] -> {'phi_dc': 50.0, 'stretching': False}: the Params
    fields; the keys in ``model_keys`` are left to :func:`model_options`."""
    return {key: _field_value("--set", key, value, model_keys)
            for key, value in _set_items(items) if key not in model_keys}


def model_options(args) -> dict:
    """The command's model keys (:func:`add_input_args`): the defaults, then ``--set``, typed like
    the default (an integer for an integer default, else the text)."""
    defaults = getattr(args, "model_key_defaults", {})
    out = {k: v for k, v in defaults.items() if v is not None}
    for key, value in _set_items(args.set):
        if key not in defaults:
            continue
        if isinstance(defaults[key], int):
            try:
                value = int(value)
            except ValueError:
                raise ValueError(f"--set {key}={value}: {key} must be an integer, got {value!r}") from None
        out[key] = value
    return out


def _field_value(source: str, key: str, value, model_keys=()):
    """One Params field from text or a file value; ValueError naming ``source`` and ``key``."""
    fields = {f.name for f in dataclasses.fields(Params)}
    if key not in fields:
        model = f"; or a model key of this command: {', '.join(model_keys)}" if model_keys else ""
        raise ValueError(f"{source}: unknown parameter {key!r}; allowed: {', '.join(sorted(fields))}{model}")
    if key == "stretching":
        if isinstance(value, bool):
            return value
        low = str(value).lower()
        if low not in ("true", "false", "1", "0"):
            raise ValueError(f"{source}: stretching must be true or false, got {value!r}")
        return low in ("true", "1")
    if key == "force_law":
        from .params import FORCE_LAWS

        if value not in FORCE_LAWS:
            raise ValueError(f"{source}: force_law must be one of {FORCE_LAWS}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"{source}: {key} must be a number, got {value!r}")
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"{source}: {key} must be a number, got {value!r}") from None


def read_params_file(path) -> dict:
    """Params fields from a .toml or .json file: at the top level, or under a ``params`` table (so
    the ``--json`` output of a run is a parameter file). Unknown keys are errors; other top-level
    tables are ignored only when a ``params`` table exists."""
    path = Path(path)
    source = f"--params {str(path)!r}"
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):  # before opening anything
        raise ValueError(f"{source}: the parameter file must end in .toml or .json")
    raw = read_regular_file(path, source)
    try:
        if suffix == ".toml":
            import tomllib

            data = tomllib.loads(raw.decode("utf-8"))
        else:
            data = json.loads(raw.decode("utf-8"))
    except RecursionError:
        raise ValueError(f"{source}: not a parameter table: its values are nested too deeply to be read "
                         f"(deeper than Python's recursion limit, {sys.getrecursionlimit()})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{source}: not valid {suffix[1:].upper()}: {exc}") from None
    except Exception as exc:  # tomllib.TOMLDecodeError
        if type(exc).__name__ == "TOMLDecodeError":
            raise ValueError(f"{source}: not valid TOML: {exc}") from None
        raise
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a table of parameters, got a {type(data).__name__}")
    if isinstance(data.get("params"), dict):
        data = data["params"]
    return {key: _field_value(source, key, value) for key, value in data.items()}


def params_from_args(args) -> Params:
    """Preset < ``--params`` file < ``--set``: each later source overrides the earlier."""
    p = presets.get(args.preset)
    path = getattr(args, "params", None)
    if path is not None:
        try:
            p = p.replace(**read_params_file(path))
        except ValueError as exc:
            msg = str(exc)
            raise ValueError(msg if msg.startswith("--params") else f"--params {str(path)!r}: {msg}") from None
    changes = parse_set(args.set, getattr(args, "model_key_defaults", ()))
    if changes:
        try:
            p = p.replace(**changes)
        except ValueError as exc:
            given = [f"{k}={v}" for k, v in _set_items(args.set) if k in changes]
            raise ValueError(f"--set {' --set '.join(given)}: {exc}") from None
    return p


# -- output ---------------------------------------------------------------------------------------

def _csv_text(table: dict, params: Params | None) -> str:
    """Comment lines (the command and the parameters as JSON), a header, then the rows. Columns of
    unequal length are padded with empty cells; complex values are split into _re / _im columns."""
    cols = {}
    for name, values in table.items():
        a = np.atleast_1d(np.asarray(values if values is not None else [], dtype=object))
        if a.size and all(isinstance(v, (complex, np.complexfloating)) for v in a.ravel()):
            cols[f"{name}_re"] = [complex(v).real for v in a.ravel()]
            cols[f"{name}_im"] = [complex(v).imag for v in a.ravel()]
        else:
            cols[name] = list(a.ravel())
    n = max((len(v) for v in cols.values()), default=0)
    buf = io.StringIO()
    if params is not None:
        buf.write("# params: " + json.dumps(to_jsonable(dataclasses.asdict(params))) + "\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(cols))
    for i in range(n):
        row = []
        for v in cols.values():
            x = v[i] if i < len(v) else ""
            if isinstance(x, (float, np.floating)):
                x = repr(float(x))
            elif isinstance(x, (np.integer, np.bool_)):
                x = x.item()
            elif x is None:
                x = ""
            row.append(x)
        w.writerow(row)
    return buf.getvalue()


def emit(args, payload: dict, text: str, table: dict | None = None, params: Params | None = None) -> None:
    """Print ``payload`` as JSON when --json was given, else the human-readable ``text``; with
    --csv write ``table`` (columns; default: the scalar entries of ``payload`` as one row).
    ``params`` (the resolved parameters) goes into both as ``params``, so ``--params`` of either
    file replays the run."""
    if params is not None:
        payload = dict(payload)
        payload.setdefault("params", dataclasses.asdict(params))
    if getattr(args, "json", False):
        sys.stdout.write(dump_json(payload) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
    path = getattr(args, "csv", None)
    if path is not None:
        if table is None:
            table = {k: [v] for k, v in payload.items()
                     if isinstance(v, (int, float, bool, str, np.number, np.bool_)) or v is None}
        try:
            atomic_write_text(path, _csv_text(table, params))
        except ValueError as exc:  # a FIFO nobody reads (deafm.io): name the option
            raise ValueError(f"--csv: {exc}") from None


# -- sampling of simulated signals (docs: signals.check_sampling) ---------------------------------

#: Output points chosen automatically at most (beyond it, --n-points must be given explicitly).
MAX_AUTO_POINTS = 2_000_000
#: Output points given explicitly at most (deafm_rom.integrate.MAX_OUTPUT_POINTS, the same limit).
MAX_OUTPUT_POINTS = 10_000_000
#: Output points chosen automatically at least (the resolution of short runs).
MIN_AUTO_POINTS = 2001


def highest_frequency(model, k: int) -> float:
    """The highest circular frequency (nondimensional) a run of ``model`` may hold: the largest
    magnitude of its ``k`` lowest linearised frequencies about the static equilibrium (about the
    undeflected state when there is none), and 2 Omega when an AC voltage drives it (V(t) of
    Eq. 40 holds Omega and 2 Omega)."""
    try:
        om = model.frequencies(k)
    except (RuntimeError, ValueError):
        om = model.frequencies(k, about=np.zeros(model.n_dof))
    w = float(np.max(np.abs(np.asarray(om))))
    p = model.params
    if p.phi_ac != 0 and p.Omega > 0:
        w = max(w, 2.0 * p.Omega)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"the linearised frequencies are {fmt(w)}: no sampling can be chosen; give a model "
                         "with a finite, nonzero stiffness")
    return w


def check_step_output(t_end: float, dt, omega_max: float, t_name: str = "--t-end", dt_name: str = "--dt",
                      max_steps=None, max_name: str = "--max-steps") -> None:
    """The checks of a fixed-step run whose output is its step grid (the FE's generalized-alpha):
    ``dt`` (None: T1/100, T1 = 2 pi / ``omega_max``) must resolve ``omega_max`` (Nyquist limit
    pi/dt) and ``t_end / dt`` steps may not exceed ``max_steps`` (None: :data:`MAX_AUTO_POINTS`,
    the FE's default budget ``deafm_fe.transient.MAX_STEPS``). Shared by ``fe simulate`` and the
    sweep task ``simulate`` (``t_name``, ``dt_name``, ``max_name``: the names in the message)."""
    from . import signals

    if dt is not None:
        nyquist = math.pi / dt if dt > 0 else 0.0
        if not nyquist > omega_max:
            raise ValueError(f"{dt_name} {fmt(dt)}: the output spacing resolves frequencies up to the Nyquist "
                             f"limit pi/dt = {nyquist:.6g}, but the motion holds omega = {omega_max:.6g}; use "
                             f"{dt_name} below {math.pi / omega_max / signals.SAMPLES_PER_PERIOD * 2:.3g} "
                             f"({signals.SAMPLES_PER_PERIOD} samples per period)")
    if math.isfinite(t_end) and t_end > 0:
        step = dt if dt is not None else 2.0 * math.pi / omega_max / 100.0
        steps = t_end / step if step > 0 else math.inf
        if max_steps is None and steps > MAX_AUTO_POINTS:
            raise ValueError(f"{t_name} {fmt(t_end)} takes {steps:.3g} steps of dt = {step:.3g} (each one an output "
                             f"sample), more than {MAX_AUTO_POINTS}; give a shorter {t_name} or a larger {dt_name}")
        if max_steps is not None and steps > max_steps:
            raise ValueError(f"{t_name} {fmt(t_end)} takes {steps:.3g} steps of {dt_name} {step:.3g} (each one an output "
                             f"sample), more than {max_name} {max_steps}; give a shorter {t_name}, a larger "
                             f"{dt_name} or a larger {max_name}")


def output_points(t_end: float, omega_max: float, n_points=None, t_name: str = "--t-end") -> int:
    """Uniform output points on [0, t_end] that resolve ``omega_max``: chosen
    (:func:`deafm.signals.samples_for`, at least :data:`MIN_AUTO_POINTS`) when ``n_points`` is None,
    else ``n_points`` checked against the Nyquist limit (ValueError naming --n-points)."""
    from . import signals

    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"{t_name} must be a finite time > 0, got {fmt(t_end)}")
    if n_points is None:
        n = max(MIN_AUTO_POINTS, signals.samples_for(t_end, omega_max))
        if n > MAX_AUTO_POINTS:
            raise ValueError(f"{t_name} {fmt(t_end)} needs {n} output points to resolve omega = {fmt(omega_max)} "
                             f"({signals.SAMPLES_PER_PERIOD} per period), more than {MAX_AUTO_POINTS} chosen "
                             f"automatically; give --n-points explicitly or a shorter {t_name}")
        return n
    validate.integer_at_least("--n-points", n_points, 2)
    if n_points > MAX_OUTPUT_POINTS:  # before the grid below is allocated
        raise ValueError(f"--n-points {n_points}: more than {MAX_OUTPUT_POINTS} output points (each a row of "
                         "every output array); give fewer")
    try:
        signals.check_sampling(np.linspace(0.0, t_end, n_points), omega_max)
    except ValueError as exc:
        raise ValueError(f"--n-points {n_points}: {exc}") from None
    return n_points


#: Periods of the dominant line that must fit in the analysed record for its frequency to be
#: reported: with fewer the "line" is the window's response to a decay or a fragment (an overdamped
#: run gives about 0.8 periods, omega ~ 5.2 / t_end, whatever the motion).
MIN_PERIODS = 3.0
#: A dominant line above this multiple of omega_max (the highest linearised frequency, 2 Omega
#: under AC) is not reported: the sampling was chosen for omega_max, and the nonlinear shift of a
#: bounded motion stays well below such a factor (Eq. 39: |kappa a^2| < omega0 by the backbone's limit).
OMEGA_MAX_FACTOR = 1.5


def dominant_frequency_report(t, y, *, t_min=None, omega_max=None, min_periods: float = MIN_PERIODS):
    """``(omega, None)``: the dominant circular frequency of y (:func:`deafm.signals.dominant_frequency`)
    when it means something, else ``(None, reason)``: the sampling cannot resolve ``omega_max``;
    the signal has no line; fewer than ``min_periods`` periods of the line fit in the record (a
    short run, a run ended early by an event, an overdamped decay); the line lies at or above the
    Nyquist limit pi / max(dt) of the samples, or above :data:`OMEGA_MAX_FACTOR` omega_max."""
    from . import signals

    try:
        om = signals.dominant_frequency(t, y, t_min=t_min, omega_max=omega_max)
    except ValueError as exc:
        return None, str(exc)
    t = np.asarray(t, dtype=float)
    if t_min is not None:
        t = t[t >= t_min]
    span = float(t[-1] - t[0])
    periods = om * span / (2.0 * math.pi)
    if not periods >= min_periods:
        return None, (f"undetermined: the strongest spectral line (omega = {om:.4g}) completes {periods:.2g} periods "
                      f"in the record of length {span:.4g}, fewer than {min_periods:g}: the run is too short, ended "
                      "early, or the motion does not oscillate (e.g. overdamped); no frequency is reported")
    nyquist = math.pi / float(np.max(np.diff(t)))
    if not om < nyquist:
        return None, (f"undetermined: the strongest spectral line (omega = {om:.4g}) is not below the Nyquist limit "
                      f"pi / max(dt) = {nyquist:.4g} of the samples: it may be an alias")
    if omega_max is not None and om > OMEGA_MAX_FACTOR * omega_max:
        return None, (f"undetermined: the strongest spectral line (omega = {om:.4g}) lies above "
                      f"{OMEGA_MAX_FACTOR:g} omega_max = {OMEGA_MAX_FACTOR * omega_max:.4g}, beyond the highest "
                      "frequency this run can hold (its linearised frequencies and 2 Omega) that the sampling "
                      "was chosen for")
    return om, None

