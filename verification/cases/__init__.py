"""Verification cases, one module each (module name = case id with '-' -> '_'); see
:mod:`verification.registry` for what a case module defines."""
