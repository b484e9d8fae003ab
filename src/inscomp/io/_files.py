"""Files at the edge: the one ``.gz``-aware opener, the suffix helpers, and the errors of
reading a file turned into one :class:`~inscomp.errors.InputError` that names it.

Every reader of :mod:`inscomp.io` opens its file through :func:`open_text`,
:func:`open_binary` or :func:`read_bytes` (a name ending in ``.gz`` is decompressed on the
fly) and reads inside :func:`reading`, so that a missing, unreadable, truncated or damaged
file is one error naming the file and saying what was expected, never a traceback.
"""

from __future__ import annotations

import gzip
import os
import zlib
from contextlib import contextmanager
from pathlib import Path

from inscomp.errors import InputError, InscompError, _low_level_text, about_file

__all__ = ["PARQUET_SUFFIXES", "is_gz", "is_parquet", "plain_name", "open_text", "open_binary",
           "read_bytes", "reading", "parser_message"]

#: File suffixes of Parquet tables.
PARQUET_SUFFIXES = (".parquet", ".pq")


def is_gz(path) -> bool:
    """Whether the file name ends in ``.gz`` (any case): the file is gzip-compressed."""
    return Path(path).name.lower().endswith(".gz")


def is_parquet(path) -> bool:
    """Whether the file name ends in ``.parquet`` or ``.pq`` (any case)."""
    return Path(path).suffix.lower() in PARQUET_SUFFIXES


def plain_name(path) -> str:
    """The file name in lower case without a final ``.gz``: ``"log.nmea"`` for
    ``Log.NMEA.gz``, for recognising a format by its suffix."""
    name = Path(path).name.lower()
    return name[:-3] if name.endswith(".gz") else name


def open_text(path):
    """Open a text file (plain or ``.gz``) for reading, as UTF-8.

    A byte-order mark at the start is dropped (it is not part of the first field); bytes
    that are not UTF-8 read as U+FFFD; line ends are left as they are (``newline=""``, as
    :mod:`csv` and pandas want them).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    text file object
    """
    if is_gz(path):
        return gzip.open(path, "rt", encoding="utf-8-sig", errors="replace", newline="")
    return open(path, encoding="utf-8-sig", errors="replace", newline="")


def open_binary(path):
    """Open a file (plain or ``.gz``, decompressed) for reading bytes.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    binary file object
    """
    return gzip.open(path, "rb") if is_gz(path) else open(path, "rb")


def read_bytes(path) -> bytes:
    """All the bytes of a file (plain or ``.gz``, decompressed).

    A damaged ``.gz`` raises the low-level error; read inside :func:`reading` to have it as
    one :class:`~inscomp.errors.InputError` naming the file.
    """
    with open_binary(path) as fh:
        return fh.read()


def _check_not_a_pipe(path) -> None:
    """Refuse a pipe, a FIFO, a socket or a device (``<(cat log.csv)``, ``/dev/stdin``) before
    it is opened: every reader reads a file more than once (its layout or format, then its
    rows), so a pipe gave a misleading error on the second read ("an empty file", "no
    header", columns ``col1 ...``), and opening a FIFO with no writer hung. A path that
    cannot be examined is left to the reader's own error."""
    import stat

    try:
        mode = os.stat(path).st_mode
    except (OSError, TypeError, ValueError):
        return
    kinds = ((stat.S_ISFIFO, "a pipe or FIFO"), (stat.S_ISSOCK, "a socket"),
             (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))
    for test, kind in kinds:
        if test(mode):
            raise InputError(f"expected a file, got {kind}: inscomp reads its input files "
                             "more than once (their layout, then their rows); save the data "
                             "to a file first (live data: inscomp stream)")


@contextmanager
def reading(path, what: str = "a readable file"):
    """Read ``path`` inside this block: its errors become one :class:`InputError` naming it.

    :func:`~inscomp.errors.about_file` (the file named in every inscomp error), and the rest
    of the operating system's and the parsers' errors: a truncated or corrupt ``.gz``,
    undecodable text, an error of the pandas, pyarrow or csv parsers, a file that does not
    fit in memory. Blocks may nest; the innermost one words the message.

    Parameters
    ----------
    path : str or Path
        The file, as the user gave it.
    what : str
        What the file was expected to be, for the message (``"a CSV or Parquet table"``).

    Raises
    ------
    InputError
        Naming the file, for any of the errors above.
    """
    with about_file(path, what):
        _check_not_a_pipe(path)
        try:
            yield
        except (InscompError, FileNotFoundError, IsADirectoryError, PermissionError):
            raise
        except (EOFError, gzip.BadGzipFile, zlib.error, UnicodeDecodeError) as exc:
            # errors.about_file's words for a damaged file, after the words users know
            raise InputError(f"cannot read the file: expected {what}, got "
                             f"{_low_level_text(exc)}") from None
        except OSError as exc:
            raise InputError(f"cannot read the file ({exc.strerror or exc})") from None
        except MemoryError:
            raise InputError("cannot read the file: it does not fit in memory") from None
        except Exception as exc:
            module = type(exc).__module__ or ""
            if module.startswith(("pandas", "pyarrow", "csv", "_csv")):
                raise InputError(f"expected {what}, got a file its reader refuses "
                                 f"({parser_message(exc)})") from None
            raise


def parser_message(exc: BaseException) -> str:
    """A parser's complaint for a message: its first line, without the parser's internals,
    at most 200 characters."""
    text = str(exc).strip()
    text = text.splitlines()[0] if text else type(exc).__name__
    text = text.replace("Error tokenizing data. C error: ", "")
    return text[:200] + ("..." if len(text) > 200 else "")
