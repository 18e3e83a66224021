import numpy as np
import pytest

#: The paper's optimum, eq. (13) order (band next to the corner first).
X_STAR = np.array([0.50, 2.29, 7.67, 7.80, 4.91])


@pytest.fixture(scope="session")
def x_star():
    return X_STAR.copy()
