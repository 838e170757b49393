import warnings

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# hypothesis profiles. "default" (25 examples, no deadline: the CLI and model examples take up to
# a second each, and the default run must stay fast) is DERANDOMIZED and keeps no example
# database: the default run is a gate, and a gate that finds new failures by chance is flaky (a
# random run once found `rom backbone --a-max 1e308` named `a`). "thorough" (500 examples, random,
# with the local database) is the search for new failures: CI's slow stage runs it
# (--hypothesis-profile=thorough). Tests that fix max_examples themselves keep it.
_SLOW_OK = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=_SLOW_OK,
                          derandomize=True, database=None, print_blob=True)
settings.register_profile("thorough", max_examples=500, deadline=None, suppress_health_check=_SLOW_OK,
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
