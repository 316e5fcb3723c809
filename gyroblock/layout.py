"""Named layouts of flat vectors: the parameter and variable vectors that CasADi Functions take.

A CasADi NLP or integrator takes one flat vector ``p`` (or ``x``); the model is written with
named pieces of it. A :class:`Layout` names the pieces once — their order and sizes — and every
side uses it: the model takes its symbols from :meth:`Layout.symbols`, the caller builds the
numbers with :meth:`Layout.pack` (every name given, each of its size, nothing else), and reads a
piece back with :meth:`Layout.slice` or :meth:`Layout.unpack`. No positional concatenation, no
index arithmetic at the call sites (the structure of do-mpc's and CasADi's ``struct_symSX``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from .errors import InvalidParameterError, ShapeError

__all__ = ["Layout"]


class Layout:
    """An ordered set of named pieces of a flat vector, each of a fixed size.

    Parameters
    ----------
    **sizes : int
        name -> number of entries, in the order of the vector.

    Examples
    --------
    >>> lay = Layout(theta=2, mu=1)
    >>> lay.pack(theta=[1.0, 2.0], mu=3.0).tolist(), lay.size, lay.slice("mu")
    ([1.0, 2.0, 3.0], 3, slice(2, 3, None))
    """

    def __init__(self, **sizes: int) -> None:
        if not sizes:
            raise InvalidParameterError("a Layout needs at least one named piece")
        self._slices: dict[str, slice] = {}
        k = 0
        for name, n in sizes.items():
            if not isinstance(n, int) or n < 1:
                raise InvalidParameterError(f"the size of {name!r} must be a positive int, got {n!r}")
            self._slices[name] = slice(k, k + n)
            k += n
        self.size = k

    @property
    def names(self) -> tuple[str, ...]:
        """The pieces' names, in order."""
        return tuple(self._slices)

    def slice(self, name: str) -> slice:
        """The entries of ``name`` in the vector."""
        try:
            return self._slices[name]
        except KeyError:
            raise InvalidParameterError(f"{name!r} is not a piece of this layout {self.names}") from None

    def index(self, name: str, k: int = 0) -> int:
        """The position of entry ``k`` of ``name`` in the vector."""
        s = self.slice(name)
        if not 0 <= k < s.stop - s.start:
            raise InvalidParameterError(f"{name!r} has {s.stop - s.start} entries, got entry {k}")
        return s.start + k

    def symbols(self, prefix: str = "") -> tuple[ca.SX, dict[str, ca.SX]]:
        """(the vector as one SX column, name -> its piece): the model's view of the vector."""
        parts = {name: ca.SX.sym(prefix + name, s.stop - s.start) for name, s in self._slices.items()}
        return ca.vertcat(*parts.values()), parts

    def pack(self, **values: Any) -> np.ndarray:
        """The flat vector of ``values`` (every name, each of its size; scalars for size-1 pieces).

        Raises
        ------
        InvalidParameterError, ShapeError
            A name missing or unknown, or a piece of the wrong size.
        """
        missing = [n for n in self._slices if n not in values]
        unknown = [n for n in values if n not in self._slices]
        if missing or unknown:
            raise InvalidParameterError(f"pack needs exactly {self.names}: missing {missing}, unknown {unknown}")
        out = np.empty(self.size)
        for name, s in self._slices.items():
            v = np.asarray(values[name], dtype=float).ravel()
            if v.size != s.stop - s.start:
                raise ShapeError(f"{name!r} must have {s.stop - s.start} entries, got {v.size}")
            out[s] = v
        return out

    def unpack(self, vector: Any) -> Mapping[str, np.ndarray]:
        """name -> its entries of ``vector`` (numpy)."""
        v = np.asarray(vector, dtype=float).ravel()
        if v.size != self.size:
            raise ShapeError(f"the vector must have {self.size} entries for this layout, got {v.size}")
        return {name: v[s] for name, s in self._slices.items()}

    def __repr__(self) -> str:
        return "Layout(" + ", ".join(f"{n}={s.stop - s.start}" for n, s in self._slices.items()) + ")"
