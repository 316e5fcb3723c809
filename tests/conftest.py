import importlib

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.load_profile("ci")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def module(name: str):
    """The submodule itself (``gyroblock.design`` etc. are shadowed by functions of that name)."""
    return importlib.import_module(f"gyroblock.{name}")
