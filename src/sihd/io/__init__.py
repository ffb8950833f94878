"""Reading tables of signals and writing outputs atomically.

Input formats
-------------
- CSV with one header row (comma separated, ``#`` comment lines and blank
  lines ignored, optional UTF-8 byte-order mark); ``"-"`` reads standard input.
  Empty cells and the texts of :data:`MISSING` (``NA``, ``NaN``...) are
  missing values (NaN); pandas' unnamed index column (an empty first header
  cell) is left out. Parsed by pyarrow when it is installed, else (and for
  the files pyarrow leaves, see :func:`read_table`) by a reader in Python
  with the same results and messages.
- NumPy ``.npz`` archives (one array per column).
- MATLAB ``.mat`` files read with :func:`scipy.io.loadmat`; vectors stored as
  (n, 1) or (1, n) matrices are squeezed to shape (n,).
- Parquet (``.parquet``), with pyarrow; nulls are NaN, timestamps seconds
  after the first one.

:func:`sampling_steps` says whether timestamps are regular sampling: every
step within :data:`REGULAR_RTOL` (1e-3, relative) of the median step.

Every problem in an input file raises :class:`sihd.errors.InputError` whose
message names the file and, for CSV, the line and column at fault. Inputs are
only ever opened for reading.

Outputs
-------
CSV numbers are written in the shortest form that reads back to the same
double, so a table read back is bit for bit the one written.
:func:`atomic_open`, :func:`atomic_write_bytes`, :func:`atomic_write_text`
and :func:`write_table` write into a temporary file in the destination
directory, flush and ``fsync`` it, then move it under the final name in one
step. An existing file is never replaced unless ``force=True``
(:class:`sihd.errors.OutputExistsError` otherwise). If anything fails,
including ``KeyboardInterrupt``, the temporary file is removed and nothing
appears under the final name.

A command that writes a directory of outputs does so through
:func:`output_directory`: the directory is built beside its final name and
renamed in one step; a non-empty directory is refused unless ``force``, and
``force`` replaces only the output of an earlier run of the same command.
Every JSON file is written under one rule, :func:`json_ready` (strict JSON:
non-finite numbers become ``null``).

Modules
-------
The code is in private modules by topic, and every public name is imported
here: :mod:`._readers` (:func:`read_table`, :func:`check_vectors`),
:mod:`._writer` (:func:`write_table`, its CSV blocks formatted on several
cores), :mod:`._atomic` (atomic writes, :func:`interrupts_deferred` and :func:`interrupts_recorded`),
:mod:`._json` (the JSON rule), :mod:`._outdir` (the output-directory policy),
:mod:`._sampling` (:func:`sampling_steps`) and :mod:`._formats` (formats by
file name, pyarrow imported on first use).
"""

from ._atomic import (atomic_open, atomic_write_bytes, atomic_write_text, check_new_file, interrupts_deferred,
                      interrupts_recorded)
from ._formats import check_writable_format, table_format
from ._json import json_ready, json_text, write_json
from ._outdir import check_docs_page, check_output_directory, files_of_a_run, output_directory
from ._readers import MISSING, check_vectors, read_table
from ._sampling import REGULAR_RTOL, sampling_steps
from ._writer import write_table

__all__ = [
    "read_table",
    "check_vectors",
    "check_writable_format",
    "sampling_steps",
    "REGULAR_RTOL",
    "MISSING",
    "write_table",
    "files_of_a_run",
    "check_new_file",
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "table_format",
    "interrupts_deferred",
    "interrupts_recorded",
    "json_ready",
    "json_text",
    "write_json",
    "check_docs_page",
    "check_output_directory",
    "output_directory",
]
