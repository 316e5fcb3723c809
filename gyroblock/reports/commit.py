"""Atomic file commits: a command's files written into their folder as one commit, or not at all.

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

Before anything is created, :func:`check_folder_path` checks that an output folder path can be
a folder (:class:`UnusableFolderError` otherwise).
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import secrets
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: commits are not locked (journaled all the same)
    fcntl = None

from ..errors import GyroblockError, InvalidParameterError
from ..interrupts import checkpoint, deferred_interrupt
from .cells import shown

__all__ = [
    "JOURNAL_NAME", "JOURNAL_VERSION", "LOCK_NAME", "STALE_TEMPORARY_S", "CommitError", "UnusableFolderError",
    "atomic_write", "atomic_write_text", "atomic_write_texts", "check_folder_path", "check_writable", "folder_lock",
    "recover_commit", "remove_stale_temporaries",
]

#: a temporary of the same target older than this (s), in no journal, is left over by a killed
#: unjournaled write (an older gyroblock): removed
STALE_TEMPORARY_S = 60.0

#: the lock file of a folder during a commit into it (``fcntl.flock``; removed after each commit)
LOCK_NAME = ".gyroblock-commit.lock"

#: the journal of the commit in progress in a folder (removed when the commit is complete)
JOURNAL_NAME = ".gyroblock-commit.journal"

#: version of the journal's layout
JOURNAL_VERSION = 1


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
            raise refuse(f"names {shown(entry)}")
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
