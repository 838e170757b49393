"""deafm verification suite: one module per case in :mod:`verification.cases`, a registry that runs
them, independent references (:mod:`verification.references`) and the report builder.

Run it with ``deafm verify`` (see :mod:`verification.cli`).
"""

from .checks import CaseResult, Check
from .registry import case_ids, run_cases

__all__ = ["Check", "CaseResult", "case_ids", "run_cases"]
