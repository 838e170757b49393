"""The ``deafm`` command: a dispatcher that knows none of the packages it dispatches to.

Subcommands are discovered through the entry-point group ``deafm.commands``: each entry names a
``register(subparsers)`` function, which adds its parser and sets ``func(args) -> int`` as the
default. The packages of this distribution declare theirs in ``pyproject.toml``
(``rom = deafm_rom.cli_rom:register``, ``fe = deafm_fe.cli:register``,
``verify = verification.cli:register``); another distribution can add its own the same way.

An entry point whose module fails to import is an error, not a silently missing subcommand.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points

__all__ = ["main", "build_parser", "GROUP"]

GROUP = "deafm.commands"


def _registrars():
    """The ``register`` functions of the group, in name order (a stable ``--help``)."""
    eps = sorted(entry_points(group=GROUP), key=lambda ep: ep.name)
    seen = {}
    for ep in eps:  # an editable and a regular install may both list the same entry
        seen.setdefault(ep.name, ep)
    return [(name, ep.load()) for name, ep in seen.items()]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="deafm",
        description="Dielectric-elastomer AFM microcantilever: reduced-order model, FE model, verification.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for _name, register in _registrars():
        register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        print(f"deafm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
