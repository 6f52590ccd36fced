import numpy as np
import pytest

import pinadapt


@pytest.fixture(scope="session")
def two_link():
    return pinadapt.load_robot("two_link")


@pytest.fixture(scope="session")
def ur5():
    return pinadapt.load_robot("ur5")


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


@pytest.fixture
def write_urdf(tmp_path):
    def write(text, name="arm.urdf"):
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
