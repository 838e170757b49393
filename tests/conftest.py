import warnings

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# hypothesis profiles: "default" keeps the robustness suite fast in the default run; select the
# slower one with --hypothesis-profile=thorough. Tests that fix max_examples themselves keep theirs.
settings.register_profile("default", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", max_examples=500, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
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
