"""Result writing shared by every stage: atomic output folders, summary.json, provenance,
self-describing NetCDF (CF-1.10) and CSV files (a unit in every column name).

A stage writes everything into a temporary sibling folder, which is renamed onto the
requested output folder only when complete, so an interrupted run never leaves a folder
that looks finished. Its ``.complete`` marker names the command and records the SHA-256
of every file of the result, so a later reader can tell whether a file was changed,
truncated or removed since (:func:`result_changes`). An output folder is replaced only
when it is a finished result of the same command, and then only the files that result
wrote; a folder of other files is refused (or, with ``force``, written into beside its
other files, never over one of them); another command's result is refused also with
``force``. So ``-o`` never deletes or overwrites a file it did not write.
``summary.json`` always carries a ``provenance`` block.

The package's modules, each re-exported here: :mod:`~spreadsim.results.folders` (the folder
transactions, markers and hashes), :mod:`~spreadsim.results.summary` (``summary.json``),
:mod:`~spreadsim.results.provenance` (the ``provenance`` block, the command line) and
:mod:`~spreadsim.results.writers` (NetCDF and CSV).
"""

from __future__ import annotations

from .folders import (
    COMPLETE_MARKER,
    RESULT_SUMMARY,
    atomic_output_dir,
    check_output_folder,
    check_results_finite,
    clean_stale_partials,
    folder_lock,
    is_complete,
    marker_command,
    name_list,
    recorded_files,
    remove_tree,
    result_changes,
    write_marker,
)
from .provenance import command_line, provenance, set_command_line
from .summary import mark_result, read_summary, to_jsonable, write_summary
from .writers import CF_CONVENTIONS, CSV_INDEX_COLUMNS, CSV_UNITS, csv_column, csv_column_unit, write_csv, write_netcdf

__all__ = [
    "atomic_output_dir",
    "check_output_folder",
    "folder_lock",
    "marker_command",
    "write_marker",
    "is_complete",
    "name_list",
    "recorded_files",
    "result_changes",
    "provenance",
    "write_summary",
    "read_summary",
    "mark_result",
    "remove_tree",
    "to_jsonable",
    "CF_CONVENTIONS",
    "CSV_UNITS",
    "CSV_INDEX_COLUMNS",
    "set_command_line",
    "command_line",
    "write_netcdf",
    "csv_column",
    "csv_column_unit",
    "write_csv",
    "COMPLETE_MARKER",
    "RESULT_SUMMARY",
    "check_results_finite",
    "clean_stale_partials",
]
