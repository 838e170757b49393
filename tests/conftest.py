import warnings

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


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
