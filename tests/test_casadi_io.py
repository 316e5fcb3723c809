"""Tests of gyroblock.casadi_io: evaluate gives what a call gives, as numpy, for every input form."""

import casadi as ca
import numpy as np
import pytest

from gyroblock.casadi_io import evaluate, is_out_of_memory
from gyroblock.interrupts import interrupt_safe


def _function():
    A = ca.SX.sym("A", 2, 3)
    v = ca.SX.sym("v", 3)
    c = ca.SX.sym("c")
    return ca.Function("f", [A, v, c], [ca.mtimes(A, v) * c, A.T, ca.sin(A) + c], ["A", "v", "c"], ["Av", "At", "s"])


def test_outputs_equal_a_call_for_matrices_vectors_and_scalars():
    f = _function()
    rng = np.random.default_rng(1)
    A, v, c = rng.normal(size=(2, 3)), rng.normal(size=3), 0.7
    got = evaluate(f, [A, v, c])
    want = [o.full() for o in f(A, v, c)]
    assert [g.shape for g in got] == [(2, 1), (3, 2), (2, 3)]
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)  # the same evaluation, so bit for bit
    # by name, and a matrix given as its column-major elements
    byname = evaluate(f, {"A": A.reshape(-1, order="F"), "v": v, "c": c}, n_out=1)
    assert len(byname) == 1
    np.testing.assert_array_equal(byname[0], want[0])


def test_missing_inputs_are_zero_and_a_column_broadcasts():
    x = ca.SX.sym("x", 3, 4)
    y = ca.SX.sym("y", 3, 4)
    f = ca.Function("g", [x, y], [x + 2 * y])
    col = np.array([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(evaluate(f, [col])[0], np.tile(col[:, None], (1, 4)))
    np.testing.assert_array_equal(evaluate(f, [None, col[:, None]])[0], f(0, col).full())


def test_bad_arguments_are_named():
    f = _function()
    with pytest.raises(ValueError, match=r"input 'v' of f needs 3 values, got 2"):
        evaluate(f, [np.zeros((2, 3)), np.zeros(2), 1.0])
    with pytest.raises(ValueError, match=r"no input\(s\) \['w'\]"):
        evaluate(f, {"w": 1.0})
    x = ca.SX.sym("x", 3)
    with pytest.raises(ValueError, match="sparse"):
        evaluate(ca.Function("d", [x], [ca.diag(x)]), [np.ones(3)])


def test_a_failing_solver_raises_what_a_call_raises():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    F = interrupt_safe(ca.integrator("F", "cvodes", {"x": x, "p": p, "ode": p * x**2}, 0.0, np.linspace(0, 1, 5),
                                     {"max_num_steps": 500, "reltol": 1e-10, "abstol": 1e-12}))
    xf = evaluate(F, {"x0": 1.0, "p": 0.1}, n_out=1)[0]
    np.testing.assert_allclose(xf[0], 1.0 / (1.0 - 0.1 * np.linspace(0, 1, 5)), rtol=1e-8)  # x' = p x^2: CVODES at rtol 1e-10
    with pytest.raises(RuntimeError):  # blow-up at t = 1/p = 0.1: too much work
        evaluate(F, {"x0": 1.0, "p": 10.0})


def test_bad_alloc_is_told_from_a_failed_call():
    # what CasADi raises when a Function cannot allocate (seen building a 2e6-point map under ulimit -v)
    assert is_out_of_memory(RuntimeError(".../function_internal.cpp:156: Error calling Map::init for 'map2000001': "
                                         "std::bad_alloc"))
    assert is_out_of_memory(MemoryError())
    assert not is_out_of_memory(RuntimeError('CVode returned "CV_TOO_MUCH_WORK"'))
    assert not is_out_of_memory(ValueError("bad_alloc"))  # only CasADi's RuntimeError carries it


@pytest.mark.parametrize("n_steps", [1, 37, 1024, 2500])
def test_chunked_chains_give_what_one_chain_gives(n_steps):
    # evaluate_in_chunks: chains of at most CHUNK_STEPS steps, the last one padded, state carried over
    from gyroblock.casadi_io import CHUNK_STEPS, chunk_length, evaluate_in_chunks

    x, P, u, c = ca.SX.sym("x", 2), ca.SX.sym("P", 4), ca.SX.sym("u", 3), ca.SX.sym("c")
    step = ca.Function("step", [x, P, u, c], [ca.vertcat(0.9 * x[0] + u[0] * c, ca.sin(x[1]) + u[1]),
                                              P * 0.99 + u[2], ca.sumsqr(x) + u[0]])
    rng = np.random.default_rng(5)
    x0, P0, U = rng.normal(size=2), rng.normal(size=4), rng.normal(size=(3, n_steps))
    want = evaluate(step.mapaccum("whole", n_steps, 2), [x0, P0, U, 0.3])
    sizes = []

    def chain(size):
        sizes.append(size)
        return step.mapaccum(f"chain{size}", size, 2)

    got = evaluate_in_chunks(chain, n_steps, [x0, P0, U, 0.3], per_step=[2], n_accum=2, rows={1: [0, 3]})
    np.testing.assert_array_equal(got[0], want[0])  # the same steps in the same order: bit for bit
    np.testing.assert_array_equal(got[1], want[1][[0, 3]])
    np.testing.assert_array_equal(got[2], want[2])
    assert max(sizes) <= CHUNK_STEPS and sizes[-1] == chunk_length(n_steps % CHUNK_STEPS or CHUNK_STEPS)
