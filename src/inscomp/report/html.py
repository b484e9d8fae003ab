"""Offline HTML reports: figures, tables and the settings of a run, in one folder.

A report is built from plain parts and written atomically: the folder is assembled under a
temporary name beside the target and renamed into place, so a failed run never leaves a
half-written report. The page needs no network (no scripts, no web fonts; figures are PNG
files next to ``index.html``) and ends with the run's settings as JSON, so that the run can
be reproduced from its report.

    rep = Report("inscomp process")
    rep.add_text("Summary", "Periodic compensation of ...")
    rep.add_table("Calibration", ["axis", "d_v [m/s/step]"], [["x", -0.0013]])
    fig = rep.figure()              # a matplotlib Figure (Agg backend)
    ...                             # draw on it
    rep.add_figure("velocity", fig, "Velocity per axis")
    rep.add_settings({"method": "periodic"})
    rep.write("out/report")
"""

from __future__ import annotations

import html
import json
from pathlib import Path

from inscomp.errors import InputError
from inscomp.outputs import output_folder

__all__ = ["Report", "figure", "set_command_line"]

_COMMAND_LINE: list = []


def set_command_line(argv) -> None:
    """Remember the command line of this run; every report written records it."""
    _COMMAND_LINE[:] = ["inscomp", *map(str, argv)]


def figure(nrows: int = 1, ncols: int = 1, *, width_in: float = 9.0, height_in: float | None = None,
           sharex: bool = True):
    """A matplotlib figure and axes on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    h = height_in if height_in is not None else 2.4 * nrows + 0.6
    fig, axes = plt.subplots(nrows, ncols, figsize=(width_in, h), sharex=sharex, squeeze=False)
    return fig, axes


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


class Report:
    """An HTML report under construction (see the module docstring)."""

    def __init__(self, title: str):
        self.title = title
        self._parts: list[tuple[str, object]] = []
        self._figures: dict[str, object] = {}
        self._settings: dict = {}
        self._files: list = []

    def figure(self, nrows: int = 1, ncols: int = 1, **kw):
        """Shortcut for :func:`figure`."""
        return figure(nrows, ncols, **kw)

    def add_text(self, heading: str, text: str) -> None:
        """A section of plain text (paragraphs separated by blank lines)."""
        self._parts.append(("text", (heading, text)))

    def add_table(self, heading: str, header, rows, note: str = "") -> None:
        """A table with a header row and rows of values."""
        self._parts.append(("table", (heading, list(header), [list(r) for r in rows], note)))

    def add_figure(self, name: str, fig, caption: str = "") -> None:
        """A matplotlib figure, saved as ``name.png``."""
        if not name.replace("_", "").replace("-", "").isalnum():
            raise InputError(f"Expected a figure name of letters, digits, '-' and '_', got "
                             f"{name!r}")
        if name in self._figures:
            raise InputError(f"figure {name!r} added twice")
        self._figures[name] = fig
        self._parts.append(("figure", (name, caption)))

    def add_file(self, relpath: str, writer) -> None:
        """Another file of the report: ``writer(path)`` writes it at ``folder/relpath``.

        It is written into the temporary folder with the rest, so it appears only with a
        complete report.
        """
        if relpath.startswith(("/", "..")) or ".." in relpath.split("/"):
            raise InputError(f"Expected a path inside the report folder, got {relpath!r}")
        self._files.append((relpath, writer))

    def add_settings(self, settings: dict) -> None:
        """Settings of the run, shown at the end of the page and saved as settings.json
        (with the command line of the run, when it came from the CLI)."""
        self._settings.update(settings)

    def _html(self) -> str:
        out = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
               f"<title>{html.escape(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
               "color:#222}table{border-collapse:collapse;margin:0.5em 0}"
               "td,th{border:1px solid #bbb;"
               "padding:0.2em 0.6em;text-align:right}th{background:#eee}td:first-child,"
               "th:first-child{text-align:left}img{max-width:100%}pre{background:#f6f6f6;"
               "padding:0.8em;overflow-x:auto;font-size:85%}figcaption{color:#555}</style>",
               "</head><body>", f"<h1>{html.escape(self.title)}</h1>"]
        for kind, body in self._parts:
            if kind == "text":
                heading, text = body
                out.append(f"<h2>{html.escape(heading)}</h2>")
                for para in str(text).split("\n\n"):
                    out.append(f"<p>{html.escape(para)}</p>")
            elif kind == "table":
                heading, header, rows, note = body
                out.append(f"<h2>{html.escape(heading)}</h2><table><tr>")
                out.extend(f"<th>{html.escape(str(h))}</th>" for h in header)
                out.append("</tr>")
                for r in rows:
                    out.append("<tr>" + "".join(f"<td>{html.escape(_fmt(v))}</td>" for v in r)
                               + "</tr>")
                out.append("</table>")
                if note:
                    out.append(f"<p>{html.escape(note)}</p>")
            else:
                name, caption = body
                out.append(f"<figure><img src='{name}.png' alt='{html.escape(caption or name)}'>"
                           f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        if self._settings:
            out.append("<h2>Settings of this run</h2>")
            out.append("<pre>" + html.escape(json.dumps(self._settings, indent=2, default=str))
                       + "</pre>")
        out.append("</body></html>")
        return "\n".join(out)

    def write(self, folder) -> Path:
        """Write ``index.html``, the PNG figures and ``settings.json`` into ``folder``.

        The folder is assembled under a temporary name and put in place when complete; it
        must be new or a folder inscomp made (see :mod:`inscomp.outputs`).
        """
        import shlex

        import matplotlib.pyplot as plt

        if _COMMAND_LINE and "command_line" not in self._settings:
            self._settings = {"command_line": shlex.join(_COMMAND_LINE), **self._settings}
        folder = Path(folder)
        command = shlex.join(_COMMAND_LINE) if _COMMAND_LINE else None
        with output_folder(folder, command=command) as tmp:
            for name, fig in self._figures.items():
                fig.savefig(tmp / f"{name}.png", dpi=110, bbox_inches="tight")
                plt.close(fig)
            for relpath, writer in self._files:
                target = tmp / relpath
                target.parent.mkdir(parents=True, exist_ok=True)
                writer(target)
            (tmp / "settings.json").write_text(json.dumps(self._settings, indent=2, default=str)
                                               + "\n")
            (tmp / "index.html").write_text(self._html())
        return folder
