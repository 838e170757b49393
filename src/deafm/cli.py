"""The ``deafm`` command: a dispatcher that knows none of the packages it dispatches to.

Subcommands are discovered through the entry-point group ``deafm.commands``: each entry names a
``register(subparsers)`` function, which adds its parser and sets ``func(args) -> int`` as the
default. The packages of this distribution declare theirs in ``pyproject.toml``
(``rom = deafm_rom.cli_rom:register``, ``fe = deafm_fe.cli:register``,
``verify = deafm_verify.cli:register``: the folder verification/); another distribution can add its
own the same way.

An entry point whose module fails to import is an error, not a silently missing subcommand.

:func:`main` is the one error boundary of the command line (exit codes):

* 0 -- done; 1 -- a solver failure (``RuntimeError``: :class:`deafm.errors.SolverError`, the FE's
  ``StaticSolveError``, ``ContinuationError``, Newton failures; ``ArithmeticError``; ``MemoryError``),
  printed as one paragraph ``deafm: solver failure: ...`` with its diagnostics;
* 2 -- a usage error (bad option, ``ValueError``, a file that cannot be read or written):
  ``deafm: error: ...`` naming the argument, its value and what is allowed;
* 3 -- an internal error (a bug: please report it); 130 -- interrupted (Ctrl-C).

``--traceback`` (before or after the subcommand) prints the full stack as well.
"""

from __future__ import annotations

import re
import sys
import traceback
from importlib.metadata import entry_points

from .cli_common import Parser, add_run_args

__all__ = ["main", "build_parser", "plain", "solver_paragraph", "GROUP"]

GROUP = "deafm.commands"


def _registrars():
    """The ``register`` functions of the group, in name order (a stable ``--help``)."""
    eps = sorted(entry_points(group=GROUP), key=lambda ep: ep.name)
    seen = {}
    for ep in eps:  # an editable and a regular install may both list the same entry
        seen.setdefault(ep.name, ep)
    return [(name, ep.load()) for name, ep in seen.items()]


def build_parser() -> Parser:
    parser = Parser(
        prog="deafm",
        description="Dielectric-elastomer AFM microcantilever: reduced-order model, FE model, verification.",
        epilog="exit codes: 0 done, 1 solver failure, 2 usage error, 3 internal error, 130 interrupted",
    )
    add_run_args(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for _name, register in _registrars():
        register(sub)
    return parser


_NUMPY_REPR = re.compile(r"np\.(?:float|int|uint|complex|bool_?|str_)\d*\(((?:[^()]|\([^()]*\))*)\)")


def plain(message: str) -> str:
    """``np.float64(-1.2e-08)`` -> ``-1.2e-08`` in a message (numpy >= 2 reprs of scalars)."""
    return _NUMPY_REPR.sub(r"\1", str(message))


def _short(value, n: int = 5) -> str:
    """A diagnostic value in a few characters: the last ``n`` entries of a history."""
    try:
        import numpy as np

        if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1):
            items = list(value)
            tail = ", ".join(_short(v) for v in items[-n:])
            return f"[{'..., ' if len(items) > n else ''}{tail}]"
        if isinstance(value, (float, np.floating)):
            return f"{float(value):.4g}"
        if isinstance(value, np.ndarray):
            return f"array of shape {value.shape}"
    except Exception:  # noqa: BLE001 - a diagnostic never masks the error
        pass
    return plain(str(value))


def solver_paragraph(exc: BaseException, traceback_shown: bool = False) -> str:
    """One paragraph: the failure, its diagnostics (``SolverError.diagnostics`` or an ``info``
    dict), and what to try."""
    msg = plain(str(exc)).strip() or type(exc).__name__
    diag = getattr(exc, "diagnostics", None) or getattr(exc, "info", None)
    parts = [f"deafm: solver failure ({type(exc).__name__}): {msg}"]
    if isinstance(exc, MemoryError):  # numpy's message says how much was asked for, and its shape
        what = plain(str(exc)).strip()
        parts = [f"deafm: solver failure (MemoryError): out of memory{': ' + what if what else ''}; the run needs "
                 "more memory than is available: make it smaller (the options that size it: modes, elements, "
                 "output points, time span, grid points)"]
    if isinstance(diag, dict) and diag:
        cause = diag.get("likely_cause") or diag.get("cause")
        rest = {k: v for k, v in diag.items() if k not in ("likely_cause", "cause")}
        if rest:
            parts.append("diagnostics: " + "; ".join(f"{k} = {_short(v)}" for k, v in rest.items()))
        if cause:
            parts.append(f"likely cause: {plain(cause)}")
    if not traceback_shown:
        parts.append("(rerun with --traceback for the Python stack)")
    return ". ".join(p.rstrip(".") for p in parts)


def _exit_code(exc: SystemExit) -> int:
    code = exc.code
    if code is None:
        return 0
    return code if isinstance(code, int) else 2


def main(argv=None) -> int:
    """Run ``deafm`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code (module docstring)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already printed by Parser.error
        return _exit_code(exc)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    show_tb = getattr(args, "traceback", False)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("\ndeafm: interrupted", file=sys.stderr)
        return 130
    except SystemExit as exc:
        return _exit_code(exc)
    except ValueError as exc:
        if show_tb:
            traceback.print_exc()
        print(f"deafm: error: {plain(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file that could not be read or written
        if show_tb:
            traceback.print_exc()
        where = f"{exc.filename!s}: " if exc.filename else ""
        print(f"deafm: error: {where}{exc.strerror or plain(exc)}", file=sys.stderr)
        return 2
    except (RuntimeError, ArithmeticError, MemoryError) as exc:
        if show_tb:
            traceback.print_exc()
        print(solver_paragraph(exc, show_tb), file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - a bug: say so, never a bare traceback
        if show_tb:
            traceback.print_exc()
        print(f"deafm: internal error ({type(exc).__name__}): {plain(exc)}; this is a bug, please report it "
              "with the command line (rerun with --traceback for the Python stack)", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
