"""Tests of gyroblock.layout: named pieces of a flat vector, and the design NLP's use of them."""

import casadi as ca
import numpy as np
import pytest

import gyroblock as gb
from gyroblock.direct_design import nlp
from gyroblock.direct_design.problem import DesignProblem
from gyroblock.layout import Layout


def test_pack_unpack_and_symbols_agree():
    lay = Layout(a=3, b=1, c=2)
    v = lay.pack(a=[1, 2, 3], b=4.0, c=np.array([5.0, 6.0]))
    assert v.tolist() == [1, 2, 3, 4, 5, 6] and lay.size == 6 and lay.names == ("a", "b", "c")
    assert {k: u.tolist() for k, u in lay.unpack(v).items()} == {"a": [1, 2, 3], "b": [4], "c": [5, 6]}
    vec, parts = lay.symbols("p_")
    f = ca.Function("f", [vec], [parts["c"] * 2 + parts["b"]])
    assert np.asarray(f(v)).ravel().tolist() == [14.0, 16.0]
    assert lay.index("c", 1) == 5


@pytest.mark.parametrize("call, words", [
    (lambda lay: lay.pack(a=[1, 2, 3], b=1.0), "missing"),
    (lambda lay: lay.pack(a=[1, 2, 3], b=1.0, c=[1, 2], d=1), "unknown"),
    (lambda lay: lay.pack(a=[1, 2], b=1.0, c=[1, 2]), "'a' must have 3 entries"),
    (lambda lay: lay.unpack(np.zeros(5)), "6 entries"),
    (lambda lay: lay.slice("z"), "not a piece"),
    (lambda lay: lay.index("b", 1), "1 entries"),
])
def test_misuse_is_refused_by_name(call, words):
    with pytest.raises(gb.InvalidParameterError, match=words):
        call(Layout(a=3, b=1, c=2))


def test_the_design_nlp_reads_its_parameters_by_name():
    prob = DesignProblem(np.zeros(3), np.array([40.0, 0.0, 90.0]), "theta3", (1.0, 2.0, 3.0), np.diag([1.0, 2.0, 3.0]),
                         min_sv_output=0.1, min_sv_input=0.2)
    angles = np.r_[0, 0, 0, 40, 0, 90, 10, 20, 30.0]
    p = nlp.NLP_P.unpack(prob.nlp_parameters(angles, 7.0))
    np.testing.assert_allclose(p["theta"], np.radians(angles))
    assert p["a"].tolist() == [1.0, 2.0, 3.0] and p["J_scale"].tolist() == [7.0]
    np.testing.assert_array_equal(p["W"].reshape(3, 3, order="F"), np.diag([1.0, 2.0, 3.0]))
    assert (p["s_out"][0], p["s_in"][0]) == (0.1, 0.2)
    # the free sets are named angles of the nine
    assert nlp.FREE_IDX["theta3"] == (6, 7, 8) and nlp.FREE_IDX["theta21+theta3"] == (3, 6, 7, 8)
