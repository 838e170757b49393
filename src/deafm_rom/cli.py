"""The ``deafm`` command. Each package registers its own subcommands:

* ``deafm rom ...``    -- :mod:`deafm_rom.cli_rom`
* ``deafm fe ...``     -- :mod:`deafm_fe.cli`
* ``deafm verify ...`` -- :mod:`verification.cli`

A registering module exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the default.
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser"]

_REGISTRARS = ("deafm_rom.cli_rom", "deafm_fe.cli", "verification.cli")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="deafm",
        description="Dielectric-elastomer AFM microcantilever: reduced-order model, FE model, verification.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _REGISTRARS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:  # only a missing registrar itself is tolerated
            if exc.name != name:
                raise
            continue
        module.register(sub)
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
