"""The ``inscomp`` application and its error boundary.

Every command reads, validates, calls library functions and writes; errors about the input
or the usage print one line ``inscomp: error: ...`` on stderr and exit with code 2, with no
traceback and no output file left behind (:func:`main`). The commands live in one module
per group (:mod:`inscomp.cli.thesis`, :mod:`~inscomp.cli.sensors`, :mod:`~inscomp.cli.stream`,
:mod:`~inscomp.cli.nav`, :mod:`~inscomp.cli.io`), sharing :mod:`inscomp.cli.common`. Heavy
modules are imported inside the commands so that ``inscomp --help`` answers at once.
"""

from __future__ import annotations

import contextlib
import os
import sys

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Low-cost inertial navigation: drift-compensated velocity and position, "
                       "GNSS/INS fusion, reports. Units SI; frames NED (n) and FRD body (b).")

EXIT_BAD_INPUT = 2


def _register_groups():
    """The commands of every group, in the order ``inscomp --help`` lists them."""
    from inscomp.cli import batch, io, motion, nav, sensors, stream, thesis, waves

    for group in (thesis, sensors, stream, nav, motion, io, waves, batch):
        group.register(app)


_register_groups()


EXIT_INTERNAL = 1
EXIT_INTERRUPTED = 130


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning as one line of inscomp's, without the source file and line."""
    typer.echo(f"inscomp: warning: {_plain(message)}", err=True)


#: A quoted value in a message (``errors.shown``: Python's repr of the user's text), opened
#: and closed by a quote that is not inside a word (an apostrophe is)
_QUOTED = r"""(?<!\w)(?:'(?:[^'\\]|\\.)*'|"(?:[^"\\]|\\.)*")(?!\w)"""
#: A quoted value, or numpy's repr of a string around one (``np.str_('a')``, whose value is
#: the quoted part)
_QUOTED_OR_STR = rf"np\.str_\((?P<inner>{_QUOTED})\)|{_QUOTED}"


def _plain(text: str) -> str:
    """A message without Python internals, on one line: numpy scalar reprs as plain numbers,
    object reprs as their type's name. Quoted values -- the user's own text, such as a field
    that reads ``np.float64(0.5)`` or two spaces -- are left as they are, but for a line
    break or a tab in one, written as ``\\n`` or ``\\t`` (a name quoted without its repr)."""
    import re

    def internals(part: str) -> str:
        part = re.sub(r"np\.(?:float|int|uint|bool|str)_?\d*\(([^()]*)\)", r"\1", part)
        part = re.sub(r"<(?:[\w.]+\.)?(\w+) object at 0x[0-9a-fA-F]+>", r"\1", part)
        return re.sub(r"\s+", " ", part)

    def quoted(value: str) -> str:
        return value.replace("\r", "\\r").replace("\n", "\\n").replace("\t", "\\t")

    text, out, at = str(text), [], 0
    for m in re.finditer(_QUOTED_OR_STR, text):
        out += [internals(text[at:m.start()]), quoted(m.group("inner") or m.group(0))]
        at = m.end()
    out.append(internals(text[at:]))
    return "".join(out).strip()


def _os_error_text(exc: OSError) -> str:
    where = exc.filename if exc.filename is not None else None
    what = exc.strerror or _plain(exc)
    return f"{where}: {what}" if where is not None else what


def _click_exceptions():
    """The exception types of the click that typer runs on (vendored in recent typer)."""
    try:
        from typer._click import exceptions as ce
    except ImportError:  # typer releases that use click itself
        from click import exceptions as ce
    return ce.ClickException, ce.UsageError, typer.Abort


#: Repeats of a signal within this many seconds of the one raised are noted only, so that
#: the clean-up of the first runs to its end; a later one raises again (the first may have
#: been swallowed by a library that catches everything).
REPEAT_S = 1.0
#: A signal is sent again at most this many times (20 ms apart) while it lands where it
#: must not be raised (:func:`_in_llvm_callback`); then it is raised wherever it lands.
MAX_DEFERRALS = 25


def _in_llvm_callback(frame) -> bool:
    """Whether ``frame`` runs where an exception must not be raised: inside llvmlite's code
    (numba compiling or loading a kernel calls Python back from LLVM through ctypes, where a
    raised exception is swallowed, so the stop is lost, or unwinds LLVM's state: a crash,
    "double free detected"), or inside source that numba generated and runs with ``exec``
    (an interrupt leaving it marks the interpreter to end by SIGINT whatever the exit code).
    numba's own Python code around them is not such a place: a cold compile spends seconds
    there, and the stop must not wait for it."""
    def root(module):
        mod = sys.modules.get(module)
        where = getattr(mod, "__file__", None)
        return os.path.dirname(where) + os.sep if where else None

    llvm, numba = root("llvmlite"), root("numba")
    if llvm is None:
        return False
    while frame is not None:
        name = frame.f_code.co_filename
        if name.startswith(llvm):
            return True
        if numba and name.startswith("<") and not name.startswith("<frozen") and \
                frame.f_back is not None and frame.f_back.f_code.co_filename.startswith(numba):
            return True                                   # source numba runs with exec
        frame = frame.f_back
    return False


@contextlib.contextmanager
def _noting_interrupts(seen: list | None = None):
    """Yield a list (``seen``, or a new one) that gets the signal's number when Ctrl-C
    (SIGINT), SIGTERM (``kill``, a scheduler's stop) or SIGHUP (the terminal closed)
    arrives.

    Each is raised as ``KeyboardInterrupt``, so the run unwinds as from Ctrl-C: every
    temporary file and half-written output is removed (by default SIGTERM and SIGHUP would
    end the process at once and leave them). A repeat within :data:`REPEAT_S` of the one
    raised is noted only, so the clean-up runs to its end. A signal that lands in
    llvmlite's code or in source that numba runs with ``exec`` is sent again 20 ms later
    instead of raised there, at most :data:`MAX_DEFERRALS` times. Recent typer turns the
    interrupt into a plain exit code 130 inside the app, so the list is how ``main`` knows
    to say why it stopped. A signal whose handler is not the default (someone else's, or
    ignored, as under ``nohup``) is left alone, and so is every signal off the main
    thread."""
    import signal
    import threading
    import time

    seen = [] if seen is None else seen
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    if hasattr(signal, "SIGHUP"):
        defaults[signal.SIGHUP] = signal.SIG_DFL
    ours = [s for s, default in defaults.items() if signal.getsignal(s) is default]
    raised = [None]              # when the last KeyboardInterrupt was raised
    closing = [False]            # the block has ended: signals are noted only
    timers: list = []            # signals to send again (see _in_llvm_callback)

    def on_signal(signum, frame):
        if closing[0]:
            seen.append(signum)
            return
        if _in_llvm_callback(frame) and len(timers) < MAX_DEFERRALS:
            timer = threading.Timer(0.02, os.kill, (os.getpid(), signum))
            timer.daemon = True
            timers.append(timer)
            timer.start()
            return
        timers.clear()
        seen.append(signum)
        now = time.monotonic()
        if raised[0] is None or now - raised[0] > REPEAT_S:
            raised[0] = now
            raise KeyboardInterrupt

    for s in ours:
        signal.signal(s, on_signal)
    try:
        yield seen
    finally:
        closing[0] = True
        for timer in list(timers):
            timer.cancel()
            timer.join(1.0)      # one that was sending: its signal is noted, not the default's
        for s in ours:
            signal.signal(s, defaults[s])


def _say(line: str) -> None:
    """A line on stderr, if there is still a stderr: after a hang-up the terminal is gone and
    writing raises (EIO), which must not turn a clean stop into a traceback."""
    try:
        typer.echo(line, err=True)
    except (OSError, ValueError):
        pass


def _stopped(seen: list) -> tuple[str, int]:
    """The line and the exit code of a run stopped by a signal: ``interrupted`` and 130 for
    Ctrl-C (or an interrupt without a signal), ``terminated (SIGTERM)`` and 128 + its number
    for the others, as a shell reports a process they end."""
    import signal

    last = seen[0] if seen else signal.SIGINT
    if last == signal.SIGINT:
        return "inscomp: interrupted", EXIT_INTERRUPTED
    return f"inscomp: terminated ({signal.Signals(last).name})", 128 + int(last)


def main(argv=None) -> None:
    """Entry point: run the app and exit (``SystemExit``) with its code; every error becomes
    one line on stderr.

    Exit codes: 0 success; 2 bad usage or bad input (``inscomp: error: ...``, naming the
    file, the column, the line or time, and what was expected); 130 interrupted (Ctrl-C),
    143 terminated (SIGTERM), 129 hung up (SIGHUP), each after removing its temporary files
    and partial outputs; 1 an internal error (a bug: one line asking to report it;
    ``--debug`` anywhere on the command line, or ``INSCOMP_DEBUG=1``, shows the traceback
    instead). Python warnings that reach the boundary are printed as ``inscomp: warning:
    ...`` lines.
    """
    import os
    import warnings

    from inscomp.errors import InscompError
    from inscomp.outputs import tracking_drafts
    from inscomp.report.html import set_command_line

    args = list(sys.argv[1:] if argv is None else argv)
    debug = os.environ.get("INSCOMP_DEBUG", "") not in ("", "0")
    if "--debug" in args[: args.index("--") if "--" in args else len(args)]:
        debug = True
        args.remove("--debug")
    set_command_line(args)
    ClickException, UsageError, Abort = _click_exceptions()

    code = 0
    interrupted: list = []
    try:
        # (the drafts any stop left: removed once the run has ended, however it ended)
        with warnings.catch_warnings(), _noting_interrupts(interrupted), tracking_drafts():
            if not debug:
                warnings.showwarning = _warning_line
            try:
                rv = app(args=args, standalone_mode=False, prog_name="inscomp")
                code = rv if isinstance(rv, int) else 0
                if interrupted and code == EXIT_INTERRUPTED:   # typer turned Ctrl-C into 130
                    line, code = _stopped(interrupted)
                    _say(line)
            except InscompError as exc:
                _say(f"inscomp: error: {_plain(exc)}")
                code = EXIT_BAD_INPUT
            except UsageError as exc:
                exc.show()
                code = EXIT_BAD_INPUT
            except ClickException as exc:
                exc.show()
                code = exc.exit_code
            except Abort as exc:
                cause = exc.__cause__ or exc.__context__
                if isinstance(cause, EOFError) and not debug:
                    _say(f"inscomp: error: an input ended early (truncated file?): {cause}")
                    code = EXIT_BAD_INPUT
                elif debug and cause is not None and not isinstance(cause, KeyboardInterrupt):
                    raise
                else:
                    line, code = _stopped(interrupted)
                    _say(line)
            except KeyboardInterrupt:
                line, code = _stopped(interrupted)
                _say(line)
            except BrokenPipeError:
                # the reader of our standard output went away (``inscomp ... | head``)
                sys.stderr.close()
                code = EXIT_INTERNAL
            except (OSError, MemoryError) as exc:
                if debug:
                    raise
                if isinstance(exc, MemoryError):
                    _say("inscomp: error: out of memory (a record too long for this machine, "
                         "or a setting that asks for too many samples)")
                    code = EXIT_INTERNAL
                elif interrupted:    # e.g. the terminal gone after a hang-up: stderr's EIO
                    line, code = _stopped(interrupted)
                    _say(line)
                else:
                    _say(f"inscomp: error: {_os_error_text(exc)}")
                    code = EXIT_BAD_INPUT
            except Exception as exc:  # a bug: say so in one line, keep the traceback for --debug
                if debug:
                    raise
                text = _plain(str(exc).splitlines()[0]) if str(exc).strip() else ""
                _say(f"inscomp: internal error: {type(exc).__name__}"
                     + (f": {text}" if text else "")
                     + ". This is a bug in inscomp; please report it with the command line "
                       "(run again with --debug for the traceback)")
                code = EXIT_INTERNAL
    except KeyboardInterrupt:    # a signal that came while the stop was being reported
        code = _stopped(interrupted)[1]
    raise SystemExit(code)
