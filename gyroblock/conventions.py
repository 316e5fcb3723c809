"""The two sign conventions of the paper's block, as placements plus weights.

``"physical"`` (default)
    The block of the paper's Fig. 1 as equations (1) and (4) give it: gyro 1 with N^1 = I, so
    gyro 1's row of (4) reads ``A y1' + H y2 = 0``, i.e. y1' = -y2 in tau = (H/A) t, and the full
    criterion (8) with the weights as given.
``"paper-printed"``
    Exists only to reproduce the paper's printed numbers. The printed third line of (7) and the
    printed Riccati equations (9) are written for y1' = -y2, but the printed A_ij at 140 deg
    solve (9) only with y1' = +y2 and without the a_1 term. That is a physical block too: gyro 1
    turned 180 deg about its output axis, theta^1 = (180, 0, 0) deg, N^1 = diag(1, -1, -1)
    (input and spin axes reversed), with weights (0, a_2, a_3). So the convention is a placement
    plus weights, and the model needs no special sign anywhere.

With a_1 = 0 the two are one system seen twice: the physical reduced system at theta^2_1 equals
the paper-printed one at theta^2_1 + 180 deg after y2 -> -y2, which is why the paper's band
140..220 deg maps onto a band around 0 deg in the physical convention.
"""

from __future__ import annotations

from typing import Any

from .orientation import PAPER_GYRO1_DEG, PAPER_PRINTED_GYRO1_DEG, BlockOrientation
from .params import Weights, as_weights
from .validation import choice

__all__ = ["CONVENTIONS", "convention_setup", "base_orientation"]

#: the convention names, the physical one first (the default everywhere)
CONVENTIONS = ("physical", "paper-printed")


def convention_setup(convention: str, weights: Any = (1.0, 1.0, 1.0)) -> tuple[tuple[float, float, float], Weights]:
    """Gyro 1's angles and the effective weights of a convention.

    Parameters
    ----------
    convention : {"physical", "paper-printed"}
    weights : sequence of 3 float
        a_j of criterion (8) as given.

    Returns
    -------
    gyro1_deg : tuple of 3 float
        (0, 0, 0) or (180, 0, 0) degrees.
    weights : Weights
        As given, or with a_1 = 0 for "paper-printed".
    """
    choice(convention, "convention", CONVENTIONS)
    w = as_weights(weights)
    if convention == "physical":
        return PAPER_GYRO1_DEG, w
    return PAPER_PRINTED_GYRO1_DEG, Weights((0.0, w.a[1], w.a[2]))


def base_orientation(theta21_deg: float, convention: str) -> BlockOrientation:
    """The convention's placement of gyros 1 and 2 at theta^2_1 (gyro 3 a placeholder, (0, 45, 0) deg)."""
    g1, _ = convention_setup(convention)
    return BlockOrientation.paper(theta21_deg, (0.0, 45.0, 0.0), g1)
