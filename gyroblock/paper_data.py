"""Numbers printed in the paper, transcribed.

V. V. Aleshkin, "Optimization of the orientation of rate gyroscopes in a block with algorithmic
compensation of their errors" (Saratov State Technical University; Russian original).

These are *data to compare against*, never used as results, with one exception: the paper's
experiment (its Section 3 step of 0.10472 rad/s on each axis, :data:`STEP_RAD_S`) is the default
input of the simulations. The printed A_ij follow the paper-printed convention
(:mod:`gyroblock.conventions`); the printed orientations of gyro 3 are reported by
:mod:`gyroblock.paper_method` and :mod:`gyroblock.reports.audit` as they evaluate, not as claimed.
"""

from __future__ import annotations

import numpy as np

#: theta^2_1 of the printed example, degrees
EXAMPLE_THETA21_DEG = 140.0

#: printed A_ij at theta^2_1 = 140 deg, a_j = 1 (symmetric, assembled from the six values)
EXAMPLE_A = np.array(
    [
        [3.2468, 0.7536, 0.6575],
        [0.7536, 5.5973, -1.5834],
        [0.6575, -1.5834, 1.8571],
    ]
)

#: printed N^3 at theta^2_1 = 140 deg
EXAMPLE_N3 = np.array(
    [
        [-0.5130, -0.6135, -0.6004],
        [-0.8196, 0.5580, 0.1302],
        [0.2551, 0.5588, -0.7890],
    ]
)

#: printed Euler angles of gyro 3 at theta^2_1 = 140 deg, degrees
EXAMPLE_THETA3_DEG = np.array([170.627, 36.917, 230.125])

#: the "best results" orientation of Sec. 3
BEST_THETA21_DEG = 220.0
BEST_THETA3_DEG = np.array([43.234, 57.565, 35.823])

#: printed band of theta^2_1 where (10)-(12) have solutions, degrees (180 excluded)
PRINTED_BAND_DEG = (140.0, 220.0)

#: Sec. 3: the step of the angular velocity on each body axis, rad/s (6 deg/s)
STEP_RAD_S = 0.10472

#: Sec. 3 claims
SETTLED_AFTER_S = 1.31e-2
SPEEDUP_CLAIM = 4.0
STATIC_ERROR_PCT_CLAIM = 1e-7
CLASSIC_ERROR_PCT_CLAIM = 3.3
