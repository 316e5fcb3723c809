"""The block: n >= 3 rate gyros, each with its orientation in the body frame and its parameters.

A :class:`Block` is what every design, simulation and Monte Carlo of the package is about: for
each gyro i its direction-cosine matrix N^i (rows: output, input and spin axis of the case in the
body frame U; :mod:`gyroblock.orientation`), given by its Euler angles
``N^i = R1(theta^i_1) R2(theta^i_2) R3(theta^i_3)`` in degrees, and its :class:`~gyroblock.params.GyroParams`;
and which of those angles are *free*, to be chosen by a design. A free angle has no value (NaN)
until a design gives it one.

Constructors:

* :meth:`Block.paper` — the paper's placement (Fig. 1): gyro 1 with N^1 = I (or turned 180 deg
  about its output axis for the paper-printed convention), gyro 2 at (theta^2_1, 0, 90 deg), gyro
  3 given or free;
* :meth:`Block.from_euler` — any placement of n gyros from an (n, 3) array of angles (NaN: free);
* :meth:`Block.from_dcm` — any placement from an (n, 3, 3) array of proper rotations;
* :meth:`Block.free` — n gyros, gyro 1 fixed at N^1 = I as the reference, the others free.

A block is frozen and round-trips through JSON (:meth:`Block.to_json`, :meth:`Block.from_json`).
Functions of the package that do not yet support n != 3 gyros refuse such a block with
:class:`UnsupportedBlockError`, naming what they support.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .errors import InvalidParameterError, ShapeError
from .orientation import (
    PAPER_GYRO1_DEG,
    PAPER_PRINTED_GYRO1_DEG,
    BlockOrientation,
    dcm_rad,
    euler_from_dcm,
    is_proper_rotation,
)
from .params import PAPER_GYRO, GyroParams
from .validation import angle_deg, choice, integer

__all__ = ["BLOCK_SCHEMA", "CONVENTIONS", "EULER_CONVENTION", "MAX_GYROS", "Block", "UnsupportedBlockError", "as_block",
           "require_gyros"]

#: the Euler-angle convention of every block, in words (the README's "Model and conventions")
EULER_CONVENTION = ("N = R1(theta_1) R2(theta_2) R3(theta_3), passive rotations about the case's own axes in turn; "
                    "rows of N: output, input, spin axis of the gyro case in the body frame U; degrees")
#: the sign conventions a paper placement can be built in (:mod:`gyroblock.conventions`)
CONVENTIONS = ("physical", "paper-printed")
#: the most gyros a block may have (redundant strapdown blocks carry 4 to 6; 12 leaves room)
MAX_GYROS = 12
#: version of the JSON form of a block
BLOCK_SCHEMA = 1


class UnsupportedBlockError(InvalidParameterError):
    """A block this function does not support (another number of gyros, free angles where none may be)."""


def _gyro_params(params: Any, n: int) -> tuple[GyroParams, ...]:
    if params is None:
        return (PAPER_GYRO,) * n
    if isinstance(params, GyroParams):
        return (params,) * n
    try:
        seq = tuple(params)
    except TypeError as exc:
        raise InvalidParameterError(f"params must be a GyroParams or a sequence of {n}, got {params!r}") from exc
    if len(seq) != n or not all(isinstance(p, GyroParams) for p in seq):
        raise ShapeError(f"params must be a GyroParams or a sequence of {n} GyroParams (one per gyro), got {params!r}")
    return seq


def _angle_rows(angles: Any, name: str) -> tuple[tuple[float, float, float], ...]:
    """(n, 3) angles in degrees, NaN for a free angle, each finite one reduced exactly to one turn."""
    try:
        arr = np.asarray(angles, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be an (n, 3) array of angles in degrees, got {angles!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ShapeError(f"{name} must have shape (n, 3) (three Euler angles per gyro), got shape {arr.shape}")
    n = arr.shape[0]
    if not 3 <= n <= MAX_GYROS:
        raise ShapeError(f"{name} must describe 3 to {MAX_GYROS} gyros, got {n}")
    if np.any(np.isinf(arr)):
        raise InvalidParameterError(f"{name} must be finite angles or NaN (free), got an infinite angle")
    return tuple(_three(arr[i], f"{name}[{i}]") for i in range(n))


@dataclass(frozen=True, eq=False)
class Block:
    """A block of n >= 3 rate gyros (module docstring).

    Attributes
    ----------
    angles_deg : tuple of n (theta_1, theta_2, theta_3)
        Euler angles of each gyro, degrees (:data:`EULER_CONVENTION`); NaN where the angle is
        free (to be designed).
    params : tuple of n GyroParams
        Each gyro's parameters (default: the paper's gyro, :data:`gyroblock.params.PAPER_GYRO`).
    convention : {"physical", "paper-printed"}
        The sign convention the block was built in (:mod:`gyroblock.conventions`): for the
        paper's placement, "paper-printed" has gyro 1 turned 180 deg about its output axis.
    """

    angles_deg: tuple[tuple[float, float, float], ...]
    params: tuple[GyroParams, ...] = field(default=())
    convention: str = "physical"

    def __post_init__(self) -> None:
        rows = _angle_rows(self.angles_deg, "angles_deg")
        object.__setattr__(self, "angles_deg", rows)
        object.__setattr__(self, "params", _gyro_params(self.params or None, len(rows)))
        choice(self.convention, "convention", CONVENTIONS)

    # ------------------------------------------------------------------ constructors

    @classmethod
    def paper(cls, theta21_deg: float, theta3_deg: Any = None, *, convention: str = "physical",
              params: Any = None) -> Block:
        """The paper's placement (Fig. 1): gyro 1 the reference, gyro 2 at (theta21_deg, 0, 90 deg).

        Parameters
        ----------
        theta21_deg : float
            theta^2_1, degrees.
        theta3_deg : array_like (3,), optional
            Gyro 3's angles, degrees; None: gyro 3 is free (a design chooses it).
        convention : {"physical", "paper-printed"}
            "physical": N^1 = I; "paper-printed": gyro 1 at (180, 0, 0) deg, the placement whose
            block the paper's printed numbers describe.
        params : GyroParams or sequence of 3, optional
        """
        choice(convention, "convention", CONVENTIONS)
        g1 = PAPER_GYRO1_DEG if convention == "physical" else PAPER_PRINTED_GYRO1_DEG
        t21 = angle_deg(theta21_deg, "theta21_deg")
        g3 = (math.nan,) * 3 if theta3_deg is None else _three(theta3_deg, "theta3_deg")
        return cls((tuple(g1), (t21, 0.0, 90.0), g3), params or (), convention)

    @classmethod
    def from_euler(cls, angles_deg: Any, *, params: Any = None, convention: str = "physical") -> Block:
        """Any placement of n gyros: ``angles_deg`` an (n, 3) array of Euler angles, degrees (NaN: free)."""
        return cls(_angle_rows(angles_deg, "angles_deg"), params or (), convention)

    @classmethod
    def from_dcm(cls, N: Any, *, params: Any = None, convention: str = "physical") -> Block:
        """Any placement of n gyros from their direction-cosine matrices: ``N`` an (n, 3, 3) array.

        Raises
        ------
        ShapeError, InvalidParameterError
            Not (n, 3, 3) with 3 <= n <= :data:`MAX_GYROS`, or a matrix that is not a proper
            rotation (orthonormal, det +1, within 1e-9).
        """
        try:
            arr = np.asarray(N, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(f"N must be an (n, 3, 3) array of direction-cosine matrices, got {N!r}") from exc
        if arr.ndim != 3 or arr.shape[1:] != (3, 3):
            raise ShapeError(f"N must have shape (n, 3, 3) (one direction-cosine matrix per gyro), got {arr.shape}")
        for i, Ni in enumerate(arr):
            if not np.all(np.isfinite(Ni)) or not is_proper_rotation(Ni):
                raise InvalidParameterError(f"N[{i}] must be a proper rotation (N N^T = I, det N = +1 within 1e-9)")
        return cls(tuple(tuple(float(v) for v in euler_from_dcm(Ni)) for Ni in arr), params or (), convention)

    @classmethod
    def free(cls, n: int, *, params: Any = None) -> Block:
        """n gyros: gyro 1 the reference (N^1 = I), every angle of the others free."""
        k = integer(n, "n", minimum=3, maximum=MAX_GYROS)
        return cls((tuple(PAPER_GYRO1_DEG),) + ((math.nan,) * 3,) * (k - 1), params or ())

    # ------------------------------------------------------------------ what it is

    @property
    def n(self) -> int:
        """Number of gyros."""
        return len(self.angles_deg)

    @property
    def euler_deg(self) -> np.ndarray:
        """(n, 3) array of the angles, degrees (NaN: free)."""
        return np.array(self.angles_deg, dtype=float)

    @property
    def free_mask(self) -> np.ndarray:
        """(n, 3) bool array: True where an angle is free."""
        return np.isnan(self.euler_deg)

    @property
    def is_free(self) -> bool:
        """Some angle is free (the block needs a design before it can be simulated)."""
        return bool(self.free_mask.any())

    @property
    def dcms(self) -> np.ndarray:
        """(n, 3, 3) array, ``dcms[i] = N^{i+1}`` (NaN entries where angles are free)."""
        r = np.radians(self.euler_deg)
        return dcm_rad(r[:, 0], r[:, 1], r[:, 2])

    @property
    def output_axes(self) -> np.ndarray:
        """(n, 3) matrix M: row i the output axis n^i_1 of gyro i in U."""
        return self.dcms[:, 0, :]

    @property
    def input_axes(self) -> np.ndarray:
        """(n, 3) matrix H = N_in: row i the input axis n^i_2 of gyro i in U."""
        return self.dcms[:, 1, :]

    @property
    def spin_axes(self) -> np.ndarray:
        """(n, 3) matrix: row i the spin axis n^i_3 of gyro i in U."""
        return self.dcms[:, 2, :]

    @property
    def is_paper_placement(self) -> bool:
        """Three gyros: gyro 1 at N^1 = I or at (180, 0, 0) deg, gyro 2 at (theta^2_1, 0, 90 deg)."""
        if self.n != 3:
            return False
        g1, g2 = self.angles_deg[0], self.angles_deg[1]
        return g1 in (tuple(PAPER_GYRO1_DEG), tuple(PAPER_PRINTED_GYRO1_DEG)) and g2[1:] == (0.0, 90.0) \
            and not math.isnan(g2[0])

    @property
    def theta21_deg(self) -> float:
        """theta^2_1 of the paper's placement (NaN when free or when gyro 2 is not placed so)."""
        return float(self.angles_deg[1][0]) if self.n >= 2 else float("nan")

    @property
    def orientation(self) -> BlockOrientation:
        """The three gyros' angles as a :class:`~gyroblock.orientation.BlockOrientation`.

        Raises
        ------
        UnsupportedBlockError
            Not three gyros, or free angles.
        """
        require_gyros(self, 3, "a BlockOrientation", allow_free=False)
        return BlockOrientation(*self.angles_deg)

    def with_angles(self, gyro: int, angles_deg: Any) -> Block:
        """The same block with gyro ``gyro`` (1-based) at ``angles_deg`` (3,), degrees (NaN: free)."""
        i = integer(gyro, "gyro", minimum=1, maximum=self.n) - 1
        rows = list(self.angles_deg)
        rows[i] = _three(angles_deg, f"angles of gyro {i + 1}")
        return Block(tuple(rows), self.params, self.convention)

    def __eq__(self, other: object) -> bool:
        """Equal angles (free ones alike), parameters and convention."""
        if not isinstance(other, Block):
            return NotImplemented
        return (self.n == other.n and self.params == other.params and self.convention == other.convention
                and bool(np.array_equal(self.euler_deg, other.euler_deg, equal_nan=True)))

    def __hash__(self) -> int:
        return hash(self.to_json())

    # ------------------------------------------------------------------ JSON

    def to_dict(self) -> dict[str, Any]:
        """Plain values (free angles as None): the JSON form."""
        return {
            "schema": BLOCK_SCHEMA, "euler_convention": EULER_CONVENTION, "convention": self.convention,
            "angles_deg": [[None if math.isnan(v) else v for v in row] for row in self.angles_deg],
            "params": [asdict(p) for p in self.params],
        }

    def to_json(self) -> str:
        """The block as a JSON text (round-trips exactly through :meth:`from_json`)."""
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_dict(cls, data: Any) -> Block:
        """The block of :meth:`to_dict`'s form.

        Raises
        ------
        InvalidParameterError
            Not that form (missing keys, another schema version, bad values).
        """
        if not isinstance(data, dict) or data.get("schema") != BLOCK_SCHEMA:
            raise InvalidParameterError(f"a block's JSON must be an object with schema {BLOCK_SCHEMA}, "
                                        f"got {str(data)[:80]!r}")
        try:
            angles = [[math.nan if v is None else v for v in row] for row in data["angles_deg"]]
            params = tuple(GyroParams(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in p.items()})
                           for p in data["params"])
            return cls(_angle_rows(angles, "angles_deg"), params, data["convention"])
        except (KeyError, TypeError) as exc:
            raise InvalidParameterError(f"a block's JSON lacks or mistypes a field: {exc}") from exc

    @classmethod
    def from_json(cls, text: str) -> Block:
        """The block of a :meth:`to_json` text."""
        try:
            data = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(f"a block's JSON text is not JSON: {exc}") from exc
        return cls.from_dict(data)

    # ------------------------------------------------------------------ printing

    def _rows(self) -> list[str]:
        def ang(v: float) -> str:
            return "free".rjust(9) if math.isnan(v) else f"{v:9.4f}"

        return [f"gyro {i + 1}: " + " ".join(ang(v) for v in row) + " deg" for i, row in enumerate(self.angles_deg)]

    def __repr__(self) -> str:
        same = all(p == self.params[0] for p in self.params)
        gp = "the paper's gyro" if same and self.params[0] == PAPER_GYRO else ("identical gyros" if same else
                                                                                "gyros of their own")
        return (f"Block({self.n} gyros, {self.convention} convention, {gp}; theta_1, theta_2, theta_3:\n  "
                + "\n  ".join(self._rows()) + ")")


def _three(value: Any, name: str) -> tuple[float, float, float]:
    """One gyro's three angles, degrees (NaN: free), reduced as every angle of a block."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be three angles in degrees (NaN: free), got {value!r}")
    return tuple(float("nan") if math.isnan(v) else angle_deg(v, name) for v in arr)  # type: ignore[return-value]


def as_block(value: Any, name: str = "block") -> Block:
    """``value``, checked to be a :class:`Block` (a BlockOrientation is taken as the 3-gyro block it is).

    Raises
    ------
    InvalidParameterError
        Anything else.
    """
    if isinstance(value, Block):
        return value
    if isinstance(value, BlockOrientation):
        return Block((value.theta1_deg, value.theta2_deg, value.theta3_deg))
    raise InvalidParameterError(f"{name} must be a gb.Block (e.g. gb.Block.paper(theta21_deg)), got {type(value).__name__}")


def require_gyros(block: Block, n: int | Sequence[int], what: str, allow_free: bool = True,
                  identical: bool = False) -> Block:
    """``block``, refused with :class:`UnsupportedBlockError` unless it has ``n`` gyros (and, with
    ``allow_free`` False, no free angle; with ``identical``, the same GyroParams for every gyro).

    Parameters
    ----------
    block : Block
    n : int or sequence of int
        The numbers of gyros ``what`` supports.
    what : str
        The function, for the message ("gb.monte_carlo").
    allow_free : bool
    identical : bool
        ``what`` is written in the time tau = (H/A) t common to all gyros: criterion (8) and the
        reduced system (7) hold for identical gyros only.
    """
    ns = (n,) if isinstance(n, int) else tuple(n)
    if block.n not in ns:
        supported = " or ".join(str(k) for k in ns)
        raise UnsupportedBlockError(f"{what} supports blocks of {supported} gyros, got a block of {block.n}")
    if not allow_free and block.is_free:
        raise UnsupportedBlockError(f"{what} needs every angle of the block given, got free angles: "
                                    + "; ".join(r for r in block._rows() if "free" in r))
    if identical and any(p != block.params[0] for p in block.params):
        raise UnsupportedBlockError(
            f"{what} works in tau = (H/A) t, common to identical gyros: it needs the same GyroParams for every gyro, "
            f"got {len(set(block.params))} different ones; expected Block(..., params=one GyroParams). "
            "gb.simulate and gb.monte_carlo take a block of different gyros")
    return block


def refuse_angles_beside(block_name: str, **given: Any) -> None:
    """Refuse angles given beside a :class:`Block` (it carries its own): ``given`` maps an argument's
    name to its value, None (or all-zero ``gyro1_deg``, its default) meaning not given."""
    extra = [k for k, v in given.items()
             if v is not None and (k != "gyro1_deg" or np.any(np.asarray(v, dtype=object) != 0))]
    if extra:
        raise InvalidParameterError(f"a gb.Block carries its own angles; got it with {', '.join(extra)}: expected "
                                    f"the Block alone, or {block_name} without one")
