"""Exceptions raised by inscomp.

Every error inscomp raises about its input subclasses :class:`ValueError`, so that callers
can catch a single type, and carries the place it found the problem (file, column, row,
time) and the text the user gave as attributes as well as in its message. The command-line
interface turns these errors into a one-line message and exit code 2.

:func:`about_file` is the one place where a file's name is put into the errors raised while
it is read, and where the low-level errors a damaged file provokes (undecodable bytes, a
truncated compressed stream, a parser's own exception) become an :class:`InputError` that
says what the user gave and what was expected, never the library's internals.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

__all__ = ["InscompError", "InputError", "ConfigError", "about_file", "shown"]


class InscompError(ValueError):
    """Base class of all errors inscomp raises about what it was given.

    Attributes
    ----------
    path : str or None
        The file the error is about, as the user spelled it, where there is one.
    """

    path: str | None = None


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
    path : str or None
        The file, as the user gave it.
    text : str or None
        The offending text or value as the user gave it, where there is one.
    """

    def __init__(self, message: str, *, column: str | None = None, row: int | None = None,
                 time: float | None = None, path: str | Path | None = None,
                 text: str | None = None):
        super().__init__(message)
        self.column = column
        self.row = row
        self.time = time
        self.path = None if path is None else str(path)
        self.text = text


class ConfigError(InscompError):
    """A parameter, scenario file or calibration file that is not valid."""

    def __init__(self, message: str, *, path: str | Path | None = None):
        super().__init__(message)
        self.path = None if path is None else str(path)


def shown(value, limit: int = 60) -> str:
    """``value`` as a user can read it in a message: text quoted, bytes decoded with
    escapes for what is not printable, numpy scalars as plain numbers, long text cut."""
    try:
        import numpy as np

        if isinstance(value, np.generic):
            value = value.item()
    except ImportError:  # pragma: no cover - numpy is a dependency
        pass
    if isinstance(value, (bytes, bytearray)):
        raw = bytes(value)[:limit]
        try:
            value = raw.decode("utf-8") + ("..." if len(value) > limit else "")
        except UnicodeDecodeError:
            return repr(raw)[1:] + ("..." if len(value) > limit else "")
    if isinstance(value, str):
        if len(value) > limit:
            value = value[:limit] + "..."
        if value.isprintable():
            return repr(value)
        return "'" + value.encode("unicode_escape").decode("ascii").replace("'", "\\'") + "'"
    return str(value)


def _name(exc: InscompError, path: str) -> None:
    """Put ``path`` in front of ``exc``'s message, once."""
    if exc.path is None:
        exc.path = path
    message = str(exc.args[0]) if exc.args else ""
    if not message.startswith(exc.path):
        exc.args = (f"{exc.path}: {message}",) + tuple(exc.args[1:])


@contextmanager
def about_file(path, what: str = "a readable file"):
    """Name ``path`` in every inscomp error raised inside the block, and turn the errors a
    damaged or unreadable file provokes into an :class:`InputError` that names the file.

    Parameters
    ----------
    path : str or Path
        The file, as the user gave it.
    what : str
        What the file was expected to be, for the message (``"a CSV or Parquet table"``).

    Raises
    ------
    InputError
        For an :class:`InscompError` raised inside (with the file named), and for the
        low-level errors of a damaged file: undecodable text, a truncated or corrupt
        compressed stream, an error of the pyarrow or pandas parsers, a missing or
        unreadable file.
    """
    import gzip
    import zlib

    path = str(path)
    low_level: tuple = (UnicodeDecodeError, EOFError, gzip.BadGzipFile, zlib.error)
    try:
        import pyarrow as pa

        low_level += (pa.ArrowException,)
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        pass
    try:
        yield
    except InscompError as exc:
        _name(exc, path)
        raise
    except FileNotFoundError:
        raise InputError(f"{path}: no such file", path=path) from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; expected {what}", path=path) from None
    except PermissionError:
        raise InputError(f"{path}: permission denied", path=path) from None
    except low_level as exc:
        raise InputError(f"{path}: expected {what}, got {_low_level_text(exc)}",
                         path=path) from None


def _low_level_text(exc: BaseException) -> str:
    """A short, internal-free description of what a low-level reader error means."""
    import gzip
    import zlib

    if isinstance(exc, UnicodeDecodeError):
        return f"bytes that are not UTF-8 text at byte {exc.start}"
    if isinstance(exc, EOFError):
        return "a compressed stream that ends early (truncated file)"
    if isinstance(exc, (gzip.BadGzipFile, zlib.error)):
        return "a damaged compressed stream"
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return f"a file its reader refuses ({text})"
