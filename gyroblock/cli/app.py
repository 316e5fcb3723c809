"""The command line's frame: the parser, the command registry, :func:`main` and its exit codes.

Each subcommand is one function decorated with :func:`subcommand`, which declares its arguments
(:func:`arg`) and enters it in :data:`COMMANDS`; :func:`build_parser` makes one sub-parser per
registered command. Every command function takes the parsed :class:`argparse.Namespace` and
returns the exit status.

Errors on bad input (unknown command, an angle outside its domain, an unwritable folder) are
printed as one line ``gyroblock: error: ...`` on stderr with a non-zero exit status, without a
traceback: :class:`gyroblock.errors.GyroblockError`, :class:`OSError` and :class:`ValueError` are
caught at the top. Ctrl-C stops a command every time with exit status 130 (``gyroblock: error:
interrupted``), SIGTERM with exit status 143 (``gyroblock: error: terminated``): a computing
command runs under :func:`gyroblock.interrupts.deferred_interrupt`, so the signal is never
raised inside CasADi (where it would be lost or turned into another error) but at the next
checkpoint (each solver call's end, each chunk, before output is committed); an error whose chain
of causes holds the interrupt is the interrupt. A reader that closes stdout (``| head``) ends the
command quietly with exit status 141.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import EXIT_TERMINATED, GyroblockError, Terminated, one_line
from ..interrupts import deferred_interrupt, raising_signals
from ..version import __version__

__all__ = ["COMMANDS", "EXIT_BROKEN_PIPE", "EXIT_FAILURE", "EXIT_INTERRUPTED", "EXIT_USAGE", "PROG", "Command", "arg",
           "build_parser", "fail", "main", "subcommand"]

PROG = "gyroblock"

#: exit status of a usage error (argparse's convention) and of a failed command
EXIT_USAGE = 2
EXIT_FAILURE = 1
#: exit status after Ctrl-C (128 + SIGINT, the shell's convention); nothing is written
EXIT_INTERRUPTED = 130
# EXIT_TERMINATED (imported): exit status after SIGTERM (128 + SIGTERM); nothing is written
#: exit status when stdout was closed by its reader (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141


class _UsageError(Exception):
    """argparse rejected the command line (raised instead of printing usage and exiting)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


@dataclass(frozen=True)
class Command:
    """A registered subcommand: its help, its arguments and the function that runs it."""

    name: str
    help: str
    arguments: tuple[tuple[tuple[Any, ...], dict[str, Any]], ...]
    run: Callable[[argparse.Namespace], int]
    #: run the whole command under :func:`gyroblock.interrupts.deferred_interrupt` (no Ctrl-C is
    #: ever raised inside CasADi; it stops the command at the next checkpoint). Off for commands
    #: that only wait for other processes (``run``: papermill reaches no checkpoint; a signal raises
    #: where it arrives, and the notebooks' kernels are shut down on the way out).
    defer_interrupts: bool = True


#: name -> Command, in the order the commands were defined
COMMANDS: dict[str, Command] = {}


def arg(*flags: Any, **kwargs: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """One ``add_argument`` call, for :func:`subcommand`."""
    return flags, kwargs


def subcommand(name: str, help: str, *arguments: tuple[tuple[Any, ...], dict[str, Any]],
               defer_interrupts: bool = True):
    """Register the decorated function as ``gyroblock <name>`` with the given :func:`arg` s."""

    def register(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        COMMANDS[name] = Command(name, help, tuple(arguments), fn, defer_interrupts)
        return fn

    return register


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per registered command."""
    parser = _Parser(
        prog=PROG,
        description="Optimal orientation of a block of three rate gyros (after V. V. Aleshkin).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        for flags, kwargs in cmd.arguments:
            p.add_argument(*flags, **kwargs)
        p.set_defaults(_run=cmd.run, _defer_interrupts=cmd.defer_interrupts)
    return parser


def fail(message: str, status: int) -> int:
    """Print ``gyroblock: error: <message>`` on stderr; returns ``status``."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 on success).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.
    """
    try:
        with raising_signals():  # SIGTERM raises Terminated, as SIGINT raises KeyboardInterrupt
            return _main(argv)
    except KeyboardInterrupt:  # wherever it arrives: parsing, the command, printing an error
        return fail("interrupted", EXIT_INTERRUPTED)
    except Terminated:
        return fail("terminated", EXIT_TERMINATED)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return fail(one_line(exc), EXIT_USAGE)
    except Terminated:
        raise
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0)
    try:
        with deferred_interrupt() if args._defer_interrupts else contextlib.nullcontext():
            status = int(args._run(args))
        return status  # (a Ctrl-C after the last checkpoint is delivered as the block ends: 130)
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except Exception as exc:
        stop = _interrupt_in_chain(exc)
        if stop is not None:
            raise (Terminated() if isinstance(stop, Terminated) else KeyboardInterrupt()) from exc
        if isinstance(exc, (GyroblockError, OSError, ValueError)):
            return fail(one_line(exc), EXIT_FAILURE)
        raise


def _interrupt_in_chain(exc: BaseException) -> BaseException | None:
    """The ``KeyboardInterrupt`` or :class:`~gyroblock.errors.Terminated` in ``exc``'s chain of causes and contexts.

    A signal raises its exception in whatever Python code runs when it is handled; inside a
    conversion that C code drives (numpy reading a CasADi matrix through ``__array__``, a SWIG
    wrapper) the C caller may replace it by its own error (``SystemError: ... returned a result
    with an exception set``), with the interrupt as its cause or context. Such an error is the
    interrupt, not a failure of the computation. None if there is no interrupt in the chain.
    """
    seen: set[int] = set()
    todo: list[BaseException | None] = [exc]
    while todo:
        e = todo.pop()
        if e is None or id(e) in seen:
            continue
        if isinstance(e, (KeyboardInterrupt, Terminated)):
            return e
        seen.add(id(e))
        todo += [e.__cause__, e.__context__]
    return None


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
