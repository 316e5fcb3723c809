"""Tests of gyroblock.solver_options: IPOPT options, and solve with interrupts deferred out of IPOPT."""

import os
import signal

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
    np.testing.assert_allclose(sol["x"].ravel(), [1.0, 1.0], atol=1e-6)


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
