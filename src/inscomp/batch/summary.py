"""``summary.csv``, ``summary.parquet`` and ``index.html`` of a batch: one row per log.

Columns: ``input, status`` (ok, failed or skipped), ``rows`` (data rows of the log's
output table; blank for other outputs), ``seconds`` (wall time of the log on its worker,
key and command included, for a skipped log that of the run that made its outputs),
``output`` (path inside the folder), ``error``; then the command's key figures, each named
with its unit (``f0_hz``, ``pz_final_m``); then ``report``, ``notes`` (the command's notes
and warnings, ``; `` between them), ``worker`` and ``key`` (the content hash that
``--resume`` compares). The CSV keeps full precision; the page rounds.
"""

from __future__ import annotations

import csv
import html
import math
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

__all__ = ["Figure", "BASE_COLUMNS", "TAIL_COLUMNS", "summary_columns", "write_csv",
           "write_parquet", "write_index"]

BASE_COLUMNS = ("input", "status", "rows", "seconds", "output", "error")
TAIL_COLUMNS = ("report", "notes", "worker", "key")


@dataclass(frozen=True)
class Figure:
    """A key figure of a command: its column, its header with the unit, its decimals.

    Attributes
    ----------
    key : str
        Column name, with the unit in it (``pz_final_m``).
    header : str
        Header on the page, unit in brackets (``final pz [m]``).
    decimals : int
        Decimals shown on the page (the resolution the figure has a meaning at).
    """

    key: str
    header: str
    decimals: int


def summary_columns(figures) -> list[str]:
    return [*BASE_COLUMNS, *(f.key for f in figures), *TAIL_COLUMNS]


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def write_csv(path: Path, rows: list[dict], figures) -> None:
    """The summary as CSV (quoted where needed, blank for missing values)."""
    cols = summary_columns(figures)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in cols])


def write_parquet(path: Path, rows: list[dict], figures) -> None:
    """The summary as Parquet: ``rows`` int64, ``seconds`` and figures float64, text else."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    floats = {"seconds", *(f.key for f in figures)}
    arrays = {}
    for c in summary_columns(figures):
        values = [r.get(c) for r in rows]
        if c == "rows":
            arrays[c] = pa.array([None if v is None else int(v) for v in values], pa.int64())
        elif c in floats:
            arrays[c] = pa.array([None if v is None else float(v) for v in values], pa.float64())
        else:
            arrays[c] = pa.array([None if v is None else str(v) for v in values], pa.string())
    pq.write_table(pa.table(arrays), path)


_STYLE = ("body{font-family:sans-serif;margin:2em auto;padding:0 1em;max-width:1400px;color:#222}"
          "table{border-collapse:collapse;margin:0.5em 0;font-size:90%}"
          "td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right;vertical-align:top}"
          "th{background:#eee}td.t,th.t{text-align:left}"
          "tr.failed td{background:#fde8e8}tr.skipped td{color:#555}"
          "code{font-size:90%}p.cmd{color:#555}")


def _num(value, decimals: int) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return f"{float(value):.{decimals}f}"


def write_index(path: Path, rows: list[dict], figures, *, title: str, command_line: str,
                seconds: float) -> None:
    """The batch's page: counts, the failed logs with their errors, then every log (name
    linked to its report, or to its output), failures first, with its figures."""
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "skipped")}
    order = sorted(rows, key=lambda r: (r["status"] != "failed", r["index"]))
    esc = html.escape
    out = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
           f"<title>{esc(title)}</title><style>{_STYLE}</style></head><body>",
           f"<h1>{esc(title)}</h1>",
           f"<p>{len(rows)} logs: {counts['ok']} ok, {counts['failed']} failed, "
           f"{counts['skipped']} skipped (done by an earlier run with the same content and "
           f"settings). This run took {seconds:.1f} s.</p>",
           f"<p class='cmd'><code>{esc(command_line)}</code></p>"]
    failed = [r for r in order if r["status"] == "failed"]
    if failed:
        out.append("<h2>Failed</h2><table><tr><th class='t'>log</th><th class='t'>error</th>"
                   "</tr>")
        out.extend(f"<tr class='failed'><td class='t'>{esc(r['input'])}</td>"
                   f"<td class='t'>{esc(r.get('error') or '')}</td></tr>" for r in failed)
        out.append("</table>")
    heads = ["<th class='t'>log</th>", "<th class='t'>status</th>", "<th>rows [count]</th>",
             "<th>run time [s]</th>", *(f"<th>{esc(f.header)}</th>" for f in figures),
             "<th class='t'>notes, or the error</th>"]
    out.append("<h2>All logs</h2><table><tr>" + "".join(heads) + "</tr>")
    for r in order:
        link = r.get("report") or r.get("output")
        if r.get("report"):
            link = f"{r['report']}/index.html"
        name = esc(r["name"])
        href = esc(quote(link)) if link else ""
        cell = f"<a href='{href}'>{name}</a>" if link and r["status"] != "failed" else name
        notes = r.get("error") if r["status"] == "failed" else r.get("notes")
        tds = [f"<td class='t' title='{esc(r['input'])}'>{cell}</td>",
               f"<td class='t'>{esc(r['status'])}</td>",
               f"<td>{'' if r.get('rows') is None else int(r['rows'])}</td>",
               f"<td>{_num(r.get('seconds'), 2)}</td>",
               *(f"<td>{_num(r.get(f.key), f.decimals)}</td>" for f in figures),
               f"<td class='t'>{esc(notes or '')}</td>"]
        out.append(f"<tr class='{esc(r['status'])}'>" + "".join(tds) + "</tr>")
    out.append("</table>")
    out.append("<p>Full precision in <a href='summary.csv'>summary.csv</a> and "
               "<a href='summary.parquet'>summary.parquet</a>.</p></body></html>")
    Path(path).write_text("\n".join(out) + "\n", encoding="utf-8")
