import warnings

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# hypothesis profiles. "default" (25 examples, no deadline: the CLI and model examples take up to
# a second each, and the default run must stay fast) is DERANDOMIZED and keeps no example
# database: the default run is a gate, and a gate that finds new failures by chance is flaky (a
# random run once found `rom backbone --a-max 1e308` named `a`). "thorough" (200 examples, random,
# with the local database) is the search for new failures: CI's slow stage runs it
# (--hypothesis-profile=thorough; 500 examples took over 20 minutes of ROM and FE runs there). Tests that fix max_examples themselves keep it.
_SLOW_OK = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=_SLOW_OK,
                          derandomize=True, database=None, print_blob=True)
settings.register_profile("thorough", max_examples=200, deadline=None, suppress_health_check=_SLOW_OK,
                          print_blob=True)
settings.load_profile("default")


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="run tests marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: use --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _strict_floating_point():
    """Floating-point trouble is an error in tests, and figures are closed afterwards."""
    with np.errstate(all="raise"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _run_in_session(cmd, *, timeout, **kwargs):
    """``subprocess.run`` in a session of its own whose whole process group is SIGKILLed when the
    call ends by a timeout or any error: no worker the command started outlives a failing test."""
    import os
    import signal
    import subprocess

    kwargs.setdefault("capture_output", True)
    kwargs.setdefault("text", True)
    proc = subprocess.Popen(cmd, start_new_session=True, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE if kwargs.pop("capture_output") else None,
                            stderr=subprocess.PIPE if "stderr" not in kwargs else kwargs.pop("stderr"),
                            **kwargs)
    ok = False
    try:
        out, err = proc.communicate(timeout=timeout)
        ok = True
        return subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    finally:
        if not ok:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            proc.communicate()


@pytest.fixture
def run_in_session():
    """:func:`_run_in_session`: a command run in its own process group, killed whole on failure."""
    return _run_in_session
