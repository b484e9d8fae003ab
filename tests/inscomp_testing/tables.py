"""What a written table holds, read back independently of inscomp's readers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa


def instants(values) -> np.ndarray:
    """UTC nanoseconds of a written time column (Arrow timestamps with a zone, or ISO text
    with an offset); fails on naive timestamps or text without an offset."""
    arr = pa.array(values) if not isinstance(values, (pa.Array, pa.ChunkedArray)) else values
    if pa.types.is_timestamp(arr.type):
        assert arr.type.tz is not None, f"naive timestamps written: {arr.type}"
        return np.asarray(arr.cast(pa.int64()).to_numpy()) * {"s": 10**9, "ms": 10**6,
                                                               "us": 10**3, "ns": 1}[arr.type.unit]
    text = pd.Series(arr.to_pylist(), dtype=object)
    assert text.str.contains(r"(?:Z|[+-]\d\d:\d\d)$").all(), text[:3].tolist()   # an offset
    return pd.to_datetime(text, format="ISO8601", utc=True).to_numpy("datetime64[ns]") \
        .view(np.int64)
