"""A papermill engine that executes a notebook's cells in a fresh fork of the calling process.

:func:`gyroblock.notebooks.run_notebook` executes the notebooks on Jupyter kernels by default
(``engine="kernel"``, what ``gyroblock run`` and ``make run`` do). A kernel is a new Python
process: before the first cell it starts ipykernel and the notebook imports gyroblock, CasADi,
matplotlib and pandas again, about 1.6 s of CPU per notebook on the development machine (0.44 s
for an empty notebook, 1.6 s for one that only imports), which the test-suite paid for each of
its ten notebook runs. ``engine="in-process"`` runs them instead in a child forked from the caller
(:func:`run_forked`), where those modules are already imported, with IPython's own shell
(:func:`shell_class`, the same execution machinery as ipykernel's shell, without the ZeroMQ
transport) under papermill, which still injects the parameters, records each cell's metadata and
turns a cell's error into :class:`papermill.exceptions.PapermillExecutionError`.

What a cell sees is what it sees in a kernel: a new namespace, ``out_dir`` as working directory,
matplotlib's inline backend with the rc file's defaults, Python's default warning filters (a
warning shows once per location, as in a fresh interpreter, whatever the caller had already
shown), and its outputs recorded as a kernel's are: ``stream`` (stdout, stderr), ``display_data``
(``display()``, the inline figures), ``execute_result`` (a cell's last expression) and ``error``
(name, value, IPython's traceback). What differs: the modules the caller imported are not
imported again (their module-level state is the caller's at the fork), output that C code writes
to the file descriptors (IPOPT's banner) goes to the caller's descriptors as a kernel's goes to its
log, and a notebook cannot ask for another kernel (``kernel_name`` is ignored).

The fork is POSIX-only; the child never returns into the caller's code: it reports what happened
through a pipe and ends with :func:`os._exit`, and an interrupt of the caller kills it.
"""

from __future__ import annotations

import importlib
import os
import pickle
import select
import signal
import sys
import traceback
import warnings
from collections.abc import Callable
from functools import cache
from typing import Any

from .errors import GyroblockError, InvalidParameterError

__all__ = ["ENGINE_NAME", "CellTimeoutError", "ForkedRunError", "engine_class", "register", "run_forked", "shell_class"]

#: the name under which :func:`engine_class` is registered with papermill
ENGINE_NAME = "gyroblock-in-process"
#: the signals that stop a run (held while the child is forked and while it is killed)
_STOPPING = {signal.SIGINT, signal.SIGTERM}


class CellTimeoutError(GyroblockError, TimeoutError):
    """A cell ran longer than the run's ``cell_timeout_s`` (raised inside the cell, so it is the cell's error)."""


class ForkedRunError(GyroblockError, RuntimeError):
    """The forked child ended without reporting an outcome, or raised what cannot be pickled back."""


@cache
def shell_class() -> type:
    """IPython's shell recording each cell's outputs, built on first use (IPython is imported only by a run
    that needs it)."""
    from IPython.core.displayhook import DisplayHook  # lazy: IPython only for in-process runs
    from IPython.core.displaypub import DisplayPublisher  # lazy: as above
    from IPython.core.interactiveshell import InteractiveShell  # lazy: as above

    class _Publisher(DisplayPublisher):
        def publish(self, data, metadata=None, source=None, *, transient=None, update=False, **kwargs):
            _flush_streams(self.shell)
            self.shell.outputs.append({"output_type": "display_data", "data": dict(data),
                                       "metadata": dict(metadata or {})})

        def clear_output(self, wait=False):
            self.shell.outputs.clear()

    class _Hook(DisplayHook):
        def start_displayhook(self):
            self._data: dict[str, Any] = {}

        def write_output_prompt(self):
            pass

        def write_format_data(self, format_dict, md_dict=None):
            self._data = {"data": dict(format_dict), "metadata": dict(md_dict or {})}

        def finish_displayhook(self):
            _flush_streams(self.shell)
            self.shell.outputs.append({"output_type": "execute_result", "execution_count": self.prompt_count,
                                       **self._data})

    class _CellShell(InteractiveShell):
        """IPython's shell recording each cell's outputs as nbformat outputs in ``self.outputs``."""

        display_pub_class = _Publisher
        displayhook_class = _Hook

        def init_io(self):  # no terminal: the streams are set per cell by _Stream
            pass

        def enable_gui(self, gui=None):  # the inline backend needs no GUI event loop
            pass

        def _showtraceback(self, etype, evalue, stb):
            _flush_streams(self)
            self.outputs.append({"output_type": "error", "ename": etype.__name__, "evalue": str(evalue),
                                 "traceback": list(stb)})

    return _CellShell


class _Stream:
    """sys.stdout or sys.stderr of a cell: text buffered per stream and appended to the cell's outputs by
    :func:`_flush_streams`, as ipykernel's streams are: before each display, result or error, and at the end."""

    def __init__(self, buffers: dict[str, list[str]], name: str) -> None:
        self.buffers, self.name, self.encoding = buffers, name, "utf-8"

    def write(self, text: str) -> int:
        self.buffers[self.name].append(text)
        return len(text)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def _flush_streams(shell: Any) -> None:
    """The buffered stdout, then stderr, into the outputs (merged into the last output of the same stream)."""
    for name in ("stdout", "stderr"):
        text = "".join(shell.buffers[name])
        shell.buffers[name].clear()
        if not text:
            continue
        last = shell.outputs[-1] if shell.outputs else None
        if last is not None and last["output_type"] == "stream" and last["name"] == name:
            last["text"] += text
        else:
            shell.outputs.append({"output_type": "stream", "name": name, "text": text})


def _fresh_interpreter_state(cwd: str) -> None:
    """What a kernel starts from: the working directory, default warning filters, matplotlib's inline backend
    and the rc file's defaults (the fork inherited the caller's)."""
    os.chdir(cwd)
    # Python's default filters, then the interpreter's -W options and a fresh warnings module (reload:
    # shown on sys.stderr even if the caller records them, e.g. under warnings.catch_warnings(record=True));
    # changing the filters also forgets which warnings were shown (the registries' version moves)
    warnings.resetwarnings()
    warnings.filterwarnings("default", category=DeprecationWarning, module="__main__")
    for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
        warnings.simplefilter("ignore", category, append=True)
    importlib.reload(warnings)
    import matplotlib  # lazy: the plotting stack only in the run's child

    matplotlib.rc_file_defaults()
    matplotlib.use("module://matplotlib_inline.backend_inline")


def _alarm(seconds: float | None) -> None:
    """SIGALRM after ``seconds`` (None or 0: none)."""
    signal.setitimer(signal.ITIMER_REAL, float(seconds or 0.0))


def _on_alarm(signum: int, frame: Any) -> None:
    raise CellTimeoutError("the cell ran longer than the run's cell_timeout_s")


def _new_shell(cwd: str) -> Any:
    from traitlets.config import Config  # lazy: the notebook stack, as above

    _fresh_interpreter_state(cwd)
    config = Config()
    config.HistoryManager.enabled = False  # a run keeps no IPython history database
    shell = shell_class().instance(config=config)
    shell.outputs, shell.buffers = [], {"stdout": [], "stderr": []}
    shell.enable_matplotlib("inline")  # figures shown at the end of each cell, as in a kernel
    return shell


def _run_cell(shell: Any, cell: Any, timeout_s: float | None) -> bool:
    """Execute one code cell; its outputs and execution count into ``cell``. True when it raised."""
    import nbformat  # lazy: as above

    shell.outputs = outputs = []
    shell.buffers = {"stdout": [], "stderr": []}
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Stream(shell.buffers, "stdout"), _Stream(shell.buffers, "stderr")
    try:
        _alarm(timeout_s)
        result = shell.run_cell(cell.source, store_history=True)
    finally:
        _alarm(None)
        sys.stdout, sys.stderr = saved
        _flush_streams(shell)
    cell.execution_count = result.execution_count
    cell.outputs = [nbformat.from_dict(o) for o in outputs]
    return not result.success


class _EngineBase:
    """Methods of :func:`engine_class`'s engine (the class itself derives from papermill's ``Engine`` on first use)."""

    @classmethod
    def execute_managed_notebook(cls, nb_man: Any, kernel_name: str, cwd: str | None = None,
                                 execution_timeout: float | None = None, **kwargs: Any) -> Any:
        """Every cell in order until one raises (papermill's ``Engine`` interface; ``kernel_name`` unused)."""
        shell = _new_shell(cwd or os.getcwd())
        previous = signal.signal(signal.SIGALRM, _on_alarm)
        try:
            for index, cell in enumerate(nb_man.nb.cells):
                nb_man.cell_start(cell, index)
                try:
                    if cell.cell_type == "code" and _run_cell(shell, cell, execution_timeout):
                        nb_man.cell_exception(cell, cell_index=index)
                        break
                finally:
                    nb_man.cell_complete(cell, cell_index=index)
        finally:
            signal.signal(signal.SIGALRM, previous)
        return nb_man.nb


@cache
def engine_class() -> type:
    """The papermill engine (:class:`_EngineBase` on papermill's ``Engine``), built on first use."""
    from papermill.engines import Engine  # lazy: papermill only for notebook runs

    return type("InProcessEngine", (_EngineBase, Engine), {"__doc__": __doc__.splitlines()[0]})


def register() -> str:
    """Register :func:`engine_class` with papermill and return its name, :data:`ENGINE_NAME`."""
    from papermill.engines import papermill_engines  # lazy: as above

    papermill_engines.register(ENGINE_NAME, engine_class())
    return ENGINE_NAME


def run_forked(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in a child forked from this process; its return value (or its exception) here.

    The child never returns into the caller: it sends the pickled outcome through a pipe and ends
    with ``os._exit``. An exception of ``fn`` is raised here (its pickled copy); a child that dies
    without an answer is a :class:`ForkedRunError` naming its wait status; an interrupt here
    (SIGINT, or SIGTERM through :mod:`gyroblock.interrupts`) kills the child before it propagates.

    Raises
    ------
    InvalidParameterError
        On a platform without ``os.fork``.
    """
    if not hasattr(os, "fork"):
        raise InvalidParameterError("engine='in-process' forks the calling process; expected a POSIX system, "
                                    f"this is {sys.platform!r} (use engine='kernel')")
    r, w = os.pipe()
    # SIGINT and SIGTERM wait (blocked) from before the fork until this process is inside the block that
    # kills the child: one that came in between would leave the child running
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPPING)
    try:
        pid = os.fork()
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        raise
    if pid == 0:  # the child: never leaves this block
        status = 1
        try:
            os.close(r)
            signal.signal(signal.SIGINT, signal.default_int_handler)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
            try:
                outcome = (True, fn(*args))
            except BaseException as exc:  # noqa: BLE001 - every outcome goes back to the parent
                outcome = (False, _picklable(exc))
            with os.fdopen(w, "wb") as pipe:
                pickle.dump(outcome, pipe)
            status = 0
        finally:
            os._exit(status)
    try:
        os.close(w)
        signal.pthread_sigmask(signal.SIG_SETMASK, held)  # a signal held since the fork is raised here
        data = _read_all(r)
        _, code = os.waitpid(pid, 0)
    except BaseException:
        _kill(pid)
        raise
    finally:
        os.close(r)
    if not data:
        raise ForkedRunError(f"the forked run of {getattr(fn, '__name__', fn)!r} ended without an answer "
                             f"(wait status {code}: it was killed or called os._exit)")
    ok, value = pickle.loads(data)
    if ok:
        return value
    raise value


def _read_all(fd: int) -> bytes:
    """Everything the child writes to ``fd`` until it closes it. Polled in 0.2 s steps, not one blocking read:
    a SIGINT delivered to another thread of this process (any thread may receive a process's signal) does
    not interrupt a read of the main thread, whose Python handler would then wait for the child's end."""
    chunks = []
    while True:
        if select.select([fd], [], [], 0.2)[0]:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)


def _picklable(exc: BaseException) -> BaseException:
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - an exception pickle cannot carry: its text instead
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return ForkedRunError(f"the forked run raised {text} (not picklable: its text only)")


def _kill(pid: int) -> None:
    """Kill and reap the child, with a second SIGINT or SIGTERM held until it is done."""
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPPING)
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
