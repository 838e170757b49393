"""Argument helpers shared by every ``deafm`` subcommand: presets, --set, --json, --plot."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from . import presets
from .io import dump_json
from .params import Params

__all__ = ["add_params_args", "params_from_args", "parse_set", "emit"]


def add_params_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="paper", choices=sorted(presets.PRESETS),
                        help="built-in parameter set (default: paper)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a Params field, SI units (repeatable), e.g. --set phi_dc=50")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.add_argument("--plot", metavar="FILE", default=None, help="write a PNG figure")


def parse_set(items) -> dict:
    """['phi_dc=50', 'stretching=false'] -> {'phi_dc': 50.0, 'stretching': False}."""
    fields = {f.name: f for f in dataclasses.fields(Params)}
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = (s.strip() for s in item.split("=", 1))
        if key not in fields:
            raise ValueError(f"--set: unknown parameter {key!r}; allowed: {', '.join(sorted(fields))}")
        if key == "stretching":
            low = value.lower()
            if low not in ("true", "false", "1", "0"):
                raise ValueError(f"--set stretching must be true or false, got {value!r}")
            out[key] = low in ("true", "1")
        else:
            try:
                out[key] = float(value)
            except ValueError:
                raise ValueError(f"--set {key} must be a number, got {value!r}") from None
    return out


def params_from_args(args) -> Params:
    return presets.get(args.preset, **parse_set(args.set))


def emit(args, payload: dict, text: str) -> None:
    """Print ``payload`` as JSON when --json was given, else the human-readable ``text``."""
    if getattr(args, "json", False):
        sys.stdout.write(dump_json(payload) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
