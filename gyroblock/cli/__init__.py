"""Command-line interface: ``gyroblock <command> ...`` (also ``python -m gyroblock``).

Each subcommand is one function decorated with :func:`subcommand`, which declares its arguments;
adding a command is writing one such function. Every function takes the parsed
:class:`argparse.Namespace` and returns the exit status.

Errors on bad input (unknown command, an angle outside its domain, an unwritable folder) are
printed as one line ``gyroblock: error: ...`` on stderr with a non-zero exit status, without a
traceback: :class:`gyroblock.errors.GyroblockError`, :class:`OSError` and :class:`ValueError` are
caught at the top. Commands that write files check the output folder before computing anything
and write every file atomically (:func:`gyroblock.reports.table_io.atomic_write`), so a failure leaves no
partial file. Ctrl-C stops a command every time with exit status 130 (``gyroblock: error:
interrupted``), SIGTERM with exit status 143 (``gyroblock: error: terminated``): a computing
command runs under :func:`gyroblock.interrupts.deferred_interrupt`, so the signal is never
raised inside CasADi (where it would be lost or turned into another error) but at the next
checkpoint (each solver call's end, each chunk, before output is committed); nothing computed
under an interrupt is written and an existing output file keeps its content. Nothing the
command started outlives it: the workers of its process pools and the notebooks' kernels (and
their children) are stopped on the way out.
A design that fails still prints its record (``--json``: ``"success": false`` and nulls), then
exits with status 1. Progress bars are drawn on a terminal only; elsewhere long commands report
one line per step.

Commands: ``paper-route``, ``design``, ``sweep``, ``simulate``, ``onboard-c``, ``tables``, ``run``.

The package:

* :mod:`~gyroblock.cli.app`: the parser, the command registry (:data:`COMMANDS`,
  :func:`subcommand`, :func:`arg`), :func:`main`, its error handling and exit codes;
* :mod:`~gyroblock.cli.records`: the results as JSON records and as text (:func:`design_record`,
  :data:`DESIGN_FIELDS`, :func:`paper_route_record`, :func:`simulation_record`);
* :mod:`~gyroblock.cli.design_commands`: ``paper-route``, ``design``, ``sweep``, ``simulate``;
* :mod:`~gyroblock.cli.onboard_commands`: ``onboard-c`` (the onboard computer's code);
* :mod:`~gyroblock.cli.output_commands`: ``tables``, ``run``;
* :mod:`~gyroblock.cli.recommend_commands`: ``recommend``.

Importing the package registers every command, in the order above (that of ``--help``).
"""

from __future__ import annotations

# importing design_commands, onboard_commands, then output_commands registers their commands in that order (--help's)
from .app import (
    COMMANDS,
    EXIT_BROKEN_PIPE,
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    PROG,
    Command,
    arg,
    build_parser,
    main,
    subcommand,
)
from .design_commands import cmd_design, cmd_paper_route, cmd_simulate, cmd_sweep
from .onboard_commands import cmd_onboard_c  # registers onboard-c (before the output commands in --help)
from .output_commands import TABLES_NOTEBOOK, cmd_run, cmd_tables
from .recommend_commands import cmd_recommend
from .records import DESIGN_FIELDS, design_record, paper_route_record, simulation_record

__all__ = [
    "COMMANDS", "DESIGN_FIELDS", "EXIT_BROKEN_PIPE", "EXIT_FAILURE", "EXIT_INTERRUPTED", "EXIT_USAGE", "PROG",
    "TABLES_NOTEBOOK", "Command", "arg", "build_parser", "cmd_design", "cmd_onboard_c", "cmd_paper_route", "cmd_recommend", "cmd_run",
    "cmd_simulate",
    "cmd_sweep", "cmd_tables", "design_record", "main", "paper_route_record", "simulation_record", "subcommand",
]
