"""The key of one log's work: what decides that an earlier output can stand.

``key = SHA-256(settings digest, then the SHA-256 of the content of every file the command
reads for this log)``. The settings digest covers the command, every option that applies to
the log (a file option by its content, not its name), the batch's output format and report
choice, the inscomp version and the digest of inscomp's own files (:func:`code_sha256`);
renaming or moving a log keeps its key, editing one byte of it or of its GNSS file or
calibration changes it.
"""

from __future__ import annotations

import hashlib
import json
import os

__all__ = ["KEY_VERSION", "code_sha256", "file_sha256", "settings_digest", "task_key",
           "file_values"]

#: Changed whenever the recipe below changes, so that no earlier key can match by accident.
KEY_VERSION = "inscomp-batch-key-1"


def code_sha256() -> str:
    """The SHA-256 of inscomp's own files (its modules, sensor profiles and scenarios: every
    file of the installed package but compiled caches), once per process: a change of the
    program that may change its outputs (a default, a fix) changes every key, so that
    ``--resume`` redoes what an earlier program wrote; the version number alone stays the
    same across such changes while the package is in development."""
    global _CODE
    if _CODE is None:
        from pathlib import Path

        import inscomp

        root = Path(inscomp.__file__).parent
        h = hashlib.sha256()
        for f in sorted(p for p in root.rglob("*")
                        if p.is_file() and "__pycache__" not in p.parts
                        and p.suffix not in (".pyc", ".nbi", ".nbc")):
            h.update(f.relative_to(root).as_posix().encode() + b"\0")
            h.update(hashlib.sha256(f.read_bytes()).digest())
        _CODE = h.hexdigest()
    return _CODE


_CODE: str | None = None


def file_sha256(path) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def settings_digest(settings: dict) -> str:
    """The SHA-256 of the settings as canonical JSON (sorted keys, paths as text)."""
    text = json.dumps(settings, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(f"{KEY_VERSION}\n{text}".encode()).hexdigest()


def file_values(params: dict) -> dict[str, str]:
    """``{"name" or "name[i]": path}`` for every parameter value naming an existing file:
    the files a command reads (the rule :func:`inscomp.outputs.writes` uses for inputs)."""
    found = {}
    for name, value in params.items():
        values = value if isinstance(value, (list, tuple)) else [value]
        for i, v in enumerate(values):
            if isinstance(v, (str, os.PathLike)) and str(v) and os.path.isfile(v):
                found[name if len(values) == 1 else f"{name}[{i}]"] = os.fspath(v)
    return found


def task_key(digest: str, files: dict[str, str]) -> str:
    """The key of one log: the settings digest and the content of each file, by parameter.

    Raises
    ------
    OSError
        A file that cannot be read.
    """
    h = hashlib.sha256(digest.encode())
    for name in sorted(files):
        h.update(f"\n{name}={file_sha256(files[name])}".encode())
    return h.hexdigest()
