"""An independent numpy model of the gyros (1) with Q = kappa beta and of the onboard algorithm (2).

Written from the paper's equations with numpy and scipy, without gyroblock.model, so that tests
check the CasADi model and not only its plumbing (used by tests/test_simulation_*.py).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def dcm_deg(angles):
    t1, t2, t3 = np.radians(angles)
    c1, s1, c2, s2, c3, s3 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    return np.array(
        [
            [c2 * c3, c2 * s3, -s2],
            [s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2],
            [c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2],
        ]
    )


def K(b):
    return np.array([[1, 0, 0], [0, np.cos(b), np.sin(b)], [0, -np.sin(b), np.cos(b)]])


class NumpyBlock:
    """(1) for three identical gyros, Q = kappa beta, and (2), in plain numpy (paper, Sec. 1)."""

    def __init__(self, o, H=1.0, A=1e-3, B=1e-3, c=0.144, kappa=10.0):
        self.N = [dcm_deg(a) for a in o.angles_deg]
        self.H, self.A, self.B, self.c, self.kappa = H, A, B, c, kappa

    def rhs(self, t, s, w, dw):
        beta, dbeta, x = s[0:3], s[3:6], s[6:9]
        dd = np.empty(3)
        rows, rhs = [], []
        for i in range(3):
            D = K(beta[i]) @ self.N[i]
            Q = self.kappa * beta[i]
            w2, w3 = D[1] @ w, D[2] @ w
            dd[i] = (-self.H * w2 - self.B * w2 * w3 - self.c * dbeta[i] - Q) / self.A - D[0] @ dw
            x2, x3 = D[1] @ x, D[2] @ x
            rows.append(self.A * D[0])
            rhs.append(-self.A * dd[i] - self.c * dbeta[i] - Q - self.H * x2 - self.B * x2 * x3)
        dx = np.linalg.solve(np.array(rows), np.array(rhs))
        return np.concatenate([dbeta, dd, dx])

    def equilibrium_residual(self, beta, x, w):
        """(2) at the gyros' steady state (beta' = beta'' = 0): H d2.x + B (d2.x)(d3.x) + Q, per gyro."""
        out = []
        for i in range(3):
            D = K(beta[i]) @ self.N[i]
            out.append(self.H * D[1] @ x + self.B * (D[1] @ x) * (D[2] @ x) + self.kappa * beta[i])
        return np.array(out)

    def jacobian(self, s, w, eps=1e-7):
        """Central-difference Jacobian of the constant-w RHS (1/s)."""
        J = np.empty((9, 9))
        for k in range(9):
            d = np.zeros(9)
            d[k] = eps * max(1.0, abs(s[k]))
            J[:, k] = (self.rhs(0, s + d, w, np.zeros(3)) - self.rhs(0, s - d, w, np.zeros(3))) / (2 * d[k])
        return J


def scipy_step(o, w, t_eval, eps=1e-10):
    """Step response without the jump formula: w rises linearly over [0, eps] from rest.

    Over [0, eps] only the gyros move (the onboard algorithm starts at 0+ with x = 0, it is not
    fed the impulse); from eps on the full system. The time shift eps costs O(eps * 1000/s).
    """
    blk = NumpyBlock(o)
    w = np.asarray(w, float)

    def f_ramp(t, s):
        r = blk.rhs(t, np.concatenate([s, np.zeros(3)]), w * t / eps, w / eps)
        return r[:6]

    r0 = solve_ivp(f_ramp, (0.0, eps), np.zeros(6), method="DOP853", rtol=1e-13, atol=1e-16)
    s0 = np.concatenate([r0.y[:, -1], np.zeros(3)])
    r = solve_ivp(lambda t, s: blk.rhs(t, s, w, np.zeros(3)), (eps, t_eval[-1]), s0, method="DOP853",
                  rtol=1e-12, atol=1e-15, dense_output=True)
    assert r.success
    te = np.clip(t_eval, eps, None)
    return r.sol(te).T, s0
