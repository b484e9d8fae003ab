"""waves.inputs.read_motion: the columnar (pyarrow) reader and the whole-file reader give
the same series bit for bit, with the same line numbers in errors."""

import numpy as np
import pytest

from inscomp.errors import InputError
from inscomp.waves import inputs as I


def _motion_csv(path, n=3000, *, junk_at=None):
    rng = np.random.default_rng(4)
    t = 0.05 * (1 + np.arange(n))
    cols = {"time": t, "heave_m": np.sin(0.6 * t) + 0.01 * rng.standard_normal(n),
            "surge_m": 0.3 * np.cos(0.6 * t), "sway_m": 0.2 * np.sin(0.6 * t + 1.0),
            "yaw_deg": 30.0 + 5.0 * np.sin(0.01 * t)}
    lines = ["time,heave_m,surge_m,sway_m,yaw_deg"]
    lines += [",".join(repr(float(cols[k][i])) for k in cols) for i in range(n)]
    if junk_at is not None:
        lines.insert(junk_at, "1.0,2.0")                     # a damaged line
    path.write_text("\n".join(lines) + "\n")


def _whole(monkeypatch, path, **kw):
    with monkeypatch.context() as m:
        m.setattr(I, "_columnar", lambda *a, **k: None)
        return I.read_motion(path, **kw)


def _same(a, b):
    assert a.direction_reference == b.direction_reference
    assert len(a.parts) == len(b.parts)
    for pa_, pb in zip(a.parts, b.parts, strict=True):
        for x, y in zip(pa_, pb, strict=True):
            assert (x is None) == (y is None)
            if x is not None:
                assert x.dtype == y.dtype and x.tobytes() == y.tobytes()


def test_columnar_and_whole_file_readers_agree(tmp_path, monkeypatch):
    p = tmp_path / "motion.csv"
    _motion_csv(p)
    cols = I._columnar(p, ["time", "heave_m", "surge_m", "sway_m", "yaw_deg"], "error")
    assert cols is not None and cols[0]["time"].size == 3000      # the columnar path ran
    _same(I.read_motion(p), _whole(monkeypatch, p))
    _same(I.read_motion(p, direction="vessel"), _whole(monkeypatch, p, direction="vessel"))


def test_skipped_line_keeps_the_line_numbers(tmp_path, monkeypatch):
    p = tmp_path / "motion.csv"
    _motion_csv(p, junk_at=1500)
    _same(I.read_motion(p, on_bad_line="skip"), _whole(monkeypatch, p, on_bad_line="skip"))
    with pytest.raises(InputError, match="line 1501") as e1:
        I.read_motion(p)
    with pytest.raises(InputError) as e2:
        _whole(monkeypatch, p)
    assert str(e1.value) == str(e2.value)


def test_a_bad_value_after_a_skipped_line_is_named_alike(tmp_path, monkeypatch):
    p = tmp_path / "motion.csv"
    _motion_csv(p, junk_at=100)
    text = p.read_text().splitlines()
    f = text[2000].split(",")
    f[1] = "nan"
    text[2000] = ",".join(f)
    p.write_text("\n".join(text) + "\n")
    with pytest.raises(InputError, match="line 2001") as e1:
        I.read_motion(p, on_bad_line="skip")
    with pytest.raises(InputError) as e2:
        _whole(monkeypatch, p, on_bad_line="skip")
    assert str(e1.value) == str(e2.value)
