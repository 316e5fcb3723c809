"""Writing and reading the export tables: the one place that names every table file function.

A facade over four modules, one concept each, that re-exports their public names (callers,
notebooks and tests use ``table_io.write_table``, ``table_io.read_json_table``, ...):

* :mod:`gyroblock.reports.commit` — atomic file commits: a folder's lock and journal, the
  recovery of an interrupted commit, :func:`atomic_write_texts` / :func:`atomic_write`, and the
  checks of an output folder (:func:`check_folder_path`, :func:`check_writable`). Its docstring
  describes the protocol.
* :mod:`gyroblock.reports.cells` — one value as text: :func:`format_cell` for the LaTeX and
  Markdown excerpts, complex lists as ``re+imj;...`` (:func:`format_complex_list`,
  :func:`parse_complex_list`).
* :mod:`gyroblock.reports.writers` — CSV, JSON (with metadata), LaTeX and Markdown:
  :func:`render_table` in memory, :func:`write_table` as one commit.
* :mod:`gyroblock.reports.readers` — :func:`read_json_table` and :func:`read_csv_table`: the same
  numbers back, each file checked against its metadata (:class:`TableFormatError` otherwise).
"""

from __future__ import annotations

from .cells import format_cell, format_complex_list, parse_complex_list
from .commit import (
    JOURNAL_NAME,
    JOURNAL_VERSION,
    LOCK_NAME,
    STALE_TEMPORARY_S,
    CommitError,
    UnusableFolderError,
    atomic_write,
    atomic_write_text,
    atomic_write_texts,
    check_folder_path,
    check_writable,
    folder_lock,
    recover_commit,
    remove_stale_temporaries,
)
from .readers import TableFormatError, read_csv_table, read_json_table, read_table
from .writers import (
    FORMATS,
    JSON_INFINITIES,
    JSON_SCHEMA_VERSION,
    KINDS,
    LATEX_PACKAGES,
    LONGTABLE_ROWS,
    NOTES_IN_FLOAT_CHARS,
    check_formats,
    excerpt_frames,
    iso_date,
    render_table,
    table_files,
    table_metadata,
    to_csv_text,
    to_json_text,
    to_latex_text,
    to_markdown_text,
    versions,
    write_table,
)

__all__ = [
    "FORMATS", "JOURNAL_NAME", "JOURNAL_VERSION", "JSON_INFINITIES", "JSON_SCHEMA_VERSION", "KINDS", "LATEX_PACKAGES",
    "LOCK_NAME", "LONGTABLE_ROWS", "NOTES_IN_FLOAT_CHARS", "STALE_TEMPORARY_S",
    "CommitError", "TableFormatError", "UnusableFolderError", "atomic_write", "atomic_write_text", "atomic_write_texts",
    "check_folder_path", "check_formats", "check_writable", "excerpt_frames", "folder_lock",
    "format_cell", "format_complex_list", "iso_date", "parse_complex_list", "read_csv_table", "read_json_table",
    "read_table", "recover_commit", "remove_stale_temporaries", "render_table", "table_files", "table_metadata",
    "to_csv_text", "to_json_text", "to_latex_text", "to_markdown_text", "versions", "write_table",
]
