"""Tests of direct_design.tiebreak: one optimum among orientations of equal J."""

import numpy as np
import pytest

from gyroblock.direct_design import tiebreak as tb
from gyroblock.direct_design.solve import Candidate
from gyroblock.step_response import direction_overshoot_summary


def _c(J, s_out, F, th3, lineage=-1, family=-1):
    return Candidate(angles=np.r_[0, 0, 0, 40, 0, 90, th3], J=J, P=np.eye(3), F=F, eigenvalues=np.linalg.eigvals(F),
                     sigma_min_output=s_out, sigma_min_input=0.3, status="x", origin="ipopt", lineage=lineage,
                     family=family)


FAST = np.diag([-1.0, -2.0, -3.0])
OSC = np.array([[-0.2, -3.0, 0.0], [3.0, -0.2, 0.0], [0.0, 0.0, -1.0]])


def test_conditioning_decides_first():
    a = _c(10.0, 0.1, OSC, (1, 1, 1))
    b = _c(10.0 * (1 + 0.5 * tb.EQUAL_J_RTOL), 0.2, OSC, (2, 2, 2))
    worse = _c(10.0 * (1 + 10 * tb.EQUAL_J_RTOL), 0.5, FAST, (3, 3, 3))  # better conditioned, higher J
    chosen, n = tb.choose([a, worse, b])
    assert chosen is b and n == 2


def test_then_the_worst_case_overshoot():
    assert direction_overshoot_summary(OSC)["worst_pct"] > direction_overshoot_summary(FAST)["worst_pct"] + 1
    a = _c(10.0, 0.2, OSC, (1, 1, 1))
    b = _c(10.0, 0.2 * (1 - 0.1 * tb.SIGMA_TIE_RTOL), FAST, (2, 2, 2))
    assert tb.choose([a, b])[0] is b


def test_then_the_smallest_angles_whatever_the_order_or_branch():
    a = _c(10.0, 0.2, FAST, (5, 5, 5), lineage=7)
    b = _c(10.0, 0.2, FAST, (1, 1, 1), lineage=3)
    # the rule looks at the candidates alone: never at a branch number or the order given
    assert tb.choose([a, b])[0] is b and tb.choose([b, a])[0] is b
    assert tb.choose([a, b.with_(lineage=99)])[0].lineage == 99


def test_a_family_is_equal_whatever_the_rounding_of_its_J():
    a = _c(1e7, 0.001, FAST, (1, 1, 1), family=4)
    twin = _c(1e7 * (1 + 1e-7), 0.02, FAST, (2, 2, 2), family=4)  # derived by symmetry: equal J exactly
    other = _c(1e7 * (1 + 1e-7), 0.05, FAST, (3, 3, 3), family=5)
    eq = tb.equal_J([other, a, twin])
    assert eq[0] is a and twin in eq and other not in eq
    assert tb.choose([other, a, twin]) == (twin, 2)


def test_choose_needs_candidates():
    with pytest.raises(ValueError):
        tb.choose([])
