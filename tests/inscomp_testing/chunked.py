"""Helpers of the tests that hold a chunked command to its whole-record path: a wave-like
table with the defects a policy repairs, the reader's chunks made small, the whole-record
path forced, and bit-for-bit equality of two written tables."""

from __future__ import annotations

import gzip
from contextlib import ExitStack
from unittest import mock

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


def signal_table(path, n, seed, *, defects=()):
    """A wave-like 3-axis record at 100 Hz with a bias, as CSV, .csv.gz or Parquet; the
    defects a policy repairs: a gap, a repeated time stamp, an irregular step."""
    rng = np.random.default_rng(seed)
    t = 1000.0 + np.arange(n) * 0.01
    for kind, at in defects:
        i = max(1, min(n - 2, int(at * n)))
        if kind == "gap":
            t[i:] += 0.03
        elif kind == "dup":
            t[i] = t[i - 1]
        elif kind == "jitter":
            t[i] += 0.004
    f = np.stack([0.5 * np.sin(2 * np.pi * 0.2 * t + j) + 0.1 + 0.01 * rng.standard_normal(n)
                  for j in range(3)], axis=1)
    if path.suffix == ".parquet":
        pq.write_table(pa.table({"time": t, "ax": f[:, 0], "ay": f[:, 1], "az": f[:, 2]}), path)
        return
    text = "time,ax,ay,az\n" + "".join(f"{a!r},{b!r},{c!r},{d!r}\n"
                                        for a, b, c, d in zip(t.tolist(), *f.T.tolist(),
                                                              strict=True))
    if path.name.endswith(".gz"):
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)


def same_output(a, b):
    """Two written tables hold the same bytes (Parquet: the same schema and values bit for
    bit, NaN included, which ``Table.equals`` would call unequal)."""
    if a.suffix == ".parquet":
        ta, tb = pq.read_table(a), pq.read_table(b)
        assert ta.schema == tb.schema and ta.num_rows == tb.num_rows
        for name in ta.column_names:
            ca, cb = ta[name].combine_chunks(), tb[name].combine_chunks()
            if pa.types.is_floating(ca.type):
                xa, xb = ca.to_numpy(zero_copy_only=False), cb.to_numpy(zero_copy_only=False)
                assert xa.tobytes() == xb.tobytes(), name
            else:
                assert ca.equals(cb), name
    else:
        assert a.read_bytes() == b.read_bytes()


def same_run(chunked, whole, out_chunked, out_whole):
    """A chunked run and the whole-record one: the same exit code and messages, and the same
    output bytes (:func:`same_output`), or, on an error, no output from either."""
    assert (chunked.code, chunked.err) == (whole.code, whole.err)
    if whole.code == 0:
        same_output(out_chunked, out_whole)
    else:
        assert not out_chunked.exists() and not out_whole.exists()


def whole_path(cli, module, name, *args):
    """``inscomp ARGS`` with the chunked function ``module.name`` refusing the file, so that
    the command takes its whole-record path."""
    from inscomp.io.chunked import WholeFileNeeded

    def refuse(*a, **k):
        raise WholeFileNeeded("test: the whole-record path")

    with mock.patch.object(module, name, refuse):
        return cli(*args)


def small_chunks(block_bytes, batch_rows) -> ExitStack:
    """The readers' chunks made small (a few rows of text, a few rows of Parquet)."""
    import inscomp.io.chunked as ch

    stack = ExitStack()
    stack.enter_context(mock.patch.object(ch, "BLOCK_BYTES", block_bytes))
    stack.enter_context(mock.patch.object(ch, "BATCH_ROWS", batch_rows))
    return stack


def counted_pushes(stack: ExitStack, *classes) -> list:
    """Patch the ``push`` of each class (a chunk processor) for the ``stack``'s life, to
    record the rows of every chunk it is given; returns the list they are appended to (the
    proof that a chunked path ran, and in how many chunks)."""
    pushes: list = []
    for cls in classes:
        def counted(self, f_b, *args, _push=cls.push, **kw):
            pushes.append(len(f_b))
            return _push(self, f_b, *args, **kw)
        stack.enter_context(mock.patch.object(cls, "push", counted))
    return pushes
