"""Tests of gyroblock.mounting: the mounting margin against independent references.

The references here share no code with the module: the mounted DCMs come from
``scipy.spatial.transform.Rotation.from_rotvec`` (the module uses its own Rodrigues formula and
Routh-Hurwitz test), stability from ``np.linalg.eigvals`` of ``-M^{-1} N_in``.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import gyroblock as gb
from gyroblock import mounting as mt
from gyroblock.errors import InvalidParameterError, ResourceLimitError, ShapeError

#: a well-conditioned stable block built by hand (round angles; sigma_min(M) 0.37, sigma_min(N_in) 0.25)
HAND = gb.BlockOrientation.paper(40.0, (270.0, 30.0, 180.0))


def mounted(orientation, delta):
    """(3, 3, 3) DCMs ``R(delta_i) N^i``, ``R(d) = exp(-[d]x)``: the transpose of scipy's active rotation."""
    N = orientation.dcms
    d = np.asarray(delta, float).reshape(3, 3)
    return np.stack([Rotation.from_rotvec(d[i]).as_matrix().T @ N[i] for i in range(3)])


def eigenvalues(orientation, delta):
    N = mounted(orientation, delta)
    return np.linalg.eigvals(-np.linalg.solve(N[:, 0], N[:, 1]))


def alpha(orientation, delta):
    """Spectral abscissa of F of the mounted block."""
    return float(np.max(eigenvalues(orientation, delta).real))


def near_singular(orientation, sigma):
    """``orientation`` with gyro 3 turned until its input axis is ``sigma`` (rad) off the plane of the others'.

    The turn is about ``n_2^3 x n`` (n the unit normal of the plane of gyros 1 and 2's input axes),
    which moves the input axis straight towards the plane; the angle is the root of a smooth
    function (brentq), so the block is the same on every machine to rounding.
    """
    N = orientation.dcms
    n = np.cross(N[0, 1], N[1, 1])
    n /= np.linalg.norm(n)
    a = np.cross(N[2, 1], n)
    a /= np.linalg.norm(a)

    def turned(s):
        return N[2] @ Rotation.from_rotvec(s * a).as_matrix().T

    side = math.copysign(1.0, N[2, 1] @ n)
    lo, hi = sorted((0.0, -side * math.pi / 2))
    s = brentq(lambda s: turned(s)[1] @ n - side * sigma, lo, hi, xtol=1e-15)
    return gb.BlockOrientation(orientation.theta1_deg, orientation.theta2_deg, tuple(gb.euler_from_dcm(turned(s))))


@pytest.fixture(scope="module")
def singular_block():
    o = near_singular(HAND, 1e-6)
    assert np.linalg.svd(o.input_axes, compute_uv=False)[-1] == pytest.approx(1e-6, rel=0.5)
    assert alpha(o, np.zeros(9)) < 0  # checked stable: the slow eigenvalue is about -1e-6
    return o


# --------------------------------------------------------------------------------------------
# first order


@pytest.mark.parametrize("which", ["hand", "near-singular"])
def test_gradient_matches_finite_differences(which, singular_block):
    """grad Re lambda of the critical eigenvalue (the derivation in the module docstring) against
    central differences of that eigenvalue (tracked as the nearest one) through scipy's rotations.

    Step h: 1e-6 rad (1e-8 rad on the near-singular block, below its margin of ~7e-7 rad).
    Central differences err by h^2/6 |f'''| (f''' of order |g| or below here: < 1e-12 relative)
    plus rounding eps |F| kappa / h (kappa < 10: < 3e-9 relative at h = 1e-8), so 1e-6 relative
    to |g| is a margin of two orders or more.
    """
    o = HAND if which == "hand" else singular_block
    h = 1e-6 if which == "hand" else 1e-8
    m = mt.mounting_margin(o, samples=0)
    lam = m.critical_eigenvalue

    def re_crit(delta):
        ev = eigenvalues(o, delta)
        return ev[np.argmin(np.abs(ev - lam))].real

    fd = np.array([(re_crit(h * e) - re_crit(-h * e)) / (2 * h) for e in np.eye(9)])
    g = np.array(m.gradient)
    assert np.max(np.abs(fd - g)) <= 1e-6 * np.linalg.norm(g)
    # first-order margin = -Re lambda / |g| minimized over the eigenvalues: at least the critical one's
    assert m.first_order_deg == pytest.approx(math.degrees(-lam.real / np.linalg.norm(g)), rel=1e-12)


def test_abscissa_gradient_at_a_mounted_block():
    """The gradient in delta itself at delta != 0 (the left-Jacobian correction) against central
    differences of the spectral abscissa (rightmost eigenvalue simple there; same error budget)."""
    delta = np.random.default_rng(3).standard_normal(9) * 0.1
    a, g = mt.abscissa_gradient(HAND, delta)
    assert a == pytest.approx(alpha(HAND, delta), abs=1e-13)
    h = 1e-6
    fd = np.array([(alpha(HAND, delta + h * e) - alpha(HAND, delta - h * e)) / (2 * h) for e in np.eye(9)])
    assert np.max(np.abs(fd - g)) <= 1e-6 * np.linalg.norm(g)


# --------------------------------------------------------------------------------------------
# the margin against sampling and the boundary


@pytest.mark.parametrize("which", ["hand", "near-singular"])
def test_margin_is_the_stability_boundary(which, singular_block):
    o = HAND if which == "hand" else singular_block
    m = mt.mounting_margin(o)
    r = math.radians(m.margin_deg)
    d = np.array(m.worst_direction)
    assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-12)
    # along the worst direction: stable just below, unstable just beyond (bracket 1e-6 relative)
    assert alpha(o, (1 - 1e-4) * r * d) < 0 < alpha(o, (1 + 1e-4) * r * d)
    # below the margin along 400 random directions of smaller norm (uniform in (0, 0.99] x margin):
    # all stable (the margin is the nearest boundary point up to REFINE_RTOL, far inside 1 %)
    rng = np.random.default_rng(2024)
    z = rng.standard_normal((400, 9))
    z *= (0.99 * r * rng.uniform(0.0, 1.0, (400, 1)) ** (1 / 9)) / np.linalg.norm(z, axis=1, keepdims=True)
    assert all(alpha(o, x) < 0 for x in z)
    # and the margin is not pessimistic by much: at twice the margin some directions are unstable
    z2 = rng.standard_normal((400, 9))
    z2 *= 2 * r / np.linalg.norm(z2, axis=1, keepdims=True)
    assert np.mean([alpha(o, x) < 0 for x in z2]) < 1.0
    # the module's own sampling check says the same
    assert m.stable_fraction_at_margin == 1.0 and m.stable_fractions[0] == 1.0 and m.n_samples == 64
    # first order and the bisection along its direction bound the margin from above where they apply
    assert m.margin_deg <= m.bisection_deg * (1 + 1e-12)


def test_near_singular_block_is_not_mountable(singular_block):
    """The slow eigenvalue crosses 0 where N_in turns singular: to first order in sigma_min the
    nearest such mounting error has norm sigma sqrt(sum_i u_i^2 / |n_i x v|^2) (u, v the singular
    vectors of sigma_min, n_i the input axes: row i must turn by sigma u_i / |n_i x v| to cancel
    it), an independent reference for the margin."""
    o = singular_block
    m = mt.mounting_margin(o)
    U, s, Vt = np.linalg.svd(o.input_axes)
    u, v = U[:, -1], Vt[-1]
    ref = s[-1] * math.sqrt(sum(u[i] ** 2 / np.linalg.norm(np.cross(o.input_axes[i], v)) ** 2 for i in range(3)))
    assert math.radians(m.margin_deg) == pytest.approx(ref, rel=1e-3)
    assert m.stable and m.verdict == mt.NOT_MOUNTABLE and not m.mountable
    text = mt.verdict_text(m)
    assert text.startswith("NOT MOUNTABLE") and "ILL-CONDITIONED" in text and "sigma_min(N_in)" in text
    assert "real eigenvalue crosses 0" in m.reason


def test_designed_block_at_40_deg_is_mountable_by_degrees(j_optimal_40):
    m = mt.mounting_margin(j_optimal_40.orientation)
    assert m.stable and m.mountable and m.margin_deg > 1.0
    assert not m.ill_conditioned and "ILL-CONDITIONED" not in mt.verdict_text(m)
    assert mt.verdict_text(m).startswith("mountable: stable for every mounting error up to")


def test_relabelling_gyros_1_and_2_keeps_the_margin(singular_block):
    """Swapping two gyros permutes the rows of M and N_in alike: the same F, the same mounting errors."""
    for o in (HAND, singular_block):
        a = mt.mounting_margin(o, samples=0)
        b = mt.mounting_margin(gb.BlockOrientation(o.theta2_deg, o.theta1_deg, o.theta3_deg), samples=0)
        assert b.margin_deg == pytest.approx(a.margin_deg, rel=1e-5)
        assert b.first_order_deg == pytest.approx(a.first_order_deg, rel=1e-9)
        assert np.allclose(np.array(b.gradient).reshape(3, 3)[[1, 0, 2]], np.array(a.gradient).reshape(3, 3),
                           atol=1e-9 * np.linalg.norm(a.gradient))


def test_verdict_compares_with_the_reference_tolerance():
    assert mt.default_tolerance_deg() == 3.0 * gb.ErrorBudget.reference().misalignment_arcmin / 60.0
    m = mt.mounting_margin(HAND, samples=0)
    assert m.tolerance_deg == mt.default_tolerance_deg()
    assert mt.mounting_margin(HAND, tolerance_deg=1.01 * m.margin_deg, samples=0).verdict == mt.NOT_MOUNTABLE
    assert mt.mounting_margin(HAND, tolerance_deg=0.99 * m.margin_deg, samples=0).verdict == mt.MOUNTABLE
    # the nine angles are accepted as well as the BlockOrientation, and an array of blocks
    assert repr(mt.mounting_margin(HAND.angles_deg.ravel(), samples=0)) == repr(m)
    assert [repr(x) for x in mt.mounting_margins(np.stack([HAND.angles_deg] * 2), samples=0)] == [repr(m)] * 2


def test_ill_conditioned_threshold_is_the_sweeps_one():
    from gyroblock.direct_design import sweeps

    assert mt.ILL_CONDITIONED_SIGMA == sweeps.ILL_CONDITIONED_SIGMA


# --------------------------------------------------------------------------------------------
# blocks without a margin, many blocks, bad input


def test_unstable_and_singular_blocks_get_margin_zero_and_words():
    t = HAND.theta3_deg
    # gyro 3 turned 180 deg about its output axis: its input row changes sign, so det F does, and
    # a stable 3x3 F (det F < 0) becomes one with det F > 0: not Hurwitz
    unstable = HAND.with_gyro3((t[0] + 180.0, t[1], t[2]))
    singular_m = HAND.with_gyro3((0.0, 0.0, 0.0))              # output axes e1, e2, e1
    singular_n = gb.BlockOrientation((0, 0, 0), (90, 0, 90), (0, 45, 0))   # input axes e2, e3, e2
    cases = {unstable: "not stable (max Re lambda", singular_m: "M is singular", singular_n: "N_in is singular"}
    for o, words in cases.items():
        m = mt.mounting_margin(o)
        assert m.margin_deg == 0.0 and not m.stable and m.verdict == mt.NOT_MOUNTABLE
        assert words in m.reason and mt.verdict_text(m).startswith("NOT MOUNTABLE: ")
        assert m.n_samples == 0 and math.isnan(m.stable_fraction_at_margin)


def test_many_blocks_at_once_match_one_by_one_and_are_boundaries():
    """mounting_margins over seeded random blocks: the same results as one call per block, never a
    crash, and every finite margin an instability boundary by the independent test."""
    rng = np.random.default_rng(11)
    blocks = [gb.BlockOrientation(*rng.uniform(-180, 180, (3, 3))) for _ in range(30)]     # mostly unstable
    blocks += [HAND.with_gyro3(np.add(HAND.theta3_deg, rng.uniform(-40, 40, 3))) for _ in range(30)]
    blocks += [HAND, HAND.with_gyro3((0.0, 0.0, 0.0))]
    many = mt.mounting_margins(blocks, samples=16)
    assert len(many) == len(blocks) and mt.mounting_margins([]) == ()
    for o, m in zip(blocks[::7] + blocks[-2:], many[::7] + many[-2:]):   # the same to rounding
        one = mt.mounting_margin(o, samples=16)
        assert (one.verdict, one.stable, one.reason[:20]) == (m.verdict, m.stable, m.reason[:20])
        assert one.margin_deg == pytest.approx(m.margin_deg, rel=1e-4)
    n_finite = 0
    for o, m in zip(blocks, many):
        assert (m.margin_deg > 0) == m.stable
        if m.stable and math.isfinite(m.margin_deg):
            n_finite += 1
            r, d = math.radians(m.margin_deg), np.array(m.worst_direction)
            assert alpha(o, (1 - 1e-5) * r * d) < 0 < alpha(o, (1 + 1e-5) * r * d)
    assert n_finite >= 10
    # both ways out of the left half-plane occur: an eigenvalue through 0 (or a pair through the
    # imaginary axis), and one through infinity where M turns singular
    assert any("coplanar" in m.reason for m in many) and any("crosses" in m.reason for m in many)


def test_bad_input_is_refused_by_name(monkeypatch):
    with pytest.raises(InvalidParameterError, match="orientation"):
        mt.mounting_margin("40 deg")
    with pytest.raises(ShapeError, match="orientation"):
        mt.mounting_margin([0.0, 1.0, 2.0])
    with pytest.raises(InvalidParameterError, match="orientation"):
        mt.mounting_margin([math.nan] * 9)
    with pytest.raises(InvalidParameterError, match="tolerance_deg"):
        mt.mounting_margin(HAND, tolerance_deg=-1.0)
    with pytest.raises(InvalidParameterError, match="samples"):
        mt.mounting_margin(HAND, samples=2.5)
    with pytest.raises(InvalidParameterError, match="seed"):
        mt.mounting_margin(HAND, seed=True)
    with pytest.raises(InvalidParameterError, match=r"orientations\[1\]"):
        mt.mounting_margins([HAND, None])
    with pytest.raises(InvalidParameterError, match="orientations"):
        mt.mounting_margins(HAND)
    with pytest.raises(ShapeError, match="delta_rad"):
        mt.abscissa_gradient(HAND, [0.0, 1.0])
    with pytest.raises(InvalidParameterError, match="margin"):
        mt.verdict_text(0.5)
    monkeypatch.setenv("GYROBLOCK_MAX_MEMORY", "1M")
    with pytest.raises(ResourceLimitError, match="samples=1000000"):
        mt.mounting_margin(HAND, samples=10**6)
