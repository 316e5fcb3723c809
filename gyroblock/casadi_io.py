"""The numpy boundary of CasADi Functions: numeric calls whose outputs are numpy arrays.

Calling a Function returns ``DM`` objects, and ``DM.full()`` builds its array through a Python
list of every element: for a 15 x 4001 trajectory that is about 4.5 ms, against 0.01 ms for
CasADi to write the same numbers into a buffer it is given. :func:`evaluate` uses CasADi's
``Function.buffer()`` for that: the inputs are read from, and the outputs written straight
into, numpy arrays (CasADi's column-major layout is the C layout of the transposed array, so no
copy is made). Failures raise what a call raises (``RuntimeError``; :func:`is_out_of_memory` tells
CasADi's ``std::bad_alloc`` from the others), and a Function wrapped in
:class:`~gyroblock.interrupts.InterruptSafe` (a solver plugin) runs under
:func:`gyroblock.interrupts.deferred_interrupt`, as its call does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .interrupts import InterruptSafe, deferred_interrupt

__all__ = ["evaluate", "is_out_of_memory"]


def is_out_of_memory(exc: BaseException) -> bool:
    """Whether ``exc`` is an allocation failure: a ``MemoryError``, or CasADi's ``std::bad_alloc``.

    CasADi reports a C++ ``std::bad_alloc`` (from building a Function, e.g. a map over two
    million points, or from evaluating one) as a ``RuntimeError`` whose message contains
    "bad_alloc"; callers that take a ``RuntimeError`` for a failed integration use this to tell
    the two apart.
    """
    return isinstance(exc, MemoryError) or (isinstance(exc, RuntimeError) and "bad_alloc" in str(exc))


def evaluate(f: Any, args: Sequence[Any] | Mapping[str, Any], *, n_out: int | None = None) -> tuple[np.ndarray, ...]:
    """The dense outputs of ``f(*args)`` as numpy arrays of the outputs' shapes.

    Parameters
    ----------
    f : casadi.Function or InterruptSafe
        A Function with dense outputs; an :class:`~gyroblock.interrupts.InterruptSafe`
        wrapper is unwrapped and its evaluation holds SIGINT back, as its call does.
    args : sequence or mapping of array_like
        The inputs in order, or by name (``{"x0": ..., "p": ...}``); each a scalar or one
        column (broadcast to every column, as a call does), an array of the input's shape, or a
        1-D array of all its elements in column-major order.
        Inputs not given (or None) are 0.
    n_out : int, optional
        Only the first ``n_out`` outputs (default all).

    Returns
    -------
    tuple of ndarray
        Output k with the shape ``(size1_out(k), size2_out(k))`` (a view of a C-ordered buffer).

    Raises
    ------
    RuntimeError
        What calling ``f`` raises (e.g. CVODES's "too much work").
    """
    deferred = isinstance(f, InterruptSafe)
    if deferred:
        f = f.function
    if isinstance(args, Mapping):
        unknown = set(args) - set(f.name_in())
        if unknown:
            raise ValueError(f"{f.name()} has no input(s) {sorted(unknown)}; its inputs are {f.name_in()}")
        args = [args.get(name) for name in f.name_in()]
    buf, trigger = f.buffer()
    keep = []  # the input arrays must outlive the call: the buffer holds views of them
    for i in range(f.n_in()):
        rows, cols = f.size1_in(i), f.size2_in(i)
        if i < len(args) and args[i] is not None:
            a = np.asarray(args[i], dtype=float)
            if a.size == 1 and rows * cols != 1:
                a = np.full(rows * cols, float(a.reshape(-1)[0]))
            elif cols > 1 and a.size == rows and (a.ndim == 1 or a.shape == (rows, 1)):
                a = np.tile(a.reshape(-1), cols)  # one column for every column, as a call broadcasts it
            elif a.ndim == 2 and a.shape == (rows, cols):
                a = np.ascontiguousarray(a.T).reshape(-1)
            else:
                a = np.ascontiguousarray(a).reshape(-1)
            if a.size != f.nnz_in(i):
                raise ValueError(f"input {f.name_in(i)!r} of {f.name()} needs {f.nnz_in(i)} values, got {a.size}")
        else:
            a = np.zeros(f.nnz_in(i))
        keep.append(a)
        buf.set_arg(i, memoryview(a))
    outs = []
    for k in range(f.n_out() if n_out is None else n_out):
        sp = f.sparsity_out(k)
        if not sp.is_dense():
            raise ValueError(f"output {f.name_out(k)!r} of {f.name()} is sparse: evaluate needs dense outputs")
        o = np.empty((sp.size2(), sp.size1()))
        buf.set_res(k, memoryview(o))
        outs.append(o)
    if deferred:
        with deferred_interrupt():
            trigger()
    else:
        trigger()
    return tuple(o.T for o in outs)
