"""Tests of gyroblock.solver_options: IPOPT options, solve, and interrupts deferred out of solver plugins."""

import os
import signal
import threading

import casadi as ca
import numpy as np
import pytest

from gyroblock import solver_options as so


class Objective(ca.Callback):
    """f(x) = sum (x - 1)^2 evaluated in Python, sending SIGINT to this process at evaluation ``at``."""

    def __init__(self, at=None):
        ca.Callback.__init__(self)
        self.at, self.calls = at, 0
        self.construct("obj", {"enable_fd": True})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(2, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, 1)

    def eval(self, arg):
        self.calls += 1
        if self.calls == self.at:
            os.kill(os.getpid(), signal.SIGINT)
        x = np.asarray(arg[0]).ravel()
        return [float(np.sum((x - 1.0) ** 2))]


def _solver(obj):
    x = ca.MX.sym("x", 2)
    opts = so.ipopt_options(tol=1e-10, max_iter=50, hessian_approximation="limited-memory")
    return ca.nlpsol("s", "ipopt", {"x": x, "f": obj(x)}, opts)


def test_an_uninterrupted_solve():
    obj = Objective()
    sol, status, iters = so.solve(_solver(obj), x0=[5.0, -3.0])
    assert so.succeeded(status) and iters > 0
    np.testing.assert_allclose(sol["x"].full().ravel(), [1.0, 1.0], atol=1e-6)


def test_sigint_inside_ipopt_stops_the_run_after_an_unperturbed_solve():
    ref = Objective()
    so.solve(_solver(ref), x0=[5.0, -3.0])
    # the SIGINT arrives in the middle of the solve, inside IPOPT's callback (where CasADi would
    # catch a KeyboardInterrupt, print a warning and carry on with a failed evaluation)
    obj = Objective(at=ref.calls // 2)
    with pytest.raises(KeyboardInterrupt):
        so.solve(_solver(obj), x0=[5.0, -3.0])
    assert obj.calls == ref.calls  # the solve ran exactly as the uninterrupted one, then stopped
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


def test_without_the_deferral_casadi_swallows_the_interrupt():
    # the defect this module fixes, shown on the same solve called directly (CasADi 3.8, pinned):
    # no KeyboardInterrupt comes out, IPOPT stops with a status that depends on the interrupt
    ref = Objective()
    so.solve(_solver(ref), x0=[5.0, -3.0])
    obj = Objective(at=ref.calls // 2)
    S = _solver(obj)
    S(x0=[5.0, -3.0])  # returns: the interrupt is gone
    assert not so.succeeded(S.stats()["return_status"]) and obj.calls < ref.calls


def test_deferred_interrupt_delivers_after_the_block():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with so.deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("the block went on")
    assert done == ["the block went on"]
    with pytest.raises(KeyboardInterrupt):  # a second one stops the block at once
        with so.deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            done.append("not reached")
    assert done == ["the block went on"]


def test_deferred_interrupt_chains_an_error_of_the_block():
    with pytest.raises(KeyboardInterrupt) as info:
        with so.deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            raise RuntimeError("Error in Function::call: KeyboardInterrupt")
    assert isinstance(info.value.__cause__, RuntimeError)


def test_deferred_interrupt_respects_an_ignored_sigint_and_other_threads():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with so.deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)  # ignored, as the process asked
    finally:
        signal.signal(signal.SIGINT, old)
    out = []
    x = ca.SX.sym("x", 2)
    S = ca.nlpsol("q", "ipopt", {"x": x, "f": ca.sumsqr(x - 1)}, so.ipopt_options(tol=1e-10, max_iter=50))
    t = threading.Thread(target=lambda: out.append(so.solve(S, x0=[0.0, 0.0])[1]))
    t.start()
    t.join()
    assert so.succeeded(out[0])  # no signal handler is touched outside the main thread


def test_interrupt_safe_forwards_the_function():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [2 * x])
    g = so.interrupt_safe(f)
    assert so.interrupt_safe(g) is g
    assert float(g(3.0)) == 6.0 and g.name() == "f" and g.n_in() == 1
    assert "InterruptSafe" in repr(g)
