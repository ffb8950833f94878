"""Exceptions that the command line maps to exit codes."""


class InputError(ValueError):
    """A malformed input file or argument (exit code 2).

    The message names the file, and where it applies the row and column.
    """


class OutputExistsError(FileExistsError):
    """An output exists and ``--force`` was not given (exit code 2)."""
