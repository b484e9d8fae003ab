"""inscomp.batch.summary: summary.csv/.parquet with full precision, the page rounded."""

from __future__ import annotations

import csv

import pyarrow.parquet as pq

from inscomp.batch import Figure
from inscomp.batch.summary import summary_columns, write_csv, write_index, write_parquet

FIGS = [Figure("f0_hz", "f0 [Hz]", 5), Figure("pz_final_m", "final pz [m]", 3)]
ROWS = [
    {"index": 0, "name": "a", "input": "logs/a.csv", "status": "ok", "rows": 6000,
     "seconds": 0.123456, "output": "a.csv", "f0_hz": 0.2000407843286722,
     "pz_final_m": 0.2630175873722788, "report": "reports/a", "notes": "note: filled 1 gap"},
    {"index": 1, "name": "b", "input": "logs/b.csv", "status": "failed",
     "error": "logs/b.csv: column 'ax': expected a number, got 'bar' at line 3"},
    {"index": 2, "name": "c", "input": "logs/c.csv", "status": "skipped", "rows": 10,
     "seconds": 1.0, "output": "c.csv"},
]


def test_csv_has_every_column_full_precision_and_quoted_errors(tmp_path):
    write_csv(tmp_path / "s.csv", ROWS, FIGS)
    with open(tmp_path / "s.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == summary_columns(FIGS)
    assert list(rows[0])[:6] == ["input", "status", "rows", "seconds", "output", "error"]
    assert float(rows[0]["f0_hz"]) == 0.2000407843286722
    assert rows[1]["error"] == ROWS[1]["error"] and rows[1]["rows"] == ""
    assert [r["status"] for r in rows] == ["ok", "failed", "skipped"]


def test_parquet_types(tmp_path):
    write_parquet(tmp_path / "s.parquet", ROWS, FIGS)
    t = pq.read_table(tmp_path / "s.parquet")
    assert str(t.schema.field("rows").type) == "int64"
    assert str(t.schema.field("f0_hz").type) == "double"
    assert t.column("rows").to_pylist() == [6000, None, 10]


def test_page_failures_first_rounded_with_units(tmp_path):
    write_index(tmp_path / "index.html", ROWS, FIGS, title="t", command_line="inscomp batch",
                seconds=3.0)
    page = (tmp_path / "index.html").read_text()
    assert "3 logs: 1 ok, 1 failed, 1 skipped" in page
    assert page.index("<h2>Failed</h2>") < page.index("<h2>All logs</h2>")
    table = page[page.index("<h2>All logs</h2>"):]
    assert table.index(">b<") < table.index(">a</a>") < table.index(">c</a>")
    assert "<th>f0 [Hz]</th>" in page and "<th>run time [s]</th>" in page
    assert "<td>0.20004</td>" in page and "<td>0.263</td>" in page and "<td>0.12</td>" in page
    assert "href='reports/a/index.html'" in page and "href='c.csv'" in page
    assert "&#x27;bar&#x27;" in page
