"""Tests of gyroblock._compile: compiled CasADi code computes what the symbolic Function does."""

import casadi as ca
import numpy as np
import pytest

from gyroblock.codegen import compile_function
from gyroblock.simulation import integrators, profiles



def test_compiled_signal_map_equals_the_symbolic_one(tmp_path, monkeypatch):
    monkeypatch.setenv("GYROBLOCK_CACHE", str(tmp_path))
    prof = profiles.as_profile(0.10472)
    f = integrators.block_dae((0, 0, 0), prof.structure)["signals"].map("signals_map50", "serial", 50, [2], [])
    c = compile_function(f)
    if c is None:
        pytest.skip("no C compiler")
    rng = np.random.default_rng(3)
    args = (rng.normal(scale=0.05, size=(f.size1_in(0), 50)), np.linspace(0, 1, 50)[None, :],
            rng.uniform(0.5, 1.5, size=(f.size1_in(2), 1)))
    for a, b in zip(f(*args), c(*args)):
        # the same operations in C: equal up to the compiler's reassociation (none at -O2)
        np.testing.assert_allclose(b.full(), a.full(), rtol=1e-14, atol=1e-14)
    lib = list(tmp_path.glob("signals_map50_*.so"))
    assert len(lib) == 1
    mtime = lib[0].stat().st_mtime_ns
    assert compile_function(f) is not None and lib[0].stat().st_mtime_ns == mtime  # cached, not rebuilt


def test_compile_can_be_turned_off(monkeypatch):
    monkeypatch.setenv("GYROBLOCK_COMPILE", "0")
    x = ca.SX.sym("x")
    assert compile_function(ca.Function("sq", [x], [x**2])) is None
