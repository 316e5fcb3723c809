"""Shared fixtures: expensive results are computed once per test session.

Sections: general; notebooks (each registered notebook executed once, small parameters);
design (direct_design results shared by several test files); estimation.
"""

import nbformat
import numpy as np
import pytest
from hypothesis import settings

from gyroblock import notebooks as nbs

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.load_profile("ci")


# --------------------------------------------------------------------------------------------
# general


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


# --------------------------------------------------------------------------------------------
# notebooks


@pytest.fixture(scope="session")
def executed(tmp_path_factory):
    """name -> (executed notebook path, out_dir): each registered notebook run once per session,
    with its small parameters."""
    cache = {}

    def run(name):
        if name not in cache:
            out = tmp_path_factory.mktemp(name)
            cache[name] = (nbs.run_notebook(name, out, size="small", progress=False), out)
        return cache[name]

    return run


def assert_executed_without_errors(path):
    """The executed notebook at ``path``: every code cell ran, none raised."""
    nb = nbformat.read(path, as_version=4)
    for i, c in enumerate(c for c in nb.cells if c.cell_type == "code"):
        assert c.execution_count is not None, f"{path.name}: code cell {i} was not executed"
        errors = [o for o in c.outputs if o.output_type == "error"]
        assert not errors, f"{path.name}: code cell {i} raised {errors[0].ename}: {errors[0].evalue}"
    return nb


# --------------------------------------------------------------------------------------------
# design


# --------------------------------------------------------------------------------------------
# estimation
