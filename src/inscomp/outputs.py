"""Writing outputs without ever destroying what the user gave: one place for every command.

Three rules, each enforced here and nowhere else:

1. **An output never resolves to an input.** :func:`check_outputs` compares every output
   path with every input path after resolving symbolic links (and, where both exist, by
   device and inode, so hard links count too); an output folder may not contain an input.
   Two outputs of one run may not be the same path either.
2. **Files are written atomically.** :func:`atomic_path` yields a temporary name in the
   target's folder; the target is replaced by a rename only once the writer has finished,
   so a failed or killed run leaves the previous file (or none) under the target name.
3. **inscomp writes only into folders it made, and of the same kind.** A folder output
   (``--report DIR``, the demo, a simulated data set, a batch) is created new, or must be a
   folder that inscomp made of the same kind (:data:`KINDS`): one holding the manifest
   :data:`MANIFEST` with the list of the files it wrote and its kind, and no other files.
   Anything else -- an existing file, a user's folder, a folder of inscomp's in which the
   user left files of their own, a simulated data set (the input of later runs) where a
   report is to go -- is refused with a clear error; nothing is deleted.
   :func:`output_folder` assembles the folder under a temporary name and renames it into
   place when complete.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

from inscomp.errors import InputError, InscompError

__all__ = ["MANIFEST", "KINDS", "check_outputs", "check_output_path", "atomic_path",
           "output_folder", "all_or_nothing", "is_inscomp_folder", "writes"]

#: The file that marks a folder as made by inscomp; it lists the files inscomp wrote there.
MANIFEST = ".inscomp-manifest.json"

#: The kinds of folder inscomp writes, by what their manifest's ``kind`` says: a folder of one
#: kind is never replaced by one of another (a report never replaces a simulated data set,
#: whose files later runs read).
KINDS = ("report", "data set", "batch")

# outputs waiting for the end of an ``all_or_nothing`` block, and whether a staging folder
# is being written (whose files need no deferral: the folder's rename protects them)
_PENDING: ContextVar[list | None] = ContextVar("inscomp_pending_outputs", default=None)
_STAGING: ContextVar[bool] = ContextVar("inscomp_staging_folder", default=False)
#: The drafts (``.part`` files and folders) a command has made and not yet removed or put in
#: place: :func:`tracking_drafts` (the command line's boundary) removes what is left of them
#: however the command ended, so that a stop in a window no ``finally`` covers (between a
#: draft's creation and its writer's cleanup being in place) leaves nothing behind.
_DRAFTS: ContextVar[set | None] = ContextVar("inscomp_live_drafts", default=None)


def _new_draft(parent: Path, name: str, *, folder: bool) -> Path:
    """Make a draft ``.NAME.XXXXXXXX.part`` (a file, or a folder with ``folder``) in
    ``parent``, registered (:func:`tracking_drafts`) before it exists: a stop anywhere in
    between leaves at most a name registered and no file, where ``tempfile.mkstemp`` would
    return a file not yet known to anyone (a signal goes to any thread of the process, so
    no mask of this one closes that window). Raises ``OSError`` as ``mkstemp`` does."""
    import secrets

    for _ in range(100):
        tmp = parent / f".{name}.{secrets.token_hex(4)}.part"
        _made(tmp)
        try:
            if folder:
                os.mkdir(tmp, 0o700)
            else:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        except FileExistsError:
            _gone(tmp)
            continue
        except BaseException:
            _gone(tmp)
            raise
        return tmp
    import errno

    raise FileExistsError(errno.EEXIST, f"no free name for a draft of {name}", str(parent))


@contextmanager
def held_signals(*, ignore_sigint: bool = False):
    """Hold SIGTERM, SIGHUP and SIGINT (or ignore SIGINT: the worker processes spawned in
    the block inherit an ignored signal for their whole life) while the block runs, and
    deliver the first one held to its own handler when it ends: a stop then comes between
    the steps that must not be split (a cluster started whole; a log's outputs put in place
    and counted in the summary). A held handler is not inherited by spawned processes (an
    exec resets it). Only in the main thread, where signals are handled (elsewhere a plain
    block)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list = []
    kept = {}
    if ignore_sigint:
        kept[signal.SIGINT] = signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None),
                None if ignore_sigint else signal.SIGINT):
        if sig is not None and signal.getsignal(sig) not in (signal.SIG_IGN, None):
            kept[sig] = signal.signal(sig, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for sig, old in kept.items():
            signal.signal(sig, old)
        if held:
            signal.raise_signal(held[0])           # now, to its own handler


def _made(tmp: Path) -> None:
    live = _DRAFTS.get()
    if live is not None:
        live.add(tmp)


def _gone(tmp: Path) -> None:
    live = _DRAFTS.get()
    if live is not None:
        live.discard(tmp)


@contextmanager
def tracking_drafts():
    """Remove, when the block ends (however), every draft :func:`atomic_path` and
    :func:`output_folder` made inside it that is still there: the command line's boundary
    (:func:`inscomp.cli.app.main`), for the stops no ``finally`` covers. Each thread (each
    command run in one) has its own."""
    live: set = set()
    token = _DRAFTS.set(live)
    try:
        yield live
    finally:
        _DRAFTS.reset(token)
        for tmp in list(live):
            if tmp.is_dir() and not tmp.is_symlink():
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink(missing_ok=True)
        live.clear()


def _real(path) -> Path:
    return Path(os.path.realpath(os.path.expanduser(str(path))))


def _same(a, b) -> bool:
    """Whether two paths name the same file, through symbolic and hard links."""
    if _real(a) == _real(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _inside(path, folder) -> bool:
    """Whether ``path`` lies inside ``folder`` (after resolving links)."""
    try:
        _real(path).relative_to(_real(folder))
        return True
    except ValueError:
        return False


def _parent(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _manifest(folder: Path) -> dict | None:
    """``folder``'s manifest, or None when it has no valid one."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("made_by") != "inscomp":
        return None
    files = data.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return data


def _manifest_files(folder: Path) -> list[str] | None:
    """The files listed by ``folder``'s manifest, or None when it has no valid manifest."""
    data = _manifest(folder)
    return None if data is None else data["files"]


def _kind(data: dict) -> str:
    """The kind of a folder by its manifest; for manifests written before kinds were, by
    its command (a simulated data set's is ``inscomp simulate ...``; a batch's its
    ``batch`` command line), a report otherwise."""
    kind = data.get("kind")
    if kind in KINDS:
        return kind
    words = str(data.get("command") or "").split()
    if words[:2] == ["inscomp", "simulate"]:
        return "data set"
    if "batch" in words[:3]:
        return "batch"
    return "report"


def is_inscomp_folder(folder) -> bool:
    """Whether ``folder`` is a folder inscomp made (it holds a valid manifest)."""
    folder = Path(folder)
    return folder.is_dir() and _manifest_files(folder) is not None


def _foreign_files(folder: Path, listed: Iterable[str]) -> list[str]:
    """Files under ``folder`` that its manifest does not list (the user's own)."""
    listed = set(listed) | {MANIFEST}
    foreign = []
    for root, _dirs, files in os.walk(folder):
        for name in files:
            rel = Path(root, name).relative_to(folder).as_posix()
            if rel not in listed:
                foreign.append(rel)
    return sorted(foreign)


def _check_folder(folder: Path, kind: str = "report") -> None:
    """A folder output of ``kind`` can be (re)written: new, or made by inscomp as a folder of
    the same kind and holding only its files."""
    if kind not in KINDS:
        raise ValueError(f"Expected a folder kind in {KINDS}, got {kind!r}")
    parent = _parent(folder)
    if not parent.is_dir():
        raise InputError(f"{folder}: the folder {parent} does not exist", path=folder)
    if not folder.exists() and not folder.is_symlink():
        return
    if folder.is_symlink() or not folder.is_dir():
        raise InputError(f"{folder}: exists and is not a folder inscomp made; expected a new "
                         f"folder name (nothing was written)", path=folder)
    data = _manifest(folder)
    if data is None:
        raise InputError(f"{folder}: is an existing folder that inscomp did not make (no "
                         f"{MANIFEST}); expected a new folder name, so that none of your files "
                         f"can be replaced (nothing was written)", path=folder)
    if _kind(data) != kind:
        made = f" by '{data['command']}'" if data.get("command") else ""
        raise InputError(f"{folder}: is a {_kind(data)} inscomp made{made}, not a {kind}; "
                         f"expected a new folder name for the {kind}, so that the "
                         f"{_kind(data)} is kept (nothing was written)", path=folder)
    foreign = _foreign_files(folder, data["files"])
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise InputError(f"{folder}: holds files inscomp did not write ({shown}); move them or "
                         f"choose a new folder name (nothing was written)", path=folder)


def check_output_path(path) -> Path:
    """An output file name that can be written: not a folder, in a folder that exists.

    Raises
    ------
    InputError
        Naming the path and what is wrong with it.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; expected a file name", path=path)
    if not _parent(path).is_dir():
        raise InputError(f"{path}: the folder {path.parent} does not exist", path=path)
    return path


def check_outputs(*, inputs: Iterable = (), files: Iterable = (), folders: Iterable = (),
                  kind: str = "report") -> None:
    """Refuse, before anything is read or written, outputs that could destroy a user's data.

    Parameters
    ----------
    inputs : iterable of str or Path
        Every file the run reads (``None`` and ``"-"`` for standard input are ignored).
    files : iterable of str or Path
        Every file the run writes, side files (such as a stream's state) included.
    folders : iterable of str or Path
        Every folder the run writes.
    kind : str
        What those folders are (one of :data:`KINDS`): an existing folder of inscomp's of
        another kind is refused.

    Raises
    ------
    InputError
        An output that resolves to an input (symbolic or hard links included), a folder
        output that contains an input, two outputs with the same path, a file output that is
        a folder or lies in a folder that does not exist, a folder output that exists and was
        not made by inscomp (see :data:`MANIFEST`) or made as another kind of folder.
    """
    inputs = [Path(p) for p in inputs if p is not None and str(p) != "-"]
    files = [Path(p) for p in files if p is not None and str(p) != "-"]
    folders = [Path(p) for p in folders if p is not None]
    outs = files + folders
    for i, out in enumerate(outs):
        for inp in inputs:
            if _same(out, inp):
                raise InputError(f"{out}: is the input {inp}; an output never replaces an input, "
                                 f"choose another name (nothing was written)", path=out)
        for other in outs[:i]:
            if _same(out, other):
                raise InputError(f"{out}: given for two outputs of this run; choose two names",
                                 path=out)
    for folder in folders:
        for inp in inputs:
            if _inside(inp, folder):
                raise InputError(f"{folder}: contains the input {inp}; choose a new folder for "
                                 f"the output (nothing was written)", path=folder)
        for f in files:
            if _inside(f, folder):
                raise InputError(f"{f}: lies in the output folder {folder}, which is written "
                                 f"whole; choose a file outside it", path=f)
        _check_folder(folder, kind)
    for f in files:
        check_output_path(f)


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only on success.

    On an exception the temporary file is removed and ``path`` is left as it was. Errors of
    the file system name ``path``, never the temporary name. Inside :func:`all_or_nothing`
    the rename waits until the whole block has succeeded.
    """
    path = Path(path)
    parent = _parent(path)
    if not parent.is_dir():
        raise InputError(f"{path}: the folder {path.parent} does not exist", path=path)
    tmp = None
    try:
        try:
            tmp = _new_draft(parent, path.name, folder=False)   # registered: see there
        except OSError as exc:
            raise InputError(f"{path}: cannot write here: {exc.strerror}", path=path) from None
        os.chmod(tmp, 0o666 & ~_umask())    # the mode of any new file, not the draft's 0600
        try:
            yield tmp
        except InscompError as exc:        # a writer's check names the file, not its draft
            exc.args = tuple(str(a).replace(str(tmp), str(path)) for a in exc.args)
            raise
        pending = _PENDING.get()
        if pending is not None and not _STAGING.get():
            pending.append((_commit_file, tmp, path))
            tmp = None
        else:
            _commit_file(tmp, path)
    finally:
        if tmp is not None and tmp.exists():
            tmp.unlink()
        if tmp is not None:
            _gone(tmp)


def _commit_file(tmp: Path, path: Path) -> None:
    try:
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror}", path=path) from None
    _gone(tmp)


@contextmanager
def output_folder(folder, *, command: str | None = None, kind: str = "report"):
    """Assemble a folder output under a temporary name; put it in place when complete.

    Yields the temporary folder to write into. On success a manifest listing every file
    written is added and the folder replaces ``folder`` (which must be new or a folder of
    inscomp's holding only its own files, see :func:`check_outputs`); on an exception
    nothing changes under ``folder``. Inside :func:`all_or_nothing` the folder is put in
    place when the whole block has succeeded.

    Raises
    ------
    InputError
        As :func:`check_outputs` for a folder that is not inscomp's to write.
    """
    folder = Path(folder)
    _check_folder(folder, kind)
    parent = _parent(folder)
    tmp = token = None
    try:
        try:
            tmp = _new_draft(parent, folder.name, folder=True)   # registered: see there
        except OSError as exc:
            raise InputError(f"{folder}: cannot write here: {exc.strerror}",
                             path=folder) from None
        token = _STAGING.set(True)     # files written inside are protected by the rename
        yield tmp
        _STAGING.reset(token)
        token = None
        written = _foreign_files(tmp, ())
        manifest = {"made_by": "inscomp", "kind": kind, "command": command, "files": written}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
        os.chmod(tmp, 0o777 & ~_umask())
        pending = _PENDING.get()
        if pending is not None and not _STAGING.get():
            pending.append((_commit_folder, tmp, folder, kind))
            tmp = None
        else:
            _commit_folder(tmp, folder, kind)
    finally:
        if token is not None:
            _STAGING.reset(token)
        if tmp is not None and tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if tmp is not None:
            _gone(tmp)


def _commit_folder(tmp: Path, folder: Path, kind: str) -> None:
    parent = _parent(folder)
    if folder.exists() or folder.is_symlink():
        _check_folder(folder, kind)    # again: nothing may have changed in the meantime
        # the folder it replaces goes to a draft of its own (registered: a stop before its
        # removal leaves nothing at the boundary); a stop between the renames left no
        # folder at all, the old one hidden in its draft
        old = _new_draft(parent, folder.name, folder=True)
        with held_signals():
            os.replace(folder, old / folder.name)
            try:
                os.replace(tmp, folder)
            except OSError:
                os.replace(old / folder.name, folder)   # the folder before, as it was
                raise
            shutil.rmtree(old, ignore_errors=True)
            _gone(old)
    else:
        os.replace(tmp, folder)
    _gone(tmp)


@contextmanager
def all_or_nothing():
    """Outputs written inside the block appear together when it ends without an exception.

    Every :func:`atomic_path` and :func:`output_folder` inside keeps its result under its
    temporary name until the block ends; then all are renamed into place, in the order they
    were written. On an exception none is, and the temporary files are removed: a command
    that fails after writing its CSV but before its report leaves neither.
    """
    pending: list = []
    token = _PENDING.set(pending)
    ok = False
    try:
        yield
        ok = True
    finally:
        _PENDING.reset(token)
        if ok:
            try:
                while pending:
                    commit, tmp, target, *kind = pending.pop(0)
                    commit(tmp, target, *kind)
            finally:
                ok = not pending
        for _, tmp, *_ in pending:
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)
            elif tmp.exists():
                tmp.unlink()
            _gone(tmp)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def writes(*, files: Iterable[str] = (), folders: Iterable[str] = (), side=None,
           together: bool = False):
    """Declare a command's outputs; the command then checks them with :func:`check_outputs`
    before it runs.

    Parameters
    ----------
    files, folders : iterable of str
        Names of the command's parameters that are output files and output folders.
    side : callable, optional
        ``side(params) -> list of paths``: further files the command writes (a stream's
        state beside its output), from the command's parameters.
    together : bool
        Run the command inside :func:`all_or_nothing`: its outputs appear together when it
        succeeds, none when it fails (not for a command that writes as it goes).

    Every other parameter whose value names an existing file or folder (a path, a string
    such as a profile's TOML file, or a list of them) counts as an input, so that an option
    added later is protected without being listed here.
    """
    import functools
    import inspect

    files, folders = tuple(files), tuple(folders)

    def decorate(fn):
        sig = inspect.signature(fn)

        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            bound = sig.bind_partial(*args, **kwargs)
            params = dict(bound.arguments)
            outs_f = [params.get(n) for n in files]
            outs_d = [params.get(n) for n in folders]
            if side is not None:
                outs_f += list(side(params))
            inputs = []
            for name, value in params.items():
                if name in files or name in folders:
                    continue
                for v in value if isinstance(value, (list, tuple)) else [value]:
                    if isinstance(v, (str, os.PathLike)) and str(v) and str(v) != "-":
                        try:
                            exists = os.path.exists(v)
                        except (OSError, ValueError):
                            exists = False
                        if exists:
                            inputs.append(v)
            check_outputs(inputs=inputs, files=outs_f, folders=outs_d)
            if not together:
                return fn(*args, **kwargs)
            with all_or_nothing():
                return fn(*args, **kwargs)

        return wrapper

    return decorate
