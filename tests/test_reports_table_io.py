"""Tests of gyroblock.reports.table_io, the facade over the table file modules.

The modules themselves are tested in tests/test_reports_commit.py (atomic commits),
tests/test_reports_cells.py (cells as text), tests/test_reports_writers.py (the four formats) and
tests/test_reports_readers.py (reading back, refusing damaged files).
"""

from __future__ import annotations

import pandas as pd

from gyroblock.reports import cells, commit, readers, table_io, writers
from tests.table_samples import DATE, sample_table

#: the public names of table_io before it was split into the modules above (callers use them all)
PUBLIC = [
    "FORMATS", "JOURNAL_NAME", "JOURNAL_VERSION", "JSON_INFINITIES", "JSON_SCHEMA_VERSION", "KINDS", "LATEX_PACKAGES",
    "LOCK_NAME", "LONGTABLE_ROWS", "NOTES_IN_FLOAT_CHARS", "STALE_TEMPORARY_S",
    "CommitError", "TableFormatError", "UnusableFolderError", "atomic_write", "atomic_write_text", "atomic_write_texts",
    "check_folder_path", "check_formats", "check_writable", "excerpt_frames", "folder_lock",
    "format_cell", "format_complex_list", "iso_date", "parse_complex_list", "read_csv_table", "read_json_table",
    "read_table", "recover_commit", "remove_stale_temporaries", "render_table", "table_files", "table_metadata",
    "to_csv_text", "to_json_text", "to_latex_text", "to_markdown_text", "versions", "write_table",
]


def test_the_facade_keeps_every_public_name():
    assert table_io.__all__ == PUBLIC


def test_each_name_is_its_module_s_own_object():
    """One definition per name: the facade re-exports, so a monkeypatch of the home module is what the code sees."""
    homes = (cells, commit, writers, readers)
    for name in PUBLIC:
        owners = [m for m in homes if name in m.__all__]
        assert len(owners) == 1, (name, owners)
        assert getattr(table_io, name) is getattr(owners[0], name), name
    assert sorted(n for m in homes for n in m.__all__ if n in PUBLIC) == sorted(PUBLIC)


def test_a_round_trip_through_the_facade(tmp_path):
    table = sample_table()
    files = table_io.write_table(table, tmp_path, "t", date=DATE)
    assert set(files) == set(table_io.FORMATS)
    for fmt in ("json", "csv"):
        pd.testing.assert_frame_equal(table_io.read_table(files[fmt]), table)
    assert table_io.recover_commit(tmp_path) is None
