"""Writing and reading the export tables: CSV, JSON (with metadata), LaTeX and Markdown.

Writers
-------
* CSV: :meth:`pandas.DataFrame.to_csv` (every column, floats in round-trip precision, NaN as
  empty cells, complex lists as ``re+imj;...`` text).
* JSON: ``{"metadata": {...}, "rows": [...]}`` with :mod:`json` (pandas' ``to_json`` cannot
  write the metadata block, strict JSON without NaN, nor complex numbers as [re, im] pairs).
* LaTeX: :meth:`pandas.io.formats.style.Styler.to_latex` (booktabs rules; ``longtable`` above
  40 rows; ``p{}`` columns for text). Around it, hand-written: the font-size group of a
  longtable and the numbered notes under a table (Styler writes neither).
* Markdown: hand-written pipe tables (:meth:`pandas.DataFrame.to_markdown` needs the optional
  ``tabulate`` package, which gyroblock does not depend on).

LaTeX and Markdown carry an excerpt that fits a page (:class:`~gyroblock.reports.schema.Excerpt`);
CSV and JSON carry every column and row. JSON is strict: NaN is ``null`` and +-inf are the
strings ``"inf"`` and ``"-inf"`` (:data:`JSON_INFINITIES`), so that every value round-trips.

Commits
-------
A command's files are written as one *commit* into their folder (:func:`atomic_write_texts`;
:func:`atomic_write` is a commit of one file), so that after an error, Ctrl-C, or another
process writing into the same folder at the same time the folder holds one command's complete
set of files, never a mix; after a kill or a crash between two renames it holds a journal, from
which the next write into the folder (or :func:`check_writable`) restores such a set:

1. *Lock.* The folder is locked for the whole commit (:func:`folder_lock`: ``fcntl.flock`` of
   :data:`LOCK_NAME` in it; across processes and threads; the lock file is removed when
   released). Two commits into one folder run one after the other; the later one wins whole.
2. *Recover.* A journal left by an interrupted commit is completed or undone first
   (:func:`recover_commit`).
3. *Stage.* The journal :data:`JOURNAL_NAME` is written with state ``"staging"`` and the names of
   the temporaries, then each temporary ``.<name>.<random>.tmp`` beside its target, flushed to disk.
4. *Commit point.* The journal is replaced by one with state ``"commit"`` (an interrupt recorded
   before this point stops the commit here, nothing changed).
5. *Rename* each temporary over its target (:func:`os.replace`), then remove the journal.

A journal is written to a temporary and renamed, so it is always whole; the ``"commit"`` one is
flushed to disk with its folder before the first rename. Recovery reads it: ``"staging"`` is rolled back (the temporaries
removed, the targets as they were), ``"commit"`` is rolled forward (the renames not done yet are
done). A rename that fails past the commit point is retried at once from the journal; if it fails
again a :class:`CommitError` says so and the journal stays, for the next write into the folder.
Every commit into a folder recovers it first, and so does :func:`check_writable`, which the
commands call before they compute. Temporaries of older, unjournaled writes are removed once
older than :data:`STALE_TEMPORARY_S`. Where ``fcntl`` does not exist (Windows) commits are
journaled but not locked.

Readers
-------
:func:`read_json_table` and :func:`read_csv_table` give the same numbers back (complex
eigenvalues included; NaN where NaN was, +-inf where +-inf was) and check the file against the
table's own metadata: the JSON against its metadata block (columns, their types, row count); the
CSV against its header, the field count of every record, the schema's column types, and, when a
JSON table of the same stem lies beside it listing the same columns, its row count. What
gyroblock does not write is refused rather than guessed: JSON with duplicate keys, ``NaN`` /
``Infinity`` tokens or numbers beyond the float range (Python's :mod:`json` accepts them all), an
``n_rows`` that is not a count, CSV numbers such as ``1_000``, `` 1.5``, ``nan`` or ``Infinity``
(Python's :func:`float` accepts them), integers beyond int64. A leading UTF-8 byte-order mark (as
spreadsheets write "CSV UTF-8") is dropped. A damaged or edited file raises
:class:`TableFormatError` naming the file, the offending row and column (or field) and what was
expected.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import math
import os
import platform
import re
import secrets
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import pandas as pd
import scipy

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: commits are not locked (journaled all the same)
    fcntl = None

from ..errors import GyroblockError, InvalidParameterError
from ..interrupts import checkpoint, deferred_interrupt
from ..version import __version__
from .schema import COLUMNS, COMPLEX_COLUMNS, LATEX_LABELS, MARKDOWN_LABELS, Excerpt, column_type

__all__ = [
    "FORMATS", "JOURNAL_NAME", "JOURNAL_VERSION", "JSON_INFINITIES", "JSON_SCHEMA_VERSION", "KINDS", "LATEX_PACKAGES",
    "LOCK_NAME", "LONGTABLE_ROWS", "NOTES_IN_FLOAT_CHARS", "STALE_TEMPORARY_S",
    "CommitError", "TableFormatError", "UnusableFolderError", "atomic_write", "atomic_write_text", "atomic_write_texts",
    "check_folder_path", "check_formats", "check_writable", "excerpt_frames", "folder_lock",
    "format_cell", "format_complex_list", "iso_date", "parse_complex_list", "read_csv_table", "read_json_table",
    "read_table", "recover_commit", "remove_stale_temporaries", "render_table", "table_files", "table_metadata",
    "to_csv_text", "to_json_text", "to_latex_text", "to_markdown_text", "versions", "write_table",
]

#: the file formats written by :func:`write_table`
FORMATS = ("csv", "json", "tex", "md")

#: version of the JSON layout written by :func:`to_json_text` (2: ``n_rows`` in the metadata;
#: 3: +-inf as the strings "inf" and "-inf", where version 2 wrote null)
JSON_SCHEMA_VERSION = 3

#: how JSON tables write the floats JSON has no number for (NaN is null)
JSON_INFINITIES = {"inf": math.inf, "-inf": -math.inf}

#: the column types of the JSON metadata
KINDS = ("bool", "int", "float", "str", "complex_list")

#: LaTeX packages the .tex files need
LATEX_PACKAGES = ("booktabs", "longtable", "amsmath")

#: a LaTeX excerpt longer than this many rows is a longtable (breaks across pages)
LONGTABLE_ROWS = 40

#: a temporary of the same target older than this (s), in no journal, is left over by a killed
#: unjournaled write (an older gyroblock): removed
STALE_TEMPORARY_S = 60.0

#: the lock file of a folder during a commit into it (``fcntl.flock``; removed after each commit)
LOCK_NAME = ".gyroblock-commit.lock"

#: the journal of the commit in progress in a folder (removed when the commit is complete)
JOURNAL_NAME = ".gyroblock-commit.journal"

#: version of the journal's layout
JOURNAL_VERSION = 1


class TableFormatError(InvalidParameterError):
    """A table file is damaged or is not what its metadata says (truncated, edited, wrong types).

    Attributes
    ----------
    path : str
        The file.
    row : int or None
        0-based data row (not counting the header), when one row is at fault.
    column : str or None
        The column at fault.
    """

    def __init__(self, path: Any, message: str, row: int | None = None, column: str | None = None) -> None:
        self.path = str(path)
        self.row = row
        self.column = column
        where = "".join([f", row {row}" if row is not None else "", f", column {column!r}" if column else ""])
        super().__init__(f"{self.path}{where}: {message}")


# --------------------------------------------------------------------------------------------
# cell formatting


def format_cell(col: str, v: Any, integer: bool = False) -> str:
    """Human formatting of one cell for LaTeX / Markdown (NaN -> '').

    Angles with 3 decimals (as integers when ``integer``: a grid of whole degrees), N^3 entries
    with 4 (the paper's precision), J with 5 significant digits, settling times in ms,
    percentages with 3 significant digits, singular values and eigenvalues with 4.
    """
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating, int, np.integer)):
        x = float(v)
        if not math.isfinite(x):
            return ""
        if integer or col in ("branch", "n_equal_optima"):
            return f"{round(x)}"
        if col.endswith("_deg"):
            return f"{x:.3f}"
        if col.startswith("n3_"):
            return f"{x:.4f}"
        if col == "closed_form_gap":
            return "0" if abs(x) < 1e-9 else f"{x:.2e}"
        if col in ("settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s"):
            return f"{x * 1e3:.2f}"
        if col.endswith("_pct"):
            return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.1e}"
        if col in ("J", "J_lqr"):
            return f"{x:.5g}" if abs(x) < 1e5 else f"{x:.4e}"
        if col == "settling_ratio":
            return f"{x:.2f}"
        if col in ("sigma_min_output", "sigma_min_input", "max_real_eig"):
            return f"{x:.4f}" if abs(x) >= 1e-3 else f"{x:.3e}"
        return f"{x:.6g}"
    if isinstance(v, (tuple, list)):
        return format_complex_list(v)
    return str(v)


# --------------------------------------------------------------------------------------------
# complex lists


def format_complex_list(values: Any) -> str:
    """``(z1, z2, ...)`` as ``'re+imj;re+imj;...'`` with shortest round-trip floats; None -> ''."""
    if values is None or (isinstance(values, float) and math.isnan(values)):
        return ""
    parts = []
    for z in values:
        z = complex(z)
        parts.append(f"{z.real!r}{z.imag:+}j")
    return ";".join(parts)


#: one number of a complex list: what ``repr`` / ``format(x, "+")`` write for a float
_COMPLEX_NUMBER = r"(?:\d+(?:\.\d+)?(?:[eE][+-]?\d+)?|inf|nan)"
_COMPLEX = re.compile(rf"(-?{_COMPLEX_NUMBER})([+-]{_COMPLEX_NUMBER})j")


def parse_complex_list(text: Any) -> tuple[complex, ...] | None:
    """Inverse of :func:`format_complex_list`: '' or NaN -> None.

    Each entry must be ``<re><+-im>j`` with both parts as :func:`format_complex_list` writes
    them (decimal, ``inf``, ``nan``; not ``1_0``, spaces, or parts beyond the float range).
    """
    if text is None or (isinstance(text, float) and math.isnan(text)) or str(text) == "":
        return None
    out = []
    for part in str(text).split(";"):
        m = _COMPLEX.fullmatch(part)
        z = complex(float(m[1]), float(m[2])) if m else None
        finite = m is not None and all(math.isfinite(float(g)) or g.lstrip("+-") in ("inf", "nan") for g in m.groups())
        if z is None or not finite:
            raise InvalidParameterError(f"eigenvalues must be 're+imj;...' text (decimal parts, inf or nan, within "
                                        f"the float range), got {_shown(part)} in {_shown(text)}")
        out.append(z)
    return tuple(out)


# --------------------------------------------------------------------------------------------
# atomic writes: commits of a folder's files


class CommitError(GyroblockError, OSError):
    """A commit into a folder could not be completed, or an interrupted one cannot be recovered.

    Raised when a rename fails after the commit point (the folder's journal keeps the commit:
    the next write into the folder, or :func:`recover_commit`, completes it) and when the
    journal of a folder is damaged or names files that a gyroblock commit never writes.

    Attributes
    ----------
    folder : str
        The folder.
    """

    def __init__(self, folder: Any, message: str) -> None:
        self.folder = str(folder)
        super().__init__(f"{self.folder}: {message}")


class UnusableFolderError(GyroblockError, NotADirectoryError):
    """An output folder path cannot be a folder: a file, a symbolic link loop, a dangling link."""


def remove_stale_temporaries(target: str | Path, older_than_s: float = STALE_TEMPORARY_S) -> list[Path]:
    """Remove the temporaries ``.<name>.*.tmp`` of ``target`` left by an unjournaled write.

    Only those not modified for ``older_than_s`` seconds (a temporary of a commit is removed by
    the recovery of its journal; this catches those of writers that keep none, e.g. an older
    gyroblock). Returns the removed paths.
    """
    t = Path(target)
    now = time.time()
    removed = []
    for p in t.parent.glob(f".{t.name}.*.tmp"):
        try:
            if now - p.stat().st_mtime > older_than_s:
                p.unlink()
                removed.append(p)
        except FileNotFoundError:  # removed meanwhile by another writer
            pass
    return removed


_HELD = threading.local()  # .folders: the folders whose lock this thread holds


@contextlib.contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold the commit lock of ``folder``: exclusive across processes and threads.

    ``fcntl.flock`` of ``folder/``:data:`LOCK_NAME`, created if absent and removed when released
    (a waiter that wakes on a removed or replaced lock file opens the new one and waits again), so
    the folder holds no lock file between commits. Where ``fcntl`` does not exist (Windows) the
    block runs unlocked. Raises :class:`CommitError` when this thread already holds the lock (a
    ``write`` of :func:`atomic_write` that commits into its own folder would wait for itself).

    Yields
    ------
    Path
        ``folder``.
    """
    d = Path(folder)
    key = os.path.realpath(d)
    held: set[str] = _HELD.__dict__.setdefault("folders", set())
    if key in held:
        raise CommitError(d, "a commit into this folder is already in progress in this thread (a commit from "
                             "inside a commit's write callable?)")
    if fcntl is None:  # pragma: no cover - Windows
        held.add(key)
        try:
            yield d
        finally:
            held.discard(key)
        return
    lock = d / LOCK_NAME
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    while True:
        fd = os.open(lock, flags, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # a plain Ctrl-C (not deferred) stops the wait
            mine = os.fstat(fd)
            try:
                now = os.lstat(lock)
            except FileNotFoundError:
                now = None
        except BaseException:
            os.close(fd)
            raise
        if now is not None and (now.st_dev, now.st_ino) == (mine.st_dev, mine.st_ino):
            break
        os.close(fd)  # released and removed by the holder while we waited: take the new one
    held.add(key)
    try:
        yield d
    finally:
        held.discard(key)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)  # before the unlock: a waiter then sees it was removed and retries
        os.close(fd)


def _fsync_folder(folder: Path) -> None:
    """Make the folder's renames durable (best effort: some file systems cannot fsync a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_journal(folder: Path, state: str, plan: Sequence[tuple[str, str]]) -> None:
    """The folder's journal, replaced atomically: ``state`` and the (temporary, target) names.

    The ``"commit"`` journal is flushed to disk with its folder before any rename (a power loss
    must not lose it once a target may be replaced); the ``"staging"`` one is not: lost, it
    leaves temporaries only, which :func:`remove_stale_temporaries` removes later.
    """
    new = folder / (JOURNAL_NAME + "-new")
    text = json.dumps({"gyroblock_commit": JOURNAL_VERSION, "state": state, "files": [list(p) for p in plan]})
    durable = state == "commit"
    with open(new, "w", encoding="utf-8") as fh:
        fh.write(text)
        if durable:
            fh.flush()
            os.fsync(fh.fileno())
    os.replace(new, folder / JOURNAL_NAME)
    if durable:
        _fsync_folder(folder)


def _read_journal(folder: Path) -> tuple[str, list[tuple[str, str]]] | None:
    """(state, plan) of the folder's journal, or None without one; a damaged or hostile one is refused."""
    path = folder / JOURNAL_NAME
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise CommitError(folder, f"the journal {JOURNAL_NAME} of an interrupted commit cannot be read ({exc})") from exc

    def refuse(what: str) -> CommitError:
        return CommitError(folder, f"the journal {JOURNAL_NAME} of an interrupted commit {what}; expected "
                                   f"{{'state': 'staging' or 'commit', 'files': [[temporary, target], ...]}} with "
                                   f"bare file names, temporaries '.<target>.<random>.tmp'. Remove it to go on")
    try:
        data = json.loads(text)
    except ValueError:
        raise refuse("is not JSON") from None
    if not isinstance(data, dict) or data.get("state") not in ("staging", "commit") or \
            not isinstance(data.get("files"), list):
        raise refuse("is not a gyroblock journal")
    plan = []
    for entry in data["files"]:
        ok = isinstance(entry, list) and len(entry) == 2 and all(
            isinstance(n, str) and n and n == Path(n).name and n not in (".", "..") for n in entry)
        if not ok or not (entry[0].startswith(f".{entry[1]}.") and entry[0].endswith(".tmp")):
            raise refuse(f"names {_shown(entry)}")
        plan.append((entry[0], entry[1]))
    return data["state"], plan


def _roll_back(folder: Path, plan: Sequence[tuple[str, str]]) -> None:
    _discard([folder / tmp for tmp, _ in plan])
    _discard([folder / JOURNAL_NAME, folder / (JOURNAL_NAME + "-new")])


def _roll_forward(folder: Path, plan: Sequence[tuple[str, str]]) -> None:
    """The renames of a commit past its commit point that are not done yet, then the journal removed."""
    for tmp, target in plan:
        if os.path.lexists(folder / tmp):
            os.replace(folder / tmp, folder / target)
    _fsync_folder(folder)
    _discard([folder / JOURNAL_NAME])


def _recover(folder: Path) -> str | None:
    """:func:`recover_commit` with the folder's lock held."""
    _discard([folder / (JOURNAL_NAME + "-new")])  # a journal being written when killed: never in force
    found = _read_journal(folder)
    if found is None:
        return None
    state, plan = found
    if state == "staging":
        _roll_back(folder, plan)
        return "rolled back"
    try:
        _roll_forward(folder, plan)
    except OSError as exc:
        raise CommitError(folder, f"an interrupted commit cannot be completed: {_one_line_os(exc)}; its journal "
                                  f"{JOURNAL_NAME} is kept (fix the cause and write again)") from exc
    return "rolled forward"


def recover_commit(folder: str | Path) -> str | None:
    """Complete or undo a commit into ``folder`` that was interrupted (killed, crashed), under its lock.

    The folder's journal says how far the commit came: ``"staging"`` (temporaries being written,
    no target touched) is rolled back, its temporaries removed; ``"commit"`` (every temporary
    written, renames begun) is rolled forward, its remaining renames done. Every commit into a
    folder does this first, and so does :func:`check_writable` (commands check their output
    folder before they compute).

    Returns
    -------
    str or None
        ``"rolled back"``, ``"rolled forward"``, or None when no commit was interrupted.

    Raises
    ------
    CommitError
        The journal is damaged or names files other than a commit's (nothing is renamed), or a
        rename of the roll-forward fails (the journal is kept).
    """
    d = Path(folder)
    with folder_lock(d):
        return _recover(d)


def _stage(tmp: Path, write: Callable[[io.TextIOBase], Any], encoding: str) -> None:
    """Write the temporary ``tmp`` (a new file, the usual permissions) with ``write``, flushed to disk."""
    with deferred_interrupt():  # no interrupt between opening the file and owning its descriptor
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
                     | getattr(os, "O_NOFOLLOW", 0), 0o666)  # the umask applies, as for any new file
        try:
            fh = os.fdopen(fd, "w", encoding=encoding, newline="")
        except BaseException:  # an unknown encoding
            os.close(fd)
            raise
    with fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())


def _commit(folder: Path, writes: Sequence[tuple[Path, Callable[[io.TextIOBase], Any]]], encoding: str) -> None:
    """One commit of ``writes`` (target, write) into ``folder``: the protocol of the module docstring."""
    plan = [(f".{t.name}.{secrets.token_hex(4)}.tmp", t.name) for t, _ in writes]
    with folder_lock(folder):
        _recover(folder)
        state = "staging"  # then "commit" (past the commit point), then "done"
        try:
            _write_journal(folder, "staging", plan)
            for (tmp, _), (target, write) in zip(plan, writes):
                remove_stale_temporaries(target)
                _stage(folder / tmp, write, encoding)
            for _, target in plan:  # the one rename failure that can be foreseen: refused before the commit point
                if os.path.isdir(folder / target) and not os.path.islink(folder / target):
                    raise IsADirectoryError(errno.EISDIR, "is a folder: a file cannot replace it", str(folder / target))
            with deferred_interrupt():
                checkpoint()  # an interrupt recorded before the commit point stops it: nothing changes
                _write_journal(folder, "commit", plan)  # the commit point
                state = "commit"
                _roll_forward(folder, plan)
                state = "done"
            # (an interrupt recorded during the renames is delivered here, the commit complete)
        except BaseException as exc:
            if state == "staging":  # no target was touched: undo
                _roll_back(folder, plan)
            elif state == "commit":  # past the commit point: complete it now (a second Ctrl-C, a failed rename)
                try:
                    _roll_forward(folder, plan)
                except OSError as again:
                    raise CommitError(folder, f"a commit stopped after its commit point ({_one_line_os(again)}): "
                                              "the folder holds a mix of old and new files; its journal "
                                              f"{JOURNAL_NAME} completes the commit at the next write into the "
                                              "folder") from exc
                if isinstance(exc, OSError):  # a rename that failed once: completed, the commit succeeded
                    return
            raise


def _one_line_os(exc: OSError) -> str:
    text = exc.strerror or str(exc)
    return f"{text}: {exc.filename}" if exc.filename else text


def atomic_write(path: str | Path, write: Callable[[io.TextIOBase], Any], encoding: str = "utf-8") -> Path:
    """Write a text file atomically: ``write(fh)`` into a temporary file beside it, then rename.

    A commit of one file (:func:`atomic_write_texts`): ``path`` keeps its previous content (or
    does not exist) until the rename, whatever happens to the process. ``write`` runs with the
    folder's lock held: it must not commit into the same folder (:class:`CommitError`).

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    write : callable
        Called with the open text file.
    encoding : str

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    _check_targets([target])
    _commit(target.parent, [(target, write)], encoding)
    return target


def atomic_write_texts(texts: Mapping[str | Path, str], encoding: str = "utf-8") -> list[Path]:
    """Write several text files of one folder as one commit (the protocol of the module docstring).

    Every temporary is written first, then every rename, with the folder locked for the whole
    commit and its journal kept, so that a failure, an interrupt, a kill or another process's
    commit into the same folder leaves either every target as it was or every target new.

    Parameters
    ----------
    texts : mapping
        target path -> its text; every target in one folder, which must exist.
    encoding : str

    Returns
    -------
    list of Path
        The targets.

    Raises
    ------
    InvalidParameterError
        Targets in several folders, or one file given twice.
    CommitError
        A rename failed past the commit point (the next write into the folder completes it).
    """
    targets = [Path(p) for p in texts]
    if not targets:
        return []
    _check_targets(targets)
    _commit(targets[0].parent, [(t, lambda fh, s=s: fh.write(s)) for t, s in zip(targets, texts.values())],
            encoding)
    return targets


def _check_targets(targets: Sequence[Path]) -> None:
    folders = sorted({os.path.realpath(t.parent) for t in targets})
    if len(folders) > 1:
        raise InvalidParameterError(f"texts: the files of one commit must be in one folder (it is locked and "
                                    f"journaled as a whole), got files in {folders}")
    names = [t.name for t in targets]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise InvalidParameterError(f"texts: each file once per commit, got {dup!r} twice")
    reserved = [n for n in names if n in (LOCK_NAME, JOURNAL_NAME, JOURNAL_NAME + "-new") or not n]
    if reserved:
        raise InvalidParameterError(f"texts: {reserved[0]!r} is the commit's own file, not a target")


def _discard(paths: Iterable[str | Path]) -> None:
    for p in paths:
        try:
            os.unlink(p)
        except FileNotFoundError:
            pass


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write` of a string."""
    return atomic_write(path, lambda fh: fh.write(text))


def check_folder_path(folder: str | Path, argument: str | None = None) -> Path:
    """Check, without creating anything, that ``folder`` is a folder or can be created as one.

    The first existing ancestor must be a folder, reached without a symbolic link loop, and the
    path must not pass through a dangling symbolic link (``mkdir`` would fail on it).

    Parameters
    ----------
    folder : str or Path
    argument : str, optional
        How the caller names the folder (e.g. ``"--out"``): the messages start with it.

    Returns
    -------
    Path
        ``folder`` with ``~`` expanded.

    Raises
    ------
    UnusableFolderError
        A file, a symbolic link loop or a dangling link in the way (also a NotADirectoryError).
    """
    out = Path(folder).expanduser()
    head = f"{argument}: " if argument else ""
    failed: list[tuple[Path, OSError]] = []
    anc = out
    while True:
        try:
            st = os.stat(anc)
            break
        except OSError as exc:
            failed.append((anc, exc))
            if anc == anc.parent:
                raise
            anc = anc.parent
    if not stat.S_ISDIR(st.st_mode):
        raise UnusableFolderError(f"{head}cannot use output folder {str(out)!r}: {str(anc)!r} is a file, not a folder")
    if failed:
        below, exc = failed[-1]  # the child of the first existing folder
        if exc.errno == errno.ELOOP:
            raise UnusableFolderError(f"{head}cannot use output folder {str(out)!r}: {str(below)!r} is a symbolic "
                                      "link loop, not a usable folder")
        if os.path.islink(below):
            raise UnusableFolderError(f"{head}cannot use output folder {str(out)!r}: {str(below)!r} is a symbolic "
                                      f"link to {os.readlink(below)!r}, which does not exist: not a usable folder")
    return out


def check_writable(folder: str | Path, argument: str | None = None) -> Path:
    """Create ``folder`` (and parents) if needed, check that a file can be written in it, recover it.

    Checks the path (:func:`check_folder_path`), writes and removes a probe file, and completes
    or undoes a commit into the folder that was interrupted (:func:`recover_commit`), so that
    commands fail fast and leave nothing behind, and start from a consistent folder.

    Parameters
    ----------
    folder : str or Path
    argument : str, optional
        How the caller names the folder (e.g. ``"--out"``), for the messages.

    Returns
    -------
    Path
        ``folder`` with ``~`` expanded.

    Raises
    ------
    UnusableFolderError
        Not a folder (a file, a symbolic link loop, a dangling link in the way).
    OSError
        Not writable.
    CommitError
        An interrupted commit into it that cannot be recovered.
    """
    out = check_folder_path(folder, argument)
    out.mkdir(parents=True, exist_ok=True)
    with deferred_interrupt():  # the probe is removed even if Ctrl-C comes while it exists
        fd, probe = tempfile.mkstemp(prefix=".gyroblock-write-test.", dir=out)
        os.close(fd)
        os.unlink(probe)
    recover_commit(out)
    return out


# --------------------------------------------------------------------------------------------
# serialization


def _json_scalar(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        x = float(v)
        if math.isnan(x):
            return None
        return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")  # JSON_INFINITIES
    if isinstance(v, (complex, np.complexfloating)):
        return [_json_scalar(v.real), _json_scalar(v.imag)]
    if isinstance(v, np.ndarray):
        return [_json_scalar(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_json_scalar(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _json_scalar(x) for k, x in v.items()}
    return v


def _kind(df: pd.DataFrame, col: str) -> str:
    """Type of a column for the JSON metadata: one of :data:`KINDS`."""
    if col in COMPLEX_COLUMNS:
        return "complex_list"
    s = df[col]
    if pd.api.types.is_bool_dtype(s):
        return "bool"
    if pd.api.types.is_integer_dtype(s):
        return "int"
    if pd.api.types.is_float_dtype(s):
        return "float"
    vals = [v for v in s if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if vals and all(isinstance(v, (tuple, list)) for v in vals):
        return "complex_list"
    if vals and all(isinstance(v, (bool, np.bool_)) for v in vals):
        return "bool"
    return "str"


def versions() -> dict[str, str]:
    """Versions of gyroblock, Python and the numerical dependencies."""
    return {"gyroblock": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": casadi.__version__, "pandas": pd.__version__}


def iso_date(date: Any = None) -> str:
    """``date`` (default now) as ISO 8601 UTC, seconds precision, e.g. ``2026-12-13T09:00:00Z``."""
    if date is None:
        return datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    if isinstance(date, datetime):
        d = date if date.tzinfo else date.replace(tzinfo=UTC)
        return d.astimezone(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    return str(date)


def _columns_meta(df: pd.DataFrame) -> dict[str, dict[str, str]]:
    return {c: {"description": COLUMNS.get(c, ""), "type": _kind(df, c)} for c in df.columns}


def table_metadata(
    df: pd.DataFrame,
    table: str = "",
    parameters: Mapping[str, Any] | None = None,
    convention: str = "physical",
    weights: Any = (1.0, 1.0, 1.0),
    date: Any = None,
) -> dict[str, Any]:
    """The metadata block of a JSON table.

    Parameters
    ----------
    df : DataFrame
        The table (its ``attrs["parameters"]`` are used when ``parameters`` is None).
    table : str
        Table name ("orientation", "designs", "sweep", ...).
    parameters : mapping, optional
        How the table was computed.
    convention : str
        Convention of the rows ("physical"; the designs table also has a per-row column).
    weights : sequence of 3 float
    date : datetime or str, optional
        Date of the computation (default: now, ISO 8601 UTC); injectable for reproducible files.

    Returns
    -------
    dict
        ``table, schema_version, versions, date, convention, weights, parameters, n_rows,
        columns`` (name -> description and type).
    """
    params = dict(df.attrs.get("parameters", {})) if parameters is None else dict(parameters)
    return {
        "table": table,
        "schema_version": JSON_SCHEMA_VERSION,
        "versions": versions(),
        "date": iso_date(date),
        "convention": convention,
        "weights": [float(a) for a in weights],
        "parameters": _json_scalar(params),
        "n_rows": len(df),
        "columns": _columns_meta(df),
    }


def to_json_text(df: pd.DataFrame, metadata: Mapping[str, Any] | None = None) -> str:
    """The table as JSON: ``{"metadata": {...}, "rows": [{column: value}, ...]}``.

    Strict JSON (no NaN or Infinity tokens): NaN becomes null, +-inf the strings ``"inf"`` and
    ``"-inf"`` (:data:`JSON_INFINITIES`, in the metadata too), complex numbers [re, im] pairs, a
    complex list a list of pairs; the metadata's ``columns`` and ``n_rows`` always describe ``df``.
    """
    meta = dict(metadata) if metadata is not None else table_metadata(df)
    meta["columns"] = _columns_meta(df)
    meta["n_rows"] = len(df)
    rows = [{c: _json_scalar(v) for c, v in zip(df.columns, rec)} for rec in df.itertuples(index=False, name=None)]
    return json.dumps({"metadata": _json_scalar(meta), "rows": rows}, indent=1, allow_nan=False) + "\n"


def to_csv_text(df: pd.DataFrame) -> str:
    """The table as CSV: every column, floats in round-trip precision, NaN as empty cells."""
    out = df.copy()
    for c in out.columns:
        if c in COMPLEX_COLUMNS or _kind(df, c) == "complex_list":
            out[c] = [format_complex_list(v) for v in out[c]]
    return out.to_csv(index=False, lineterminator="\n")


# --------------------------------------------------------------------------------------------
# excerpts: LaTeX and Markdown


def _numeric(s: pd.Series) -> bool:
    """Right-aligned in LaTeX / Markdown: numeric, not boolean."""
    return bool(pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s))


def _integral(s: pd.Series) -> bool:
    """An angle column whose values are all whole numbers (a grid of whole degrees)."""
    if not _numeric(s) or not s.name or not str(s.name).endswith("_deg"):
        return False
    v = s.to_numpy(float)
    v = v[np.isfinite(v)]
    return bool(v.size) and bool(np.all(v == np.round(v)))


def excerpt_frames(df: pd.DataFrame, excerpt: Excerpt) -> tuple[list[tuple[str, pd.DataFrame]], list[str]]:
    """The parts of an excerpt as DataFrames of formatted cells, and the numbered notes.

    Rows: every ``excerpt.every_deg`` of theta^2_1 (when set and at least one row matches).
    Columns of a part that ``df`` lacks are left out. The note column's distinct texts become
    notes 1, 2, ... (in order of first appearance) and the last part gets a column ``note`` with
    each row's number.

    Returns
    -------
    (list of (str, DataFrame), list of str)
        (title, cells) per part; the notes.
    """
    rows = df
    if excerpt.every_deg and "theta21_deg" in df.columns:
        th = df["theta21_deg"].to_numpy(float)
        keep = np.isclose(np.mod(th + 0.5 * excerpt.every_deg, excerpt.every_deg), 0.5 * excerpt.every_deg,
                          rtol=0, atol=1e-9)
        if keep.any():
            rows = df[keep]
    notes: list[str] = []
    numbers: list[str] = []
    nc = excerpt.note_column
    note_cols = [c for c in ((nc,) if isinstance(nc, str) else (nc or ())) if c in rows.columns]
    if note_cols:
        for rec in rows[note_cols].itertuples(index=False, name=None):
            texts = [str(v) for v in rec if not _is_nan(v) and str(v) not in ("", "ok")]
            text = "; ".join(dict.fromkeys(texts))
            if text and text not in notes:
                notes.append(text)
            numbers.append(str(notes.index(text) + 1) if text else "")
    parts = []
    for k, (title, cols) in enumerate(excerpt.parts):
        cells = {}
        for c in cols:
            if c == "row":
                cells[c] = [str(i + 1) for i in range(len(rows))]
                continue
            if c not in rows.columns:
                continue
            integer = _integral(rows[c])
            cells[c] = [format_cell(c, v, integer) for v in rows[c]]
        frame = pd.DataFrame(cells, index=range(len(rows)))
        if k == len(excerpt.parts) - 1 and numbers:
            frame["note"] = numbers
        frame.attrs["numeric"] = {c: c in ("note", "row") or _numeric(rows[c]) for c in frame.columns}
        parts.append((title, frame))
    return parts, notes


def _latex_escape(text: str) -> str:
    repl = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(repl.get(ch, ch) for ch in text)


def _excerpt_of(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None) -> Excerpt:
    if isinstance(columns, Excerpt):
        return columns
    cols = tuple(c for c in (columns or list(df.columns)) if c in df.columns)
    return Excerpt(parts=(("", cols),))


def _caption(caption: str | None, title: str, k: int, n: int) -> str:
    parts = [p for p in (caption, title if n > 1 else "") if p]
    text = " - ".join(parts)
    if n > 1:
        text += f" ({k + 1}/{n})"
    return text


def to_latex_text(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None = None, caption: str | None = None,
                  longtable: bool | None = None) -> str:
    """The table (or its excerpt) as LaTeX: booktabs rules, one table per part, numbered notes.

    Needs ``\\usepackage{booktabs, longtable, amsmath}`` (:data:`LATEX_PACKAGES`). Written by
    :meth:`pandas.io.formats.style.Styler.to_latex` (``p{}`` columns for text, cells escaped);
    a part longer than :data:`LONGTABLE_ROWS` rows is a ``longtable`` (``longtable=True/False``
    forces it). Numbers formatted by :func:`format_cell`; NaN cells empty.

    Parameters
    ----------
    df : DataFrame
    columns : sequence of str or Excerpt, optional
        Columns (one part) or an :class:`~gyroblock.reports.schema.Excerpt`; default all columns.
    caption : str, optional
    longtable : bool, optional
    """
    ex = _excerpt_of(df, columns)
    parts, notes = excerpt_frames(df, ex)
    widths = dict(ex.text_width_cm)
    out = [f"% gyroblock table: needs \\usepackage{{{','.join(LATEX_PACKAGES)}}}"]
    for k, (title, frame) in enumerate(parts):
        numeric = frame.attrs["numeric"]
        long = len(frame) > LONGTABLE_ROWS if longtable is None else bool(longtable)
        fmt = "".join("r" if numeric[c] else f"p{{{widths.get(c, 5.0):g}cm}}" for c in frame.columns)
        shown = frame.rename(columns={c: LATEX_LABELS.get(c, _latex_escape(c)) for c in frame.columns})
        sty = shown.style.hide(axis="index").format(escape="latex")
        cap = _latex_escape(_caption(caption, title, k, len(parts))) or None
        last = k == len(parts) - 1
        note_tex = _latex_notes(notes) if last and notes else ""
        if long:
            tex = sty.to_latex(column_format=fmt, hrules=True, environment="longtable", caption=cap)
            # Styler puts table styles inside the longtable (the first row); the font size must
            # be set around it: written here by hand, and the notes after it (they may break
            # across pages)
            out.append("{\\footnotesize\\setlength{\\tabcolsep}{3pt}\n" + tex.rstrip("\n") + "\n}\n" + note_tex)
        else:
            sty.set_table_styles([{"selector": "footnotesize", "props": ":;"},
                                  {"selector": "setlength", "props": ":{\\tabcolsep}{3pt};"}], overwrite=False)
            tex = sty.to_latex(column_format=fmt, hrules=True, caption=cap, position="!htbp",
                               position_float="centering")
            # pandas writes no table notes: short ones inside the float, long ones after it
            if note_tex and sum(map(len, notes)) <= NOTES_IN_FLOAT_CHARS:
                tex = tex.replace("\\end{table}", "\\par\\smallskip\n" + note_tex + "\\end{table}")
            elif note_tex:
                tex = tex.rstrip("\n") + "\n" + note_tex
            out.append(tex.rstrip("\n"))
    return "\n\n".join(out) + "\n"


#: notes longer than this (characters) are printed after the table, where they can break across pages
NOTES_IN_FLOAT_CHARS = 1200


def _latex_notes(notes: list[str]) -> str:
    """The numbered notes as an enumerate list (numbers 1, 2, ... as referenced from the rows)."""
    items = "\n".join(f"\\item {_latex_escape(n)}" for n in notes)
    return ("{\\footnotesize\\noindent Notes:\n"
            f"\\begin{{enumerate}}\\setlength{{\\itemsep}}{{0pt}}\n{items}\n\\end{{enumerate}}}}\n")


def to_markdown_text(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None = None, caption: str | None = None) -> str:
    """The table (or its excerpt) as Markdown pipe tables, one per part, and the numbered notes.

    Hand-written: :meth:`pandas.DataFrame.to_markdown` needs the optional ``tabulate`` package.
    Cells formatted like :func:`to_latex_text`; '|' escaped.
    """
    ex = _excerpt_of(df, columns)
    parts, notes = excerpt_frames(df, ex)

    def cell(s: str) -> str:
        return s.replace("|", r"\|").replace("\n", " ")

    lines: list[str] = []
    for k, (title, frame) in enumerate(parts):
        head = _caption(caption, title, k, len(parts))
        if head:
            lines += [head, ""]
        numeric = frame.attrs["numeric"]
        lines.append("| " + " | ".join(cell(MARKDOWN_LABELS.get(c, c)) for c in frame.columns) + " |")
        lines.append("|" + "|".join("---:" if numeric[c] else "---" for c in frame.columns) + "|")
        for rec in frame.itertuples(index=False, name=None):
            lines.append("| " + " | ".join(cell(v) for v in rec) + " |")
        lines.append("")
    if notes:
        lines += ["Notes:", ""] + [f"{k + 1}. {cell(n)}" for k, n in enumerate(notes)] + [""]
    return "\n".join(lines).rstrip("\n") + "\n"


def _render(df: pd.DataFrame, fmt: str, metadata: Mapping[str, Any], display: Sequence[str] | Excerpt | None,
            caption: str | None) -> str:
    if fmt == "csv":
        return to_csv_text(df)
    if fmt == "json":
        return to_json_text(df, metadata)
    if fmt == "tex":
        return to_latex_text(df, display, caption)
    return to_markdown_text(df, display, caption)


def check_formats(formats: Iterable[str]) -> tuple[str, ...]:
    """``formats`` without duplicates, checked to be a non-empty subset of :data:`FORMATS`."""
    fs = tuple(dict.fromkeys(formats))
    bad = [f for f in fs if f not in FORMATS]
    if not fs or bad:
        raise InvalidParameterError(f"formats must be a non-empty subset of {FORMATS}, got {list(formats)!r}")
    return fs


def write_table(
    df: pd.DataFrame,
    folder: str | Path,
    stem: str,
    formats: Iterable[str] = FORMATS,
    *,
    metadata: Mapping[str, Any] | None = None,
    display_columns: Sequence[str] | Excerpt | None = None,
    caption: str | None = None,
    date: Any = None,
) -> dict[str, Path]:
    """Write ``df`` as ``folder/stem.<fmt>`` for each format, each file atomically.

    All formats are rendered in memory first, so a serialization error writes nothing; then the
    files are written as one commit with :func:`atomic_write_texts` (all new or all as before).

    Parameters
    ----------
    df : DataFrame
    folder : str or Path
        Created if absent.
    stem : str
        File name without extension.
    formats : iterable of {"csv", "json", "tex", "md"}
    metadata : mapping, optional
        JSON metadata block (default :func:`table_metadata` of ``df`` with ``date``).
    display_columns : sequence of str or Excerpt, optional
        What the LaTeX and Markdown versions show (default: every column, every row).
    caption : str, optional
        Caption of the LaTeX table and heading line of the Markdown one.

    Returns
    -------
    dict
        format -> written path.
    """
    texts = render_table(df, stem, formats, metadata=metadata, display_columns=display_columns, caption=caption,
                         date=date)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = table_files(out, stem, texts)
    atomic_write_texts({paths[f]: texts[f] for f in texts})
    return paths


def table_files(folder: str | Path, stem: str, formats: Iterable[str]) -> dict[str, Path]:
    """format -> ``folder/stem.<format>``: where :func:`write_table` writes each format."""
    return {f: Path(folder) / f"{stem}.{f}" for f in formats}


def render_table(
    df: pd.DataFrame,
    stem: str,
    formats: Iterable[str] = FORMATS,
    *,
    metadata: Mapping[str, Any] | None = None,
    display_columns: Sequence[str] | Excerpt | None = None,
    caption: str | None = None,
    date: Any = None,
) -> dict[str, str]:
    """The texts :func:`write_table` writes: format -> file content (same arguments, no folder)."""
    fs = check_formats(formats)
    if not stem or Path(stem).name != stem:
        raise InvalidParameterError(f"stem must be a bare file name without folder, got {stem!r}")
    meta = table_metadata(df, stem, date=date) if metadata is None else metadata
    return {f: _render(df, f, meta, display_columns, caption) for f in fs}


# --------------------------------------------------------------------------------------------
# reading back


def _read_text(path: Path) -> str:
    """The file's text (UTF-8; a leading byte-order mark, as spreadsheets write it, is dropped)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TableFormatError(path, f"cannot be read: {exc.strerror or exc}") from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = exc.start + (3 if raw.startswith(b"\xef\xbb\xbf") else 0)
        raise TableFormatError(path, f"is not UTF-8 text (byte {at}: {raw[at:at + 1]!r}); "
                                     "gyroblock writes UTF-8") from exc


def _shown(v: Any, limit: int = 40) -> str:
    """``repr(v)``, abridged when long (a hostile cell may hold thousands of characters)."""
    try:
        text = repr(v)
    except ValueError:  # an int too long for str (sys.get_int_max_str_digits)
        return "<an integer too long to show>"
    return text if len(text) <= limit else f"{text[:limit // 2]}...{text[-8:]} ({len(text)} characters)"


def _is_nan(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


class _Token:
    """A number token standard JSON has no value for (NaN, Infinity, 1e400): kept to be refused with its place."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text if len(self.text) <= 40 else f"{self.text[:20]}... ({len(self.text)} characters)"


class _Object(dict):
    """A parsed JSON object that remembers the keys it was given more than once."""

    duplicates: tuple[str, ...] = ()


def _pairs(items: list[tuple[str, Any]]) -> _Object:
    obj = _Object(items)
    if len(obj) != len(items):
        keys = [k for k, _ in items]
        obj.duplicates = tuple(dict.fromkeys(k for k in keys if keys.count(k) > 1))
    return obj


def _float_token(text: str) -> float | _Token:
    x = float(text)
    return x if math.isfinite(x) else _Token(text)


def _int_token(text: str) -> int | _Token:
    try:
        return int(text)
    except ValueError:  # more digits than int() converts
        return _Token(text)


def _label(where: Sequence[Any]) -> str:
    parts = [f"[{w}]" if isinstance(w, int) else (f".{w}" if k else str(w)) for k, w in enumerate(where)]
    return "".join(parts) or "the top level"


def _nonstandard(value: Any, where: list[Any]) -> tuple[list[Any], str] | None:
    """The first duplicate key or non-standard number in ``value`` (document order): (place, message)."""
    if isinstance(value, _Token):
        return where, (f"the non-standard JSON number {value!r} in {_label(where)}; expected a finite number "
                       "(gyroblock writes NaN as null and +-inf as the strings \"inf\" and \"-inf\")")
    if isinstance(value, dict):
        dups = getattr(value, "duplicates", ())
        if dups:
            return where + [dups[0]], (f"duplicate key {dups[0]!r} in {_label(where)} (a reader would silently take "
                                       "one of the values); expected each key once")
        for k, v in value.items():
            found = _nonstandard(v, where + [k])
            if found:
                return found
    elif isinstance(value, list):
        for i, v in enumerate(value):
            found = _nonstandard(v, where + [i])
            if found:
                return found
    return None


def _load_json(path: Path, text: str) -> Any:
    """Strict JSON: refuses duplicate keys and the tokens NaN, Infinity, -Infinity and numbers beyond float.

    Raises :class:`TableFormatError` naming the place: the row and column for a cell, the dotted
    field (``metadata.parameters.step``) elsewhere.
    """
    try:
        data = json.loads(text, object_pairs_hook=_pairs, parse_float=_float_token, parse_int=_int_token,
                          parse_constant=_Token)
        found = _nonstandard(data, [])
    except json.JSONDecodeError as exc:
        raise TableFormatError(path, f"is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); "
                                     "truncated or edited?") from exc
    except RecursionError:
        raise TableFormatError(path, "nests arrays or objects too deeply to be a gyroblock table") from None
    if found:
        where, message = found
        in_rows = len(where) >= 2 and where[0] == "rows" and isinstance(where[1], int)
        raise TableFormatError(path, message, where[1] if in_rows else None,
                               str(where[2]) if in_rows and len(where) >= 3 else None)
    return data


def _n_rows(path: Path, meta: Mapping[str, Any]) -> int | None:
    """The metadata's row count (None when the field is absent, as in files of schema version 1)."""
    if "n_rows" not in meta:
        return None
    n = meta["n_rows"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise TableFormatError(path, f"metadata field 'n_rows' must be a non-negative integer (the number of rows), "
                                     f"got {_shown(n)} of type {type(n).__name__}")
    return n


#: the int64 range of an int column
_INT64 = (-(2**63), 2**63 - 1)


def _json_number(v: Any) -> float | None:
    """A float cell or part of a JSON table as a float: null -> NaN, "inf"/"-inf" -> +-inf; None if not a number."""
    if v is None:
        return math.nan
    if isinstance(v, str):
        return JSON_INFINITIES.get(v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        return float(v)
    except OverflowError:  # an integer token beyond the float range
        return None


def _json_cell(path: Path, k: int, c: str, kind: str, v: Any) -> Any:
    """One JSON cell checked against its column type and converted."""
    def bad(expected: str) -> TableFormatError:
        return TableFormatError(path, f"expected {expected} for a {kind} column, got {_shown(v)}", k, c)

    if kind == "bool":
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("an integer")
        if not _INT64[0] <= v <= _INT64[1]:
            raise bad("an integer within the int64 range")
        return v
    if kind == "float":
        x = _json_number(v)
        if x is None:
            big = isinstance(v, int) and not isinstance(v, bool)
            raise bad("a number within the float range (|x| < 1.8e308)" if big else
                      'a number or null (or "inf", "-inf")')
        return x
    if kind == "str":
        if v is None:
            return ""
        if not isinstance(v, str):
            raise bad("text or null")
        return v
    # complex_list
    if v is None:
        return None
    if not isinstance(v, list) or not all(isinstance(z, list) and len(z) == 2 for z in v):
        raise bad("null or a list of [re, im] pairs")
    parts = [[_json_number(p) for p in z] for z in v]
    if any(p is None for z in parts for p in z):
        raise bad('null or a list of [re, im] pairs of numbers within the float range, null or "inf", "-inf"')
    return tuple(complex(re_, im) for re_, im in parts)


def _check_documented_type(path: Path, c: str, kind: str) -> None:
    """A documented column must keep its type (int and float may stand for each other)."""
    want = column_type(c)
    if want is None or want == kind or {want, kind} <= {"int", "float"}:
        return
    raise TableFormatError(path, f"metadata gives type {kind!r}, the schema documents {want!r}", None, c)


def _frame(columns: Sequence[str], kinds: Mapping[str, str], data: dict[str, list[Any]]) -> pd.DataFrame:
    series = {}
    for c in columns:
        k = kinds[c]
        dtype = {"bool": bool, "int": "int64", "float": float}.get(k, object)
        series[c] = pd.Series(data[c], dtype=dtype)
    return pd.DataFrame(series, columns=list(columns))


def read_json_table(path: str | Path) -> pd.DataFrame:
    """Read a table written by :func:`write_table` (JSON) back into a DataFrame.

    Column order and types come from the metadata block (null -> NaN and ``"inf"``/``"-inf"`` ->
    +-inf in float columns, [re, im] pairs -> complex tuples); the metadata is in
    ``df.attrs["metadata"]``. The JSON must be standard: no duplicate keys, no ``NaN``,
    ``Infinity`` or numbers beyond the float range (Python's :mod:`json` accepts all of them).

    Raises
    ------
    TableFormatError
        Not UTF-8, not JSON (e.g. truncated), not standard JSON, not a gyroblock table, an
        ``n_rows`` that is not a count or differs from the number of rows, a row with a missing
        or an extra column, a cell of the wrong type (a non-bool in a bool column, a bool in a
        number column, an integer beyond int64, ...), or a documented column whose metadata type
        contradicts the schema.
    """
    p = Path(path)
    data = _load_json(p, _read_text(p))
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list) or not isinstance(data.get("metadata"), dict):
        raise TableFormatError(p, "is not a gyroblock JSON table (expected 'metadata' and 'rows')")
    meta = data["metadata"]
    colmeta = meta.get("columns")
    if not isinstance(colmeta, dict) or not all(isinstance(v, dict) for v in colmeta.values()):
        raise TableFormatError(p, "metadata has no 'columns' block (name -> description and type)")
    cols = list(colmeta)
    kinds = {c: colmeta[c].get("type", "str") for c in cols}
    for c, k in kinds.items():
        if not isinstance(k, str) or k not in KINDS:
            raise TableFormatError(p, f"metadata gives the unknown type {_shown(k)} (expected one of {KINDS})", None, c)
        _check_documented_type(p, c, k)
    rows = data["rows"]
    n = _n_rows(p, meta)
    if n is not None and n != len(rows):
        raise TableFormatError(p, f"has {len(rows)} rows, its metadata says {n} (truncated or edited?)")
    out: dict[str, list[Any]] = {c: [] for c in cols}
    want = set(cols)
    for k, r in enumerate(rows):
        if not isinstance(r, dict):
            raise TableFormatError(p, f"a row must be an object {{column: value}}, got {type(r).__name__}", k)
        if set(r) != want:
            missing = [c for c in cols if c not in r]
            extra = [c for c in r if c not in want]
            what = f"missing {missing}" if missing else f"columns not in the metadata {extra}"
            raise TableFormatError(p, what, k, (missing or extra)[0])
        for c in cols:
            out[c].append(_json_cell(p, k, c, kinds[c], r[c]))
    df = _frame(cols, kinds, out)
    df.attrs["metadata"] = dict(meta)
    return df


#: a number as a CSV table writes it (Python's repr of a float, an int); also inf, -inf
_CSV_FLOAT = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?")
_CSV_INT = re.compile(r"-?\d{1,19}")


def _csv_cell(path: Path, k: int, c: str, kind: str, v: str) -> Any:
    def bad(expected: str) -> TableFormatError:
        return TableFormatError(path, f"expected {expected} for a {kind} column, got {_shown(v)}", k, c)

    if kind == "bool":
        if v not in ("True", "False"):
            raise bad("True or False")
        return v == "True"
    if kind == "int":
        if not _CSV_INT.fullmatch(v) or not _INT64[0] <= int(v) <= _INT64[1]:
            long = bool(re.fullmatch(r"-?\d+", v))
            raise bad("an integer within the int64 range" if long else "an integer (digits, an optional '-')")
        return int(v)
    if kind == "float":
        if v == "":
            return math.nan
        if v in ("inf", "-inf"):
            return float(v)
        if not _CSV_FLOAT.fullmatch(v):
            raise bad("a decimal number, inf, -inf or an empty cell (NaN)")
        x = float(v)
        if not math.isfinite(x):
            raise bad("a number within the float range (|x| < 1.8e308)")
        return x
    if kind == "complex_list":
        try:
            return parse_complex_list(v)
        except InvalidParameterError:
            raise bad("'re+imj;...' or an empty cell") from None
    return v


def _companion_metadata(p: Path, header: list[str]) -> dict[str, Any] | None:
    """The metadata of ``<stem>.json`` beside the CSV when it describes this table (same columns)."""
    j = p.with_suffix(".json")
    if not j.is_file():
        return None
    try:
        meta = _load_json(j, _read_text(j)).get("metadata", {})
        cols = list(meta.get("columns", {}))
    except (TableFormatError, AttributeError, TypeError):  # not a table: the CSV is read on its own
        return None
    if cols == header:
        _n_rows(j, meta)
        return meta
    if set(header) < set(cols):  # the CSV lost columns that its table has
        missing = [c for c in cols if c not in header]
        raise TableFormatError(p, f"lacks the columns {missing} that its table has (metadata of {j.name})", None,
                               missing[0])
    return None


def read_csv_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV table written by :func:`write_table` back (eigenvalues parsed to complex tuples).

    Empty cells are NaN in numeric columns and '' in text columns. Column types come from the
    metadata of a JSON table of the same stem beside the file when it lists the same columns,
    else from the schema (:func:`~gyroblock.reports.schema.column_type`); undocumented columns
    are read as pandas infers them. Numbers must be as gyroblock writes them: decimal (Python's
    ``repr``), ``inf``, ``-inf``; not ``1_000``, `` 1.5``, ``nan``, ``Infinity`` nor beyond the
    float (int64 for int columns) range. A leading UTF-8 byte-order mark is dropped.

    Raises
    ------
    TableFormatError
        Not UTF-8, no trailing newline (truncated), a record with another number of fields than
        the header, duplicate column names, a cell of the wrong type (e.g. ``1`` in a bool
        column, ``True`` in a number column), a number written otherwise, fewer columns or rows
        than the companion JSON's metadata says, or a companion whose ``n_rows`` is not a count.
    """
    p = Path(path)
    text = _read_text(p)
    if not text:
        raise TableFormatError(p, "is empty")
    if not text.endswith("\n"):
        raise TableFormatError(p, "does not end with a newline: truncated?")
    records = list(csv.reader(io.StringIO(text, newline="")))
    header = records[0]
    if len(set(header)) != len(header):
        dup = next(c for c in header if header.count(c) > 1)
        raise TableFormatError(p, "has a duplicate column name", None, dup)
    for k, rec in enumerate(records[1:]):
        if len(rec) != len(header):
            raise TableFormatError(p, f"has {len(rec)} fields, the header {len(header)} (truncated or edited?)", k)
    meta = _companion_metadata(p, header)
    body = records[1:]
    n = _n_rows(p.with_suffix(".json"), meta) if meta is not None else None
    if n is not None and n != len(body):
        raise TableFormatError(p, f"has {len(body)} rows, the metadata of {p.with_suffix('.json').name} says "
                                  f"{n} (truncated or edited?)")
    kinds: dict[str, str] = {}
    for c in header:
        k = (meta["columns"][c].get("type") if meta is not None else None) or column_type(c)
        kinds[c] = k if isinstance(k, str) and k in KINDS else "infer"
    data: dict[str, list[Any]] = {c: [] for c in header}
    for k, rec in enumerate(body):
        for c, v in zip(header, rec):
            data[c].append(v if kinds[c] == "infer" else _csv_cell(p, k, c, kinds[c], v))
    infer = [i for i, c in enumerate(header) if kinds[c] == "infer"]
    # by position, not by name: pandas renames some headers (empty ones to "Unnamed: 0")
    inferred = pd.read_csv(io.StringIO(text), header=None, skiprows=1, names=range(len(header)), usecols=infer,
                           keep_default_na=False, na_values=[""]) if infer else None
    series = {}
    for i, c in enumerate(header):
        if kinds[c] == "infer":
            series[c] = inferred[i] if inferred is not None else pd.Series([], dtype=object)
        else:
            dtype = {"bool": bool, "int": "int64", "float": float}.get(kinds[c], object)
            series[c] = pd.Series(data[c], dtype=dtype)
    return pd.DataFrame(series, columns=header)


def read_table(path: str | Path) -> pd.DataFrame:
    """:func:`read_json_table` or :func:`read_csv_table` by the file's extension."""
    p = Path(path)
    if p.suffix == ".json":
        return read_json_table(p)
    if p.suffix == ".csv":
        return read_csv_table(p)
    raise InvalidParameterError(f"path must end in .json or .csv, got {str(path)!r}")
