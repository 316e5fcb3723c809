"""Notebook support: the registry of the project's notebooks, the papermill runner, small helpers.

The notebooks under ``notebooks/`` (next to the package directory, the package being installed
editable) are the project's reports. :data:`NOTEBOOKS` lists them with two sets of papermill
parameters each: ``full`` for ``gyroblock run`` / ``make run`` and ``small`` for the tests.

Adding a notebook is one entry in :data:`NOTEBOOKS`::

    "02_direct_design": NotebookSpec(
        file="02_direct_design.ipynb",
        description="direct NLP design over theta^2_1",
        full={"n_starts": 8},
        small={"n_starts": 2},
    ),

Entries whose file does not exist yet are skipped by :func:`available_notebooks` (and by the CLI,
with a message naming the missing file).

Contract between the runner and a notebook
------------------------------------------
* The notebook has a cell tagged ``parameters``; every key of ``full`` and ``small`` must be
  defined there (checked before execution, papermill itself would only warn).
* The runner always sets the parameter ``out_dir`` to the absolute path of the results folder
  (unless the caller passes one) and runs the kernel with that folder as working directory, so
  relative paths in the notebook resolve inside it. Notebooks write figures into
  ``out_dir/figures`` and tables into ``out_dir/tables``; the executed notebook itself goes to
  ``out_dir/notebooks/<name>.ipynb``.
* ``interactive`` is never set by the runner: widgets are for people opening the notebook.
* Files a notebook writes are prefixed with its number (``figures/01_band_scan.png``,
  ``tables/01_branches.csv``) so that notebooks sharing ``out_dir`` never overwrite each other.
  The unprefixed files: ``summary.json`` at the top of ``out_dir`` belongs to notebook 01; the
  export tables ``tables/orientation_table.*`` and ``tables/named_designs.*``
  (:data:`gyroblock.reports.schema.TABLE_STEMS`) to notebook 04 (``gyroblock run`` writes them itself
  when notebook 04 is not run); notebook 03 also writes ``fig2_*``/``fig3_*`` figures and table.
* A ``notebooks/*.ipynb`` file that is not registered is not run (``gyroblock run`` says so).

Executed notebooks are written like tables: papermill would write its output file in place as
the notebook runs (an interrupted run left a previously complete notebook half-overwritten, a
full disk a truncated file), so it writes into memory instead (:data:`STAGING_SCHEME`) and the
executed notebook is committed with :func:`gyroblock.reports.commit.atomic_write_text` only
once papermill is done. An interrupted run, a dead kernel or a failed write leaves the previous
notebook as it was; a notebook whose cell raised is a complete record of that failure and is
committed. The kernel a run started never outlives it: nbclient shuts it down at the end of
the run; after SIGINT or SIGTERM (received through :mod:`gyroblock.interrupts`' handlers, as in
``gyroblock run`` and its pool workers) it is killed at once with its process group, so that its
own children go too; and one still running when papermill returns or raises is killed likewise.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType, SimpleNamespace
from typing import Any

import numpy as np

from . import notebook_engine
from .errors import GyroblockError, InvalidParameterError, one_line
from .interrupts import signals_received
from .reports.commit import atomic_write_text
from .validation import choice

__all__ = [
    "NOTEBOOKS",
    "SIZES",
    "STAGING_SCHEME",
    "StagedNotebooks",
    "NotebookError",
    "NotebookSpec",
    "available_notebooks",
    "import_papermill",
    "missing_notebooks",
    "notebook_parameters",
    "notebook_path",
    "notebooks_dir",
    "run_notebook",
    "unregistered_notebooks",
]

#: the two parameter sets of a registry entry
SIZES = ("full", "small")
#: how :func:`run_notebook` executes the cells: a Jupyter kernel, or a fork of the caller
ENGINES = ("kernel", "in-process")


class NotebookError(GyroblockError, RuntimeError):
    """A notebook is missing, badly parametrized, or failed while executing."""


def _frozen(mapping: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class NotebookSpec:
    """One registered notebook.

    Attributes
    ----------
    file : str
        File name inside ``notebooks/``.
    description : str
        One line, shown by ``gyroblock run``.
    full : mapping
        papermill parameters of the main job (``gyroblock run``, ``make run``).
    small : mapping
        papermill parameters of the tests (``gyroblock run --small``, tests/test_notebooks.py):
        the same code paths, a few seconds of work.
    cost_s : float
        Measured wall time of the ``full`` run on the reference 2-core machine, s: the order in
        which ``gyroblock run`` starts the notebooks on parallel kernels (longest first), nothing else.
    """

    file: str
    description: str = ""
    full: Mapping[str, Any] = field(default_factory=dict)
    small: Mapping[str, Any] = field(default_factory=dict)
    cost_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.file.endswith(".ipynb") or Path(self.file).name != self.file:
            raise InvalidParameterError(f"file must be a bare '*.ipynb' file name, got {self.file!r}")
        object.__setattr__(self, "full", _frozen(self.full))
        object.__setattr__(self, "small", _frozen(self.small))

    def parameters(self, size: str = "full") -> dict[str, Any]:
        """A fresh copy of the ``full`` or ``small`` parameters."""
        choice(size, "size", SIZES)
        return dict(self.full if size == "full" else self.small)


#: name -> NotebookSpec; the executed copy is written to ``<out>/notebooks/<name>.ipynb``.
NOTEBOOKS: dict[str, NotebookSpec] = {
    "01_model_and_paper_route": NotebookSpec(
        file="01_model_and_paper_route.ipynb",
        cost_s=7.5,
        description="linearized model, reduced system (7), Riccati (9), closed form (10)-(12), realizable bands",
        full={"theta21_deg": 140.0, "convention": "paper-printed", "weights": [1.0, 1.0, 1.0], "band_step_deg": 0.5},
        small={"theta21_deg": 140.0, "convention": "paper-printed", "weights": [1.0, 1.0, 1.0], "band_step_deg": 30.0,
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
    "02_direct_design": NotebookSpec(
        file="02_direct_design.ipynb",
        cost_s=8.6,
        description="direct NLP design over theta^2_1: J against the LQR bound, joint and free designs, conditioning",
        full={"theta21_start": 0.0, "theta21_stop": 360.0, "theta21_step": 1.0, "free": "theta3",
              "weights": [1.0, 1.0, 1.0], "min_singular_value": 0.3},
        small={"theta21_step": 30.0, "tradeoff_bounds": [0.1], "tradeoff_unconstrained": False,
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
    "03_simulation": NotebookSpec(
        file="03_simulation.ipynb",
        cost_s=14.2,
        description="Section 3: step responses of the gyros and the onboard algorithm, Fig. 2 sweep, Fig. 3, static errors",
        full={},  # the notebook's own defaults are the main job
        small={"theta21_step_deg": 20.0, "theta21_range_deg": [-40.0, 40.0], "n_points": 1001, "t_end": 0.08,
               "rtol": 1e-9, "atol": 1e-11, "t_end_checks": [0.08, 10.0], "tolerance_checks": [1e-8],
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
    "04_tables": NotebookSpec(
        file="04_tables.ipynb",
        cost_s=29.1,
        description="export tables (orientation over theta^2_1, named designs) in CSV, JSON, LaTeX, Markdown",
        full={"theta21_start": 0.0, "theta21_stop": 360.0, "theta21_step": 1.0, "designs": "all"},
        small={"theta21_step": 60.0, "designs": ["printed_N3_140", "paper_printed_140", "physical_220"],
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
    "05_reproduction_audit": NotebookSpec(
        file="05_reproduction_audit.ipynb",
        cost_s=7.1,
        description="reproduction audit: every printed number beside the project's, both conventions, status and why",
        full={"band_step_deg": 1.0, "n_points": 4001},
        small={"band_step_deg": 10.0, "n_points": 1001, "figure_formats": ["png"], "figure_dpi": 60,
               "show_figures": False},
    ),
    "06_robustness": NotebookSpec(
        file="06_robustness.ipynb",
        cost_s=12.0,
        description="robustness: Monte Carlo over misalignment and parameter spread, sampled sensors",
        full={"runs": 100, "rate_hz": 2000.0, "seed": 0},  # the notebook's defaults: the reference budget, as 07's
        small={"runs": 6, "rate_hz": 2000.0, "convergence_rates_hz": [100000.0], "noise_rates_hz": [],
               "noise_samples": 2000, "pareto_bounds": [0.3], "pareto_penalties": [2.0], "robust_arcmin": []},
    ),
    "07_estimation": NotebookSpec(
        file="07_estimation.ipynb",
        cost_s=410.0,  # s of the full run with the recommendation table on 2 processes (make run, this machine)
        description="onboard estimators under the reference error budget: trade-off, noise-aware and Kalman "
                    "orientations, recommendation",
        # the notebook's defaults are the reference budget, full sweeps and the recommendation table over the
        # whole circle (10 deg steps, 50 runs an angle); the small set: two angles (one without a design), 1 run
        full={"runs": 60, "seed": 0},
        small={"runs": 2, "filter_cutoffs_hz": [100.0], "kalman_q": [1e-6], "noise_weights": [1e-3],
               "n_orientations": 2, "n_starts": 1, "candidates": ["J-optimal", "kalman-optimal"],
               "recommendation_theta21_deg": [40.0, 180.0], "recommendation_runs": 1, "recommendation_workers": 1,
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
    "08_redundancy": NotebookSpec(
        file="08_redundancy.ipynb",
        cost_s=8.0,
        description="redundant blocks of 3..6 gyros: floors against sqrt(3/n), J, one failure, geometries, FDI",
        full={"runs": 200, "seed": 0},
        small={"ns": [3, 4], "n_starts": 2, "J_caps": [30.0], "fdi_n": 5, "min_axis_angle_deg": 55.0, "runs": 10, "fa_seconds": 1.0,
               "figure_formats": ["png"], "figure_dpi": 60, "show_figures": False},
    ),
}


def notebooks_dir() -> Path:
    """The repository's ``notebooks/`` folder (next to the package directory).

    Raises
    ------
    NotebookError
        If there is no such folder (e.g. the package was installed as a wheel, not editable).
    """
    path = Path(__file__).resolve().parent.parent / "notebooks"
    if not path.is_dir():
        raise NotebookError(
            f"notebooks folder not found: expected {path} next to the gyroblock package "
            "(install the repository editable: pip install -e .)"
        )
    return path


def _spec(name: str) -> NotebookSpec:
    if name not in NOTEBOOKS:
        raise InvalidParameterError(f"name must be one of the registered notebooks {tuple(NOTEBOOKS)}, got {name!r}")
    return NOTEBOOKS[name]


def notebook_path(name: str) -> Path:
    """Path of a registered notebook's source file (which may not exist yet)."""
    return notebooks_dir() / _spec(name).file


def available_notebooks() -> dict[str, NotebookSpec]:
    """The registered notebooks whose file exists, in registry order."""
    root = notebooks_dir()
    return {n: s for n, s in NOTEBOOKS.items() if (root / s.file).is_file()}


def missing_notebooks() -> dict[str, Path]:
    """The registered notebooks whose file does not exist yet: name -> expected path."""
    root = notebooks_dir()
    return {n: root / s.file for n, s in NOTEBOOKS.items() if not (root / s.file).is_file()}


def unregistered_notebooks() -> list[Path]:
    """``notebooks/*.ipynb`` files that no registry entry names (they are not run)."""
    known = {s.file for s in NOTEBOOKS.values()}
    return sorted(p for p in notebooks_dir().glob("*.ipynb") if p.name not in known)


def _jsonable(value: Any) -> Any:
    """papermill writes parameters as Python literals: tuples and arrays become lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return value


def notebook_parameters(name: str) -> dict[str, Any]:
    """The parameters defined in a notebook's ``parameters`` cell: name -> default (as source text).

    Raises
    ------
    NotebookError
        If the file is missing or has no cell tagged ``parameters``.
    """
    papermill = import_papermill()
    import nbformat  # lazy: the notebook stack is only needed to run notebooks

    path = notebook_path(name)
    if not path.is_file():
        raise NotebookError(f"notebook {name!r}: file {path} does not exist yet")
    nb = nbformat.read(path, as_version=4)
    if not any("parameters" in c.get("metadata", {}).get("tags", []) for c in nb.cells):
        raise NotebookError(f"notebook {name!r}: no cell tagged 'parameters' in {path}")
    return {k: v["default"] for k, v in papermill.inspect_notebook(str(path)).items()}


def import_papermill() -> Any:
    """The ``papermill`` module, imported without jsonschema's RFC 3987 IRI checker.

    jsonschema (imported by nbformat, which papermill imports) registers every optional format
    checker it can import; one of them, ``rfc3987_syntax`` (installed with the Jupyter server's
    event schemas), compiles an Earley parser at import: 2.2 s on the reference machine, in every
    process that runs a notebook (each worker of ``gyroblock run``). nbformat's notebook schemas
    use no string formats and nbformat validates without a format checker, so that module is
    kept out while papermill is imported. A later ``import rfc3987_syntax`` works as usual; this
    process's jsonschema then checks no "iri" formats.
    """
    if "papermill" in sys.modules:
        return sys.modules["papermill"]
    block = "rfc3987_syntax" not in sys.modules and "jsonschema" not in sys.modules
    if block:
        sys.modules["rfc3987_syntax"] = None  # type: ignore[assignment]  # "import" raises ImportError
    try:
        import papermill  # lazy: the notebook stack is only needed to run notebooks
    finally:
        if block and sys.modules.get("rfc3987_syntax", 0) is None:
            del sys.modules["rfc3987_syntax"]
    return papermill


#: papermill output paths under this prefix are kept in memory (:class:`StagedNotebooks`)
STAGING_SCHEME = "gyroblock-staged://"

#: seconds to wait for a killed kernel to be reaped
KERNEL_KILL_WAIT_S = 10.0


class StagedNotebooks:
    """A papermill I/O handler that keeps the notebooks written to it in memory.

    Registered for :data:`STAGING_SCHEME` (papermill's documented extension point for
    storage back-ends); :func:`run_notebook` gives papermill such a path, takes the text when
    papermill is done (:meth:`take`) and commits it atomically.
    """

    texts: dict[str, str] = {}

    @classmethod
    def write(cls, buf: str, path: str) -> None:
        cls.texts[path] = buf

    @classmethod
    def read(cls, path: str) -> str:
        return cls.texts[path]

    @classmethod
    def listdir(cls, path: str) -> list[str]:
        return [p for p in cls.texts if p.startswith(path)]

    @classmethod
    def pretty_path(cls, path: str) -> str:
        return path

    @classmethod
    def take(cls, path: str) -> str | None:
        """The text written to ``path`` (None if none was), forgotten here."""
        return cls.texts.pop(path, None)


#: the papermill I/O registries :class:`StagedNotebooks` is registered with
_STAGING_REGISTERED: list[Any] = []


def _register_staging() -> None:
    from papermill.iorw import papermill_io  # lazy: the notebook stack, as above

    if not any(r is papermill_io for r in _STAGING_REGISTERED):
        papermill_io.register(STAGING_SCHEME, StagedNotebooks)
        _STAGING_REGISTERED.append(papermill_io)


def _kernel_manager_class(started: list[Any], signals_at_start: int) -> type:
    """nbclient's kernel manager, recording each instance in ``started``; it kills its kernel at
    once (``now=True``: SIGKILL to the kernel's process group) instead of asking it to shut down
    when this process has received SIGINT or SIGTERM since the run started."""
    from jupyter_client.manager import AsyncKernelManager  # lazy: the notebook stack, as above

    class RunKernelManager(AsyncKernelManager):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            started.append(self)

        async def shutdown_kernel(self, now: bool = False, restart: bool = False) -> None:
            abandoned = signals_received() > signals_at_start  # the exception is on its way up
            await super().shutdown_kernel(now=now or abandoned, restart=restart)

    return RunKernelManager


def _kill_kernels(managers: list[Any]) -> None:
    """Kill the kernels of ``managers`` that are still running, with their process groups.

    nbclient shuts its kernel down on the way out of a run; this is for a run it could not
    clean up after (an exception raised while its event loop was stopped).
    """
    for km in managers:
        provisioner = getattr(km, "provisioner", None)
        proc = getattr(provisioner, "process", None)
        if not isinstance(proc, subprocess.Popen) or proc.poll() is not None:
            continue
        pgid = getattr(provisioner, "pgid", None)
        try:
            if pgid and hasattr(os, "killpg"):
                os.killpg(pgid, signal.SIGKILL)  # the kernel and what it started (its session leader)
            else:  # pragma: no cover - no process groups
                proc.kill()
            proc.wait(timeout=KERNEL_KILL_WAIT_S)
        except (OSError, subprocess.TimeoutExpired):
            pass


def _commit_notebook(text: str, target: Path) -> None:
    """Write the executed notebook ``text`` to ``target`` atomically, its papermill metadata naming ``target``."""
    import nbformat  # lazy: as above

    nb = nbformat.reads(text, as_version=4)
    if "papermill" in nb.metadata:
        nb.metadata.papermill["output_path"] = str(target)
    atomic_write_text(target, nbformat.writes(nb))


def run_notebook(
    name: str,
    out_dir: str | Path,
    parameters: Mapping[str, Any] | None = None,
    kernel_name: str = "python3",
    progress: bool = True,
    size: str = "full",
    cell_timeout_s: float | None = None,
    engine: str = "kernel",
) -> Path:
    """Execute a registered notebook with papermill.

    Parameters
    ----------
    name : str
        Key of :data:`NOTEBOOKS`.
    out_dir : str or Path
        Results folder. The executed notebook is written to ``out_dir/notebooks/<name>.ipynb``;
        the kernel runs with ``out_dir`` as working directory and gets ``out_dir`` (absolute) as
        its ``out_dir`` parameter unless ``parameters`` sets it.
    parameters : mapping, optional
        papermill parameters; default: the entry's ``size`` set. Tuples and arrays are passed as
        lists. Every name must be defined in the notebook's ``parameters`` cell.
    kernel_name : str
        Jupyter kernel to run ("python3": the interpreter running this function).
    progress : bool
        Show papermill's per-cell progress bar (on stderr).
    size : {"full", "small"}
        Which registered parameter set to use when ``parameters`` is None.
    cell_timeout_s : float, optional
        Longest time a cell may run (s): beyond it the kernel is interrupted and the run fails
        with a NotebookError naming the cell (default: no limit).
    engine : {"kernel", "in-process"}
        "kernel": each notebook on its own Jupyter kernel ``kernel_name`` (what ``gyroblock run``
        does). "in-process": its cells in a fresh fork of this process, with IPython's shell and
        the modules this process has imported (:mod:`gyroblock.notebook_engine`, which says what
        differs from a kernel); POSIX only, ``kernel_name`` unused. The test-suite uses it.

    Returns
    -------
    Path
        The executed notebook.

    Raises
    ------
    NotebookError
        Missing file, unknown parameter, unknown kernel, or an error in a cell (the message
        names the notebook, the failing cell and the exception; the executed notebook, with the
        error in it, is written to the returned path for inspection), or the executed notebook
        could not be written (a full disk: the previous notebook is left as it was).
    OSError
        ``out_dir`` cannot be created.

    Notes
    -----
    The executed notebook is kept in memory while papermill runs and written atomically at the
    end (module docstring): an interrupt, SIGTERM, a dead kernel or a failed write leaves the
    previous ``<name>.ipynb`` byte for byte and no temporary file. The kernel never outlives
    the call (module docstring).
    """
    papermill = import_papermill()
    src, params = _checked_parameters(name, parameters, size)
    out = Path(out_dir).resolve()
    (out / "notebooks").mkdir(parents=True, exist_ok=True)
    params.setdefault("out_dir", str(out))
    params = _jsonable(params)
    target = out / "notebooks" / f"{name}.ipynb"
    choice(engine, "engine", ENGINES)
    run = dict(cwd=out, kernel_name=kernel_name, progress=progress, cell_timeout_s=cell_timeout_s)
    if engine == "kernel":
        failed = _execute_and_commit(papermill, name, src, target, params, **run)
    else:
        try:
            failed = notebook_engine.run_forked(_execute_in_process, name, src, target, params, run)
        except notebook_engine.ForkedRunError as exc:
            raise NotebookError(f"notebook {name!r} could not be executed in process: {exc}; {target} is unchanged") from exc
    if failed is not None:
        raise _cell_failure(name, failed, target) from (failed if isinstance(failed, BaseException) else None)
    return target


def _execute_in_process(name: str, src: Path, target: Path, params: dict[str, Any], run: dict[str, Any]) -> Any:
    """:func:`_execute_and_commit` on :mod:`gyroblock.notebook_engine`'s engine (in the forked child); a cell's
    error as a plain namespace (papermill's exception does not survive pickling)."""
    failed = _execute_and_commit(import_papermill(), name, src, target, params, engine_name=notebook_engine.register(),
                                 **run)
    if failed is None:
        return None
    return SimpleNamespace(**{k: getattr(failed, k) for k in ("cell_index", "exec_count", "source", "ename", "evalue")})


def _checked_parameters(name: str, parameters: Mapping[str, Any] | None, size: str) -> tuple[Path, dict[str, Any]]:
    """The notebook file of ``name`` and the parameters of its run (``size``'s set unless given), both checked.

    Raises :class:`NotebookError` for a missing file or a parameter its ``parameters`` cell does not define.
    """
    spec = _spec(name)
    choice(size, "size", SIZES)
    src = notebook_path(name)
    if not src.is_file():
        raise NotebookError(f"notebook {name!r}: file {src} does not exist yet")
    params = spec.parameters(size) if parameters is None else dict(parameters)
    known = notebook_parameters(name)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise NotebookError(
            f"notebook {name!r}: parameters {unknown} are not defined in its 'parameters' cell; "
            f"expected a subset of {sorted(known)}"
        )
    return src, params


def _execute_and_commit(papermill: Any, name: str, src: Path, target: Path, params: dict[str, Any], *, cwd: Path,
                        kernel_name: str, progress: bool, cell_timeout_s: float | None,
                        engine_name: str | None = None) -> Any:
    """Execute ``src`` into memory with papermill (the kernel in ``cwd``), commit the executed notebook to ``target``.

    Returns papermill's execution error when a cell raised (the notebook recording it is committed),
    else None. Any other failure is a :class:`NotebookError`; the staged text is dropped and the
    kernels the run started are killed whatever happens (module docstring).
    """
    from papermill.exceptions import PapermillExecutionError  # lazy: the notebook stack, as above
    from traitlets.config import Config  # lazy: as above

    _register_staging()
    staged = f"{STAGING_SCHEME}{uuid.uuid4().hex}/{target.name}"
    started: list[Any] = []
    failed = None
    try:
        try:
            papermill.execute_notebook(
                str(src),
                staged,
                parameters=params,
                engine_name=engine_name,
                kernel_name=kernel_name,
                progress_bar=progress,
                cwd=str(cwd),
                execution_timeout=cell_timeout_s,
                request_save_on_cell_execute=False,  # written once, when done
                kernel_manager_class=_kernel_manager_class(started, signals_received()),
                # CurveZMQ keys for the kernel's sockets (when its kernelspec supports them): encrypted
                # traffic, and no "Kernel is running over TCP without encryption" warning per notebook
                config=Config({"KernelManager": {"transport_encryption": "auto"}}),
            )
        except PapermillExecutionError as exc:
            failed = exc  # a complete notebook recording the failure: committed for inspection
        text = StagedNotebooks.take(staged)
        if text is None:
            raise NotebookError(f"notebook {name!r}: papermill wrote no executed notebook; {target} is unchanged")
        try:
            _commit_notebook(text, target)
        except OSError as exc:
            raise NotebookError(
                f"notebook {name!r}: the executed notebook could not be written to {target} ({one_line(exc)}); "
                "the previous file, if any, is unchanged"
            ) from exc
    except Exception as exc:  # kernel not found, kernel died, bad notebook JSON...
        if isinstance(exc, GyroblockError):
            raise
        raise NotebookError(f"notebook {name!r} could not be executed: {type(exc).__name__}: {exc}") from exc
    finally:
        StagedNotebooks.take(staged)
        _kill_kernels(started)
    return failed


def _cell_failure(name: str, failed: Any, target: Path) -> NotebookError:
    """The error of a run whose cell raised: the notebook, the cell, the exception, where the record is."""
    first = (failed.source or "").strip().splitlines()
    line = first[0] if first else ""
    return NotebookError(
        f"notebook {name!r} failed in cell {failed.cell_index} (execution count {failed.exec_count}, "
        f"starting {line!r}): {failed.ename}: {failed.evalue}; executed notebook in {target}"
    )
