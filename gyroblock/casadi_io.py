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

:func:`evaluate_in_chunks` runs a step over many samples (a ``mapaccum`` chain or a ``map``)
in chunks of at most :data:`CHUNK_STEPS` steps. CasADi builds a ``mapaccum`` of N steps as an
expression graph of N calls, about 10 kB a step (measured with CasADi 3.8: 1.0 GB for a chain of
1e5 steps of a 3-state step, 1.0 kB a point for a ``map``), and a cached chain of 1e6 steps
keeps 10 GB alive after the call; chained chunks of a fixed length cost a bounded 10 MB,
whatever the number of samples, and give the same numbers (the same step, called in the same
order on the same inputs).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .interrupts import InterruptSafe, deferred_interrupt

__all__ = ["CHUNK_STEPS", "chunk_length", "evaluate", "evaluate_in_chunks", "is_out_of_memory"]

#: Most steps of one chained (``mapaccum``) or mapped Function in :func:`evaluate_in_chunks`
CHUNK_STEPS = 1024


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


def chunk_length(n_steps: int) -> int:
    """The length of the chained Function that runs the last ``n_steps`` (<= :data:`CHUNK_STEPS`) steps.

    The next power of two >= ``n_steps`` (at least 16), so that every run is made of at most
    eight distinct lengths (16 .. 1024), each built once and cached by the caller.
    """
    size = 16
    while size < n_steps:
        size *= 2
    return min(size, CHUNK_STEPS)


def evaluate_in_chunks(chain: Callable[[int], Any], n_steps: int, args: Sequence[Any], per_step: Sequence[int],
                       n_accum: int = 0, rows: Mapping[int, Sequence[int]] | None = None) -> tuple[np.ndarray, ...]:
    """The outputs of ``n_steps`` steps of a chained (or mapped) Function, evaluated chunk by chunk.

    Parameters
    ----------
    chain : callable
        ``chain(size)``: the Function of ``size`` steps (a ``mapaccum`` whose first ``n_accum``
        inputs and outputs are the accumulated state, or a ``map``), called with the sizes
        :data:`CHUNK_STEPS` and :func:`chunk_length` (cache it: it is called once per chunk).
    n_steps : int
        Steps to run (>= 1).
    args : sequence of array_like
        The inputs of one chain: the accumulated states first (one column each, the state before
        the first step), then the others.
    per_step : sequence of int
        Indices of the inputs with one column per step, given as ``(rows, n_steps)`` arrays; the
        other inputs are the same for every step.
    n_accum : int
        Accumulated inputs (0 for a ``map``): each chunk starts from the last column of the
        previous chunk's accumulated outputs.
    rows : mapping, optional
        ``{output: row indices}``: only these rows of that output are kept (chunk by chunk, so
        the rows not asked for never exist for the whole run).

    Returns
    -------
    tuple of ndarray
        Each output of the chain over the ``n_steps`` steps, ``(rows, n_steps)``: what one chain of
        ``n_steps`` steps gives. The last chunk is padded with copies of its last column up to
        :func:`chunk_length`; the padding's outputs are dropped (a step depends only on the steps
        before it).
    """
    columns = {i: np.asarray(args[i], float) for i in per_step}
    state = [np.asarray(args[i], float).reshape(-1) for i in range(n_accum)]
    parts: list[tuple[np.ndarray, ...]] = []
    k = 0
    while k < n_steps:
        m = min(CHUNK_STEPS, n_steps - k)
        size = CHUNK_STEPS if m == CHUNK_STEPS else chunk_length(m)
        a = list(args)
        a[:n_accum] = state
        for i, col in columns.items():
            block = col[:, k : k + m]
            if size > m:
                block = np.hstack([block, np.repeat(block[:, -1:], size - m, axis=1)])
            a[i] = block
        out = tuple(o[:, :m] for o in evaluate(chain(size), a))
        state = [out[j][:, -1].copy() for j in range(n_accum)]
        parts.append(out if not rows else tuple(o[list(rows[j]), :] if j in rows else o for j, o in enumerate(out)))
        k += m
    if len(parts) == 1:
        return tuple(np.ascontiguousarray(o) for o in parts[0])
    return tuple(np.hstack([p[j] for p in parts]) for j in range(len(parts[0])))
