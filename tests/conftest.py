import numpy as np
import pytest

#: The paper's optimum, eq. (13) order (band next to the corner first).
X_STAR = np.array([0.50, 2.29, 7.67, 7.80, 4.91])


@pytest.fixture(scope="session")
def x_star():
    return X_STAR.copy()


def pytest_runtest_setup(item):
    """Skip a test parametrised with an optimiser whose extra is not installed (tests/extras.py):
    a core install runs the optimiser tests of the core methods and skips the others."""
    from extras import optimizer_skip_reason

    callspec = getattr(item, "callspec", None)
    for value in callspec.params.values() if callspec is not None else ():
        why = optimizer_skip_reason(value)
        if why:
            pytest.skip(why)
