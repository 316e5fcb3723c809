"""Classical geometries, gyro frames and invariants (gyroblock.redundancy.geometry)."""

import math

import numpy as np
import pytest

from gyroblock.errors import InvalidParameterError
from gyroblock.orientation import is_proper_rotation
from gyroblock.redundancy import geometry as geo

RNG = np.random.default_rng(11)


def _random_rotation():
    q = RNG.normal(size=4)
    q /= np.linalg.norm(q)
    a, b, c, d = q
    return np.array([[a*a+b*b-c*c-d*d, 2*(b*c-a*d), 2*(b*d+a*c)], [2*(b*c+a*d), a*a-b*b+c*c-d*d, 2*(c*d-a*b)],
                     [2*(b*d-a*c), 2*(c*d+a*b), a*a-b*b-c*c+d*d]])


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_the_magic_cone_is_a_tight_frame(n):
    H = geo.cone_axes(n)
    np.testing.assert_allclose(H.T @ H, n / 3 * np.eye(3), atol=1e-12)
    assert geo.MAGIC_ANGLE_DEG == pytest.approx(54.7356, abs=5e-5)


def test_four_magic_cone_axes_are_the_cube_diagonals_and_the_dodecahedron_is_equiangular():
    assert geo.geometry_invariants(geo.cone_axes(4))["abs_cosines"] == pytest.approx(np.full(6, 1 / 3), abs=1e-12)
    cube = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
    assert geo.same_geometry(geo.cone_axes(4), cube)
    D = geo.dodecahedron_axes()
    assert geo.geometry_invariants(D)["abs_cosines"] == pytest.approx(np.full(15, 1 / math.sqrt(5)), abs=1e-12)
    np.testing.assert_allclose(D.T @ D, 2 * np.eye(3), atol=1e-12)


def test_gyro_frames_are_rotations_about_their_input_axes():
    H = geo.dodecahedron_axes()
    N = geo.gyro_frames(H, RNG.uniform(-np.pi, np.pi, 6))
    assert all(is_proper_rotation(Ni) for Ni in N)
    np.testing.assert_allclose(N[:, 1, :], H, atol=1e-15)
    np.testing.assert_allclose(geo.gyro_frames(np.array([[0, 1.0, 0], [1, 0, 0], [0, 0, 1]]))[0], np.eye(3))


def test_equivalent_geometries_are_recognised_as_one():
    """A rotated, relabelled copy with reversed axes is the same geometry; another cone angle is not."""
    H = geo.dodecahedron_axes()
    R = _random_rotation()
    copy = (H @ R.T)[RNG.permutation(6)] * RNG.choice([-1.0, 1.0], (6, 1))
    assert geo.same_geometry(H, copy, tol=1e-12)
    assert not geo.same_geometry(geo.cone_axes(6), H)  # both tight frames, not the same geometry
    assert geo.same_geometry(geo.cone_axes(6), H, strict=False)
    assert not geo.same_geometry(geo.cone_axes(4), geo.cone_axes(4, 50.0), strict=False)


def test_bad_axes_are_refused():
    with pytest.raises(InvalidParameterError, match="unit"):
        geo.geometry_invariants(2 * geo.cone_axes(4))
    with pytest.raises(InvalidParameterError, match=r"\(n, 3\)"):
        geo.geometry_invariants(np.eye(2))
