import numpy as np
import pytest

from qpforce import robots


@pytest.fixture(scope="session")
def model1():
    return robots.load("model1")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
