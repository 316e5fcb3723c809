"""Reports: what the package's results become for a report.

* :mod:`~gyroblock.reports.schema` — the columns of the export tables, with units and types, and
  the excerpts (:class:`~gyroblock.reports.schema.Excerpt`) their LaTeX/Markdown versions show;
* :mod:`~gyroblock.reports.tables` — the orientation table over theta^2_1 and the export of both
  tables; :mod:`~gyroblock.reports.named_designs` — the named designs' table;
  :mod:`~gyroblock.reports.table_rows` — the columns a row of either shares (its simulation);
* :mod:`~gyroblock.reports.table_io` — the facade of the table files, re-exporting the public
  names of the four modules below;
* :mod:`~gyroblock.reports.commit` — atomic file commits (a folder's lock and journal, recovery
  of an interrupted commit) and the checks of an output folder;
* :mod:`~gyroblock.reports.cells` — one value as text (report cells, complex lists);
* :mod:`~gyroblock.reports.writers` — CSV, JSON, LaTeX and Markdown writers (pandas where it
  writes what is needed), every file of a table as one commit;
* :mod:`~gyroblock.reports.readers` — readers that check a file against its metadata;
* :mod:`~gyroblock.reports.figures` and :mod:`~gyroblock.reports.robustness_figures` — matplotlib
  figures (imported on demand: matplotlib is heavy);
* :mod:`~gyroblock.reports.audit` — every printed number of the paper beside the project's, one
  function per section, and which reading of a gyro gives the printed 3.3 %; its rows are built
  by :mod:`~gyroblock.reports.audit_orientation` (the printed orientation numbers) and
  :mod:`~gyroblock.reports.audit_simulation` (the Section 3 claims), each compared by the checks
  of :mod:`~gyroblock.reports.audit_checks`.
"""
