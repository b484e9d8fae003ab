"""Exceptions raised by inscomp.

Every error inscomp raises about its input subclasses :class:`ValueError`, so that callers
can catch a single type, and carries the place it found the problem (column, row, time) as
attributes as well as in its message. The command-line interface turns these errors into a
one-line message and exit code 2.
"""

from __future__ import annotations

__all__ = ["InscompError", "InputError", "ConfigError"]


class InscompError(ValueError):
    """Base class of all errors inscomp raises about what it was given."""


class InputError(InscompError):
    """Input data that cannot be used as they are.

    Attributes
    ----------
    column : str or None
        Name of the offending column, as the user's file spells it.
    row : int or None
        Where the first offending value is: the 1-based line of the file when the data came
        from a text file, otherwise the 0-based index into the array.
    time : float or None
        Time stamp [s] of the first offending sample, where known.
    """

    def __init__(self, message: str, *, column: str | None = None, row: int | None = None,
                 time: float | None = None):
        super().__init__(message)
        self.column = column
        self.row = row
        self.time = time


class ConfigError(InscompError):
    """A parameter, scenario file or calibration file that is not valid."""
