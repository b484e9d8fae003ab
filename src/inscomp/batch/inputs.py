"""The logs of a batch: files, globs and list files expanded, one output name each, and the
files found beside each log by a pattern (the GNSS file of an IMU log, say).

Only the standard library is used here; nothing is read but names and list files.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from inscomp.errors import ConfigError, InputError

__all__ = ["LIST_PREFIX", "RESERVED_NAMES", "expand_inputs", "output_names", "find_beside"]

#: An input ``@FILE`` names a list file: one path (or glob) per line, ``#`` starts a comment,
#: relative paths are relative to the list file's folder.
LIST_PREFIX = "@"

#: Names a log's outputs may not take: the batch's own files in the output folder.
RESERVED_NAMES = frozenset({"summary", "index", "reports"})


def _glob(pattern: str, where: str) -> list[str]:
    matches = sorted(p for p in glob.glob(pattern, recursive=True) if not os.path.isdir(p))
    if not matches:
        raise ConfigError(f"{pattern}: matches no file ({where}); expected files, globs or "
                          f"@LIST files")
    return matches


def _read_list(item: str) -> list[str]:
    path = item[len(LIST_PREFIX):]
    if not path:
        raise ConfigError("Expected @LIST with the name of a list file after '@', got '@'")
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such list file (given as {item})", path=path) from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; expected a list file, one path per line",
                         path=path) from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: expected a list file of UTF-8 text, one path per line, got "
                         f"binary data", path=path) from None
    base = os.path.dirname(path)
    out = []
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        full = line if os.path.isabs(line) else os.path.normpath(os.path.join(base, line))
        if glob.has_magic(full):
            out.extend(_glob(full, f"line {lineno} of {path}"))
        else:
            out.append(full)
    return out


def expand_inputs(items: Sequence[str]) -> list[str]:
    """The logs named by ``items``, in order, each real file once.

    Parameters
    ----------
    items : sequence of str
        Paths, globs (expanded here, ``**`` included, sorted; for patterns the shell did
        not expand) and ``@LIST`` list files (see :data:`LIST_PREFIX`).

    Returns
    -------
    list of str
        The paths as given (joined to the list file's folder for list entries). A path
        that does not exist is kept: its log fails alone, with the reason in the summary.
        Two names of one file (links, ``./a`` and ``a``) count once.

    Raises
    ------
    ConfigError
        A glob that matches no file, a folder given as a log, no input at all.
    InputError
        A list file that cannot be read.
    """
    paths: list[str] = []
    for item in items:
        item = str(item)
        if item.startswith(LIST_PREFIX):
            paths.extend(_read_list(item))
        elif glob.has_magic(item) and not os.path.exists(item):
            paths.extend(_glob(item, "given on the command line"))
        else:
            paths.append(item)
    seen, out = set(), []
    for p in paths:
        if os.path.isdir(p):
            raise ConfigError(f"{p}: is a folder; expected log files, globs (such as "
                              f"'{os.path.join(p, '*.csv')}') or @LIST files")
        key = os.path.realpath(p) if os.path.exists(p) else os.path.normpath(p)
        if key not in seen:
            seen.add(key)
            out.append(p)
    if not out:
        raise ConfigError("Expected at least one input log, got none")
    return out


def _stem(path: str) -> str:
    name = os.path.basename(path)
    if name.lower().endswith(".gz"):
        name = name[:-3]
    stem, dot, _ext = name.rpartition(".")
    return stem if dot and stem else name


def _parts(path: str) -> list[str]:
    """The folder names above ``path``, nearest first (absolute, links not resolved)."""
    parent = Path(os.path.abspath(path)).parent
    return [p.name for p in [parent, *parent.parents] if p.name]


def _bad(name: str) -> bool:
    return name.lower() in RESERVED_NAMES or name.startswith(".") or not name


def output_names(paths: Iterable[str]) -> list[str]:
    """One output name per log: its file name without the extension (and ``.gz``).

    Logs whose names collide (``agv01/day.csv`` and ``agv02/day.csv``), or that would take
    a name of the batch's own files (:data:`RESERVED_NAMES`) or a hidden name, are named
    by their folders too, nearest first, joined by ``__`` (``agv01__day``), as many as it
    takes to tell them apart.

    Raises
    ------
    ConfigError
        When no number of folder names tells two logs apart.
    """
    paths = list(paths)
    stems = [_stem(p) for p in paths]
    parts = [_parts(p) for p in paths]
    depth = [0] * len(paths)
    names = list(stems)
    for _ in range(max((len(p) for p in parts), default=0) + 1):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n.lower(), []).append(i)
        clash = [i for g in groups.values() if len(g) > 1 for i in g]
        clash += [i for i, n in enumerate(names) if _bad(n) and i not in clash]
        if not clash:
            return names
        for i in clash:
            if depth[i] < len(parts[i]):
                depth[i] += 1
            names[i] = "__".join([*reversed(parts[i][:depth[i]]), stems[i]])
    groups = {}
    for i, n in enumerate(names):
        groups.setdefault(n.lower(), []).append(i)
    clash = next((g for g in groups.values() if len(g) > 1), None)
    if clash is not None:
        raise ConfigError(f"{paths[clash[0]]} and {paths[clash[1]]}: two inputs that no folder "
                          f"name tells apart; give each log once")
    bad = next(i for i, n in enumerate(names) if _bad(n))
    raise ConfigError(f"{paths[bad]}: its name {names[bad]!r} is taken by the batch's own files; "
                      f"rename the log")


def find_beside(path: str, pattern: str, what: str) -> str:
    """The one file matching ``pattern`` beside the log ``path``.

    Parameters
    ----------
    path : str
        The log.
    pattern : str
        A file name or glob, relative to the log's folder unless absolute, in which
        ``{stem}`` is the log's name without extension, ``{name}`` its file name and
        ``{parent}`` the name of its folder (``{stem}.pos``, ``gnss_*.pos``,
        ``../gnss/{stem}.nmea``).
    what : str
        What is looked for, for the message (``"--gnss"``).

    Raises
    ------
    InputError
        When no file or more than one file matches (the log then fails alone).
    ConfigError
        A pattern with an unknown ``{field}``.
    """
    fields = {"stem": _stem(path), "name": os.path.basename(path),
              "parent": Path(os.path.abspath(path)).parent.name}
    try:
        rel = pattern.format(**fields)
    except (KeyError, IndexError, ValueError) as exc:
        raise ConfigError(f"Expected a pattern for {what} with the fields {{stem}}, {{name}} "
                          f"and {{parent}} only, got {pattern!r} ({exc})") from None
    full = rel if os.path.isabs(rel) else os.path.join(os.path.dirname(path), rel)
    if glob.has_magic(full):
        matches = sorted(p for p in glob.glob(full) if not os.path.isdir(p))
    else:
        matches = [full] if os.path.isfile(full) else []
    if len(matches) != 1:
        found = "no file" if not matches else f"{len(matches)} files ({', '.join(matches[:3])})"
        raise InputError(f"{path}: expected one file for {what} at {full}, found {found}",
                         path=path)
    return matches[0]
