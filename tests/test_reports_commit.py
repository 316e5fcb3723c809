"""Tests of gyroblock.reports.commit: atomic writes, one commit per folder, concurrent and interrupted commits.

A table's files (written by gyroblock.reports.writers.write_table) are one commit; the commits
here write small texts or the synthetic tables of tests/table_samples.py.
"""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest

import gyroblock as gb
from gyroblock.reports import commit, writers
from tests.table_samples import listing, sample_table


@pytest.fixture
def table():
    return sample_table()


# --------------------------------------------------------------------------------------------
# atomic writes


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_atomic_write_leaves_no_partial_file(tmp_path, exc):
    target = tmp_path / "t.json"

    def half(fh):
        fh.write('{"half": ')
        raise exc

    with pytest.raises(type(exc)):
        commit.atomic_write(target, half)
    assert listing(tmp_path) == []
    target.write_text("old")
    with pytest.raises(type(exc)):
        commit.atomic_write(target, half)
    assert listing(tmp_path) == ["t.json"] and target.read_text() == "old"


def test_stale_temporaries_of_the_same_target_are_removed(tmp_path):
    """A killed write leaves .<name>.XXXX.tmp; the next write of that target removes it (not others')."""
    stale = tmp_path / ".t.csv.abcd1234.tmp"
    stale.write_text("")
    other = tmp_path / ".u.csv.abcd1234.tmp"
    other.write_text("")
    fresh = tmp_path / ".t.csv.fresh999.tmp"  # a write in progress elsewhere: recent, kept
    fresh.write_text("")
    old = time.time() - 2 * commit.STALE_TEMPORARY_S
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    commit.atomic_write_text(tmp_path / "t.csv", "a\n1\n")
    assert listing(tmp_path) == [".t.csv.fresh999.tmp", ".u.csv.abcd1234.tmp", "t.csv"]


def test_a_failure_in_the_rename_leaves_no_temporary(tmp_path, monkeypatch, table):
    def broken(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(commit.os, "replace", broken)
    with pytest.raises(OSError, match="No space"):
        writers.write_table(table, tmp_path, "t", ("csv",))
    assert listing(tmp_path) == []


def test_a_multi_file_write_is_one_commit(tmp_path, monkeypatch):
    """Several files: all staged, then all renamed; a failure while staging changes nothing, a
    rename that fails once past the commit point is completed from the journal."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("old a")
    with pytest.raises(UnicodeEncodeError):  # the second text cannot be written as UTF-8: staging fails
        commit.atomic_write_texts({a: "new a", b: "new \udc80"})
    assert listing(tmp_path) == ["a.csv"] and a.read_text() == "old a"
    real, calls = os.replace, []

    def second_fails_once(src, dst):
        if Path(dst).suffix == ".csv":
            calls.append(dst)
            if len(calls) == 2:
                raise OSError(5, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(commit.os, "replace", second_fails_once)
    assert commit.atomic_write_texts({a: "new a", b: "new b"}) == [a, b]
    assert (a.read_text(), b.read_text()) == ("new a", "new b") and listing(tmp_path) == ["a.csv", "b.csv"]
    assert calls == [a, b, b]  # b renamed again by the roll-forward
    monkeypatch.setattr(commit.os, "replace", real)
    assert commit.atomic_write_texts({a: "A", b: "B"}) == [a, b]
    assert (a.read_text(), b.read_text()) == ("A", "B") and listing(tmp_path) == ["a.csv", "b.csv"]


def test_an_interrupt_recorded_before_the_commit_keeps_the_old_files(tmp_path):
    """Under a deferral (a CLI command), a Ctrl-C recorded during the work stops the commit."""
    from gyroblock.interrupts import deferred_interrupt

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("old a")
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)  # recorded, not raised
            commit.atomic_write_texts({a: "new a", b: "new b"})
    assert listing(tmp_path) == ["a.csv"] and a.read_text() == "old a"


def test_the_write_probe_is_removed_under_an_interrupt(tmp_path):
    from gyroblock.interrupts import deferred_interrupt

    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            commit.check_writable(tmp_path / "out")
            raise AssertionError("not reached: the probe's end is a checkpoint")
    assert listing(tmp_path) == ["out"] and listing(tmp_path / "out") == []


def test_written_files_have_ordinary_permissions(tmp_path, table):
    p = writers.write_table(table, tmp_path, "t", ("md",))["md"]
    assert p.stat().st_mode & 0o044 == 0o044  # readable by group and others (umask 022), not mkstemp's 0600


def test_bad_arguments(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        commit.check_writable(f / "sub")


# --------------------------------------------------------------------------------------------
# commits: concurrent, interrupted (item 6 of "Green on every machine": a hostile test of the commit)

#: the files of one command's commit (two tables, two formats), as the export writes them
SET = ("orientation_table.csv", "orientation_table.json", "named_designs.csv", "named_designs.json",
       "orientation_table.md", "named_designs.md")


def _texts(folder: Path, tag: str) -> dict[Path, str]:
    return {folder / name: f"{tag}\n" for name in SET}


def _tags(folder: Path) -> dict[str, str]:
    """file -> the tag of the commit that wrote it (every file of SET that exists)."""
    return {name: (folder / name).read_text() for name in SET if (folder / name).exists()}


def _leftovers(folder: Path) -> list[str]:
    """Temporaries, the journal, the lock file: anything but the set itself."""
    return sorted(p.name for p in folder.iterdir() if p.name not in SET)


def test_concurrent_commits_into_one_folder_never_interleave(tmp_path, monkeypatch):
    """Commit B starts while commit A has renamed its first file: B waits for the folder's lock.

    Deterministic: A's first rename starts B (another thread: its own open file description, so
    the flock conflicts as between processes) and A goes on only once B has either finished
    (no lock: B's files land between A's renames, the fault) or called ``fcntl.flock`` to wait.
    """
    import fcntl
    import threading

    _a = commit.atomic_write_texts(_texts(tmp_path, "old"))
    real_replace, real_flock = os.replace, fcntl.flock
    b_waits_or_ends = threading.Event()
    errors: list[BaseException] = []

    def commit_b():
        try:
            commit.atomic_write_texts(_texts(tmp_path, "B"))
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            errors.append(exc)
        finally:
            b_waits_or_ends.set()

    b = threading.Thread(target=commit_b, name="commit-B")
    started = []

    def replace(src, dst):
        real_replace(src, dst)
        if threading.current_thread() is threading.main_thread() and Path(dst).name in SET and not started:
            started.append(True)
            b.start()
            assert b_waits_or_ends.wait(60), "commit B neither ended nor waited for the folder lock"

    def flock(fd, op):
        if threading.current_thread() is b and op & fcntl.LOCK_EX:
            b_waits_or_ends.set()  # B is about to wait: A holds the lock
        return real_flock(fd, op)

    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(fcntl, "flock", flock)
    commit.atomic_write_texts(_texts(tmp_path, "A"))
    b.join(60)
    assert not b.is_alive() and not errors, errors
    assert set(_tags(tmp_path).values()) == {"B\n"}, _tags(tmp_path)  # B after A, whole
    assert _leftovers(tmp_path) == []


def _commit_in_a_process(folder: str, tag: str, rounds: int, barrier) -> None:
    barrier.wait()
    for k in range(rounds):
        commit.atomic_write_texts(_texts(Path(folder), f"{tag}{k}"))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_concurrent_processes_leave_one_complete_set(tmp_path):
    """Two processes commit the same set into one folder at once, several trials: one commit's set wins whole."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    for trial in range(5):
        folder = tmp_path / f"trial{trial}"
        folder.mkdir()
        barrier = ctx.Barrier(2)
        procs = [ctx.Process(target=_commit_in_a_process, args=(str(folder), tag, 2, barrier)) for tag in "PQ"]
        for p in procs:
            p.start()
        for p in procs:
            p.join(60)
        assert [p.exitcode for p in procs] == [0, 0]
        tags = set(_tags(folder).values())
        assert len(tags) == 1 and len(_tags(folder)) == len(SET), (trial, _tags(folder))
        assert _leftovers(folder) == []


def _killed_after_first_rename(folder: str, signum: int = signal.SIGKILL) -> None:
    """A commit signalled (SIGKILL; or SIGTERM with its default action, which the commit holds back) between
    its first and second rename."""
    real = os.replace
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

    sent = []

    def replace(src, dst):
        real(src, dst)
        if Path(dst).name in SET and not sent:  # one signal, after the first rename
            sent.append(signum)
            os.kill(os.getpid(), signum)

    os.replace = replace
    commit.atomic_write_texts(_texts(Path(folder), "new"))


def _killed_while_staging(folder: str, signum: int) -> None:
    """A commit killed while it writes its second temporary (before any rename)."""
    texts = iter(_texts(Path(folder), "new").items())
    target, text = next(texts)

    def write(fh):
        fh.write(text[:2])
        fh.flush()
        os.kill(os.getpid(), signum)

    commit.atomic_write(target, write)


def _run_killed(fn, folder: Path, signum: int = signal.SIGKILL, exitcode: int | None = None) -> None:
    import multiprocessing

    p = multiprocessing.get_context("fork").Process(target=fn, args=(str(folder), signum))
    p.start()
    p.join(60)
    assert p.exitcode == (-signum if exitcode is None else exitcode)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_sigterm_between_renames_lets_the_commit_finish_then_stops(tmp_path):
    # SIGTERM (its default action in place) is held back during a commit (gyroblock.interrupts)
    # and delivered at its end as Terminated: one complete new set, nothing to recover, exit 143
    commit.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_after_first_rename, tmp_path, signal.SIGTERM, exitcode=143)
    assert set(_tags(tmp_path).values()) == {"new\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == [] and commit.recover_commit(tmp_path) is None


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.parametrize("signum", [signal.SIGKILL], ids=["SIGKILL"])
@pytest.mark.parametrize("recover", ["recover_commit", "check_writable", "next commit"])
def test_a_commit_killed_between_renames_is_rolled_forward(tmp_path, recover, signum):
    commit.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_after_first_rename, tmp_path, signum)
    assert sorted(_tags(tmp_path).values()) == ["new\n"] + ["old\n"] * (len(SET) - 1)  # the mixed set a kill leaves
    assert _leftovers(tmp_path)  # and its temporaries
    if recover == "recover_commit":
        assert commit.recover_commit(tmp_path) == "rolled forward"
        assert commit.recover_commit(tmp_path) is None  # nothing left to do
    elif recover == "check_writable":  # what the next `gyroblock tables` does first
        commit.check_writable(tmp_path)
    else:
        commit.atomic_write_text(tmp_path / "other.txt", "x")
        (tmp_path / "other.txt").unlink()
    assert set(_tags(tmp_path).values()) == {"new\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == []


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_commit_killed_while_staging_is_rolled_back(tmp_path):
    commit.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_while_staging, tmp_path)
    assert _leftovers(tmp_path)  # a fresh temporary, younger than STALE_TEMPORARY_S
    commit.atomic_write_text(tmp_path / "other.txt", "x")
    (tmp_path / "other.txt").unlink()
    assert set(_tags(tmp_path).values()) == {"old\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == []


def test_a_rename_failing_after_the_commit_point_is_completed_later(tmp_path, monkeypatch):
    """Past the commit point the journal decides: a rename that keeps failing raises a CommitError
    and leaves the journal; the next commit into the folder completes the interrupted one first."""
    commit.atomic_write_texts(_texts(tmp_path, "old"))
    real, calls = os.replace, []

    def fails_from_the_second(src, dst):
        if Path(dst).name in SET:
            calls.append(dst)
            if len(calls) >= 2:
                raise OSError(5, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(os, "replace", fails_from_the_second)
    with pytest.raises(commit.CommitError, match="journal") as info:
        commit.atomic_write_texts(_texts(tmp_path, "new"))
    assert isinstance(info.value, gb.GyroblockError) and isinstance(info.value, OSError)
    assert str(tmp_path) in str(info.value)
    monkeypatch.setattr(os, "replace", real)
    assert commit.recover_commit(tmp_path) == "rolled forward"
    assert set(_tags(tmp_path).values()) == {"new\n"} and _leftovers(tmp_path) == []


def test_a_damaged_or_hostile_journal_is_refused(tmp_path):
    commit.atomic_write_texts(_texts(tmp_path, "old"))
    journal = tmp_path / commit.JOURNAL_NAME
    for text in ("{not json", json.dumps({"state": "commit", "files": [["../../etc/x", "orientation_table.csv"]]}),
                 json.dumps({"state": "commit", "files": [[".x.tmp", "/abs/target"]]}),
                 json.dumps({"state": "done", "files": []})):
        journal.write_text(text)
        with pytest.raises(commit.CommitError, match=commit.JOURNAL_NAME):
            commit.recover_commit(tmp_path)
    assert set(_tags(tmp_path).values()) == {"old\n"}  # nothing renamed


def test_one_commit_is_one_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    with pytest.raises(gb.InvalidParameterError, match="one folder"):
        commit.atomic_write_texts({tmp_path / "a.csv": "a", tmp_path / "sub" / "b.csv": "b"})
    assert listing(tmp_path) == ["sub"]
