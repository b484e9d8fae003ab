"""inscomp.batch.keys: a content hash of the files plus the settings."""

from __future__ import annotations

import hashlib

from inscomp.batch import settings_digest, task_key
from inscomp.batch.keys import file_sha256, file_values


def test_file_sha256_is_sha256_of_the_bytes(tmp_path):
    p = tmp_path / "a.csv"
    p.write_bytes(b"time,ax\n0,1\n")
    assert file_sha256(p) == hashlib.sha256(b"time,ax\n0,1\n").hexdigest()


def test_key_follows_content_not_name(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_bytes(b"time,ax\n0,1\n")
    b.write_bytes(b"time,ax\n0,1\n")
    d = settings_digest({"command": "process", "options": {"method": "periodic"}})
    assert task_key(d, {"file": str(a)}) == task_key(d, {"file": str(b)})
    b.write_bytes(b"time,ax\n0,2\n")
    assert task_key(d, {"file": str(a)}) != task_key(d, {"file": str(b)})


def test_key_follows_settings_and_every_file(tmp_path):
    a, cal = tmp_path / "a.csv", tmp_path / "cal.json"
    a.write_bytes(b"x")
    cal.write_bytes(b"{}")
    d1 = settings_digest({"options": {"method": "periodic", "rule": "simpson"}})
    d2 = settings_digest({"options": {"rule": "simpson", "method": "periodic"}})
    d3 = settings_digest({"options": {"rule": "trapezoidal", "method": "periodic"}})
    assert d1 == d2 != d3
    k = task_key(d1, {"file": str(a), "calibration": str(cal)})
    cal.write_bytes(b"{ }")
    assert task_key(d1, {"file": str(a), "calibration": str(cal)}) != k


def test_file_values_finds_existing_files_only(tmp_path):
    f = tmp_path / "f.csv"
    f.write_text("x")
    got = file_values({"file": f, "method": "periodic", "cols": ["ax", str(f)], "none": None,
                       "gone": tmp_path / "gone.csv"})
    assert got == {"file": str(f), "cols[1]": str(f)}
