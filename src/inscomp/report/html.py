"""Offline HTML reports: figures, tables and the settings of a run, in one folder.

A report is built from plain parts and written atomically: the folder is assembled under a
temporary name beside the target and renamed into place, so a failed run never leaves a
half-written report. The page needs no network (no scripts, no web fonts; figures are PNG
files next to ``index.html``) and ends with the run's settings as JSON, so that the run can
be reproduced from its report (folded on the page, in full in ``settings.json``).

Numbers in tables are rounded to what they mean by the page that makes them (:func:`sig`,
:func:`fixed`, :func:`column`, :func:`percent`); a bare float falls back to six significant
digits, NaN is shown as a dash and a truth value as yes or no. Every header carries its unit.

    rep = Report("inscomp process")
    rep.add_text("Summary", "Periodic compensation of ...")
    rep.add_table("Calibration", ["axis", "d_v [m/s per step]"], [["x", fixed(-0.0012949, 7)]])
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

__all__ = ["Report", "figure", "set_command_line", "sig", "fixed", "column", "percent",
           "legend_outside", "plain_log_ticks", "draw_band"]

_COMMAND_LINE: list = []


def set_command_line(argv) -> None:
    """Remember the command line of this run; every report written records it."""
    _COMMAND_LINE[:] = ["inscomp", *map(str, argv)]


def figure(nrows: int = 1, ncols: int = 1, *, width_in: float = 9.0, height_in: float | None = None,
           sharex: bool = True, layout: str | None = None):
    """A matplotlib figure and axes on the non-interactive Agg backend.

    ``layout="constrained"`` keeps a title and legends placed outside the axes clear of
    the axes (see :func:`legend_outside`).
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    h = height_in if height_in is not None else 2.4 * nrows + 0.6
    fig, axes = plt.subplots(nrows, ncols, figsize=(width_in, h), sharex=sharex, squeeze=False,
                             layout=layout)
    return fig, axes


def legend_outside(ax, **kw):
    """The legend of ``ax`` to the right of it, where it cannot cover the data."""
    kw = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
          "fontsize": 8, "frameon": False, **kw}
    return ax.legend(**kw)


def plain_log_ticks(axis) -> None:
    """Label a logarithmic axis (``ax.yaxis``, ``ax.xaxis``) so that the labels stay apart.

    Matplotlib's default labels every minor tick of a span under a decade as ``6×10⁻¹``,
    ``4×10⁻¹``, ... so that they overlap; here the ticks are 1, 2, 5 per decade over spans of
    up to two decades and the decades only beyond, written as plain numbers (``0.05``,
    ``1000``) between 0.001 and 1e5 and as powers of ten outside.
    """
    import numpy as np
    from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation, LogLocator, NullFormatter

    lo, hi = sorted(abs(v) for v in axis.get_view_interval())
    span = np.log10(hi / lo) if lo > 0 and np.isfinite(hi / lo) else np.inf
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if span <= 2.0 else (1.0,)))
    if lo >= 1e-3 and hi <= 1e5:
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    else:
        axis.set_major_formatter(LogFormatterSciNotation())
    axis.set_minor_formatter(NullFormatter())


def draw_band(ax, band, column: int = 0, *, t0: float = 0.0, scale: float = 1.0,
              style: str = "line", symmetric: bool = False, color=None, label=None,
              lw: float = 0.8, ms: float = 2.0, marker: str = ".", alpha: float | None = None,
              t_unit_s: float = 1.0):
    """Draw column ``column`` of an envelope (:class:`inscomp._envelope.Band`) against time
    from ``t0`` [s] in units of ``t_unit_s`` seconds (3600: hours), times ``scale``.

    While each bin is one sample (:attr:`~inscomp._envelope.Band.exact`) the samples are
    drawn as they are: a line of width ``lw`` (``style="line"``) or markers ``marker`` of
    size ``ms`` (``"dots"``, NaN left out); beyond, the band between each bin's minimum and
    maximum over the bin's span (NaN bins leave a gap). ``symmetric`` draws ``-high`` to
    ``high`` filled (a +/- sigma band, ``alpha`` 0.15 unless given) in either case.
    """
    import numpy as np

    x, lo, hi = band.steps(column)
    x = (x - t0) / t_unit_s
    lo, hi = scale * lo, scale * hi
    if symmetric:
        lo = -hi
    if symmetric or not band.exact:
        if alpha is None:
            alpha = 0.15 if symmetric else (0.9 if style == "line" else 0.6)
        return ax.fill_between(x, lo, hi, where=np.isfinite(lo) & np.isfinite(hi),
                               color=color, alpha=alpha, lw=0.0 if symmetric else 0.4,
                               label=label)
    if style == "dots":
        ok = np.isfinite(lo)
        return ax.plot(x[ok], lo[ok], marker, ms=ms, color=color, label=label, alpha=alpha)
    return ax.plot(x, lo, lw=lw, color=color, label=label, alpha=alpha)


def _finite(v) -> bool:
    import math

    return math.isfinite(v)


def sig(v, digits: int = 3) -> str:
    """``v`` with ``digits`` significant digits: ``236``, ``3.73``, ``0.00339``; integer parts
    are never rounded (``1548``); below 1e-4 or from 1e6 in exponent form (``9.04e-05``); NaN
    and infinities as a dash."""
    import math

    v = float(v)
    if not _finite(v):
        return "—"
    if v == 0.0:
        return "0"
    mag = math.floor(math.log10(abs(v)))
    if mag < -4 or mag >= 6:
        return f"{v:.{digits - 1}e}"
    text = f"{v:.{max(0, digits - 1 - mag)}f}"
    # rounding may carry into a new digit (0.000999 -> 0.00100): keep ``digits`` of them
    if float(text) != 0.0 and math.floor(math.log10(abs(float(text)))) > mag:
        text = f"{v:.{max(0, digits - 2 - mag)}f}"
    return text


def fixed(v, decimals: int) -> str:
    """``v`` with a fixed number of decimals (a dash for NaN): a column of one quantity at one
    resolution, such as the thesis's gains per step."""
    v = float(v)
    return f"{v:.{decimals}f}" if _finite(v) else "—"


def column(values, digits: int = 4) -> list[str]:
    """A column of one quantity at one resolution: the decimals that give its largest
    magnitude ``digits`` significant digits, for every value (``-0.001295``, ``0.000090``)."""
    import math

    vals = [float(v) for v in values]
    finite = [abs(v) for v in vals if _finite(v) and v != 0.0]
    decimals = max(0, digits - 1 - math.floor(math.log10(max(finite)))) if finite else 0
    return [fixed(v, decimals) for v in vals]


def percent(v) -> str:
    """A share in per cent to 0.1, a small non-zero share as ``<0.1`` (not ``0.0``)."""
    v = float(v)
    if not _finite(v):
        return "—"
    if 0.0 < abs(v) < 0.05:
        return "<0.1"
    return f"{v:.1f}" if v != 0.0 else "0"


def _fmt(v) -> str:
    import numpy as np

    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, float | np.floating):
        return f"{float(v):.6g}" if _finite(v) else "—"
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
               "th:first-child{text-align:left}td:first-child{white-space:nowrap}"
               "img{max-width:100%}figure{margin:1.2em 0}"
               "pre{background:#f6f6f6;padding:0.8em;white-space:pre-wrap;"
               "overflow-wrap:anywhere;font-size:85%}figcaption{color:#555}"
               "summary{cursor:pointer;color:#444}</style>",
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
            # folded: the settings are for reproducing the run, not for reading
            out.append("<h2>Settings of this run</h2>")
            out.append("<details><summary>The settings and the command line, as saved in "
                       "<a href='settings.json'>settings.json</a></summary>")
            out.append("<pre>" + html.escape(json.dumps(self._settings, indent=2, default=str))
                       + "</pre></details>")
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
