import os
import sys

import numpy as np
import pytest

import pinadapt

_FORKED_AWAY = []  # the zmq contexts of the parent: kept, never terminated in a child


def _fresh_meshcat_context() -> None:
    """meshcat's ViewerWindow holds one zmq context, made when meshcat.visualizer is
    imported; zmq is not fork-safe, so in a process forked after that import (mutmut runs
    each mutant's tests in a fork of a process that ran the suite) a new viewer would wait
    forever on the parent's context. The child gets a context of its own."""
    module = sys.modules.get("meshcat.visualizer")
    if module is not None:
        import zmq

        _FORKED_AWAY.append(module.ViewerWindow.context)
        module.ViewerWindow.context = zmq.Context()


os.register_at_fork(after_in_child=_fresh_meshcat_context)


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
