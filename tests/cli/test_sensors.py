"""``inscomp allan``: the noise terms of a record at rest, as JSON and as a sensor profile
(the Allan deviation itself: ``tests/sensors/test_allan.py``)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inscomp.sensors.profiles import load_profile
from inscomp_testing.chunked import counted_pushes, small_chunks, whole_path

FS = 100.0  # Hz


@pytest.mark.slow
def test_real_adis16405_angle_random_walk(shared_data, tmp_path, cli):
    """2.8 h at rest: the gyros' angle random walk is about 2.4 deg/sqrt(h) (datasheet 2)."""
    path = shared_data / "static_adis16405" / "adis16405_static_1.csv.gz"
    out = tmp_path / "adis.toml"
    r = cli("allan", path, "--time-col", "time_s",
            "--accel-cols", "accel_x_g,accel_y_g,accel_z_g", "--accel-unit", "g",
            "--gyro-cols", "gyro_x_dps,gyro_y_dps,gyro_z_dps", "--gyro-unit", "deg/s",
            "--json", "--profile", "adis16405", "--profile-out", out)
    assert r.code == 0, r.err
    ch = {c["name"]: c for c in json.loads(r.out)["channels"]}
    for g in ("gx", "gy", "gz"):
        arw_deg_rt_h = np.rad2deg(ch[g]["noise_density"]) * 60
        assert 2.0 < arw_deg_rt_h < 3.0
    for a in ("ax", "ay", "az"):
        assert 200e-6 < ch[a]["noise_density"] / 9.80665 < 1000e-6   # g/sqrt(Hz)
    prof = load_profile(out)                                         # the profile written loads
    assert prof.gyro.noise_density.shape == (3,)


def test_profile_out_needs_a_template(tmp_path, cli):
    src = tmp_path / "rest.csv"
    t = np.arange(2000) / FS
    src.write_text("time,ax\n" + "".join(f"{x},{v}\n"
                                         for x, v in zip(t, np.sin(t * 37.0) * 1e-3, strict=True)))
    r = cli("allan", src, "--profile-out", tmp_path / "p.toml")
    assert r.code == 2 and "--profile-out needs --profile" in r.err
    assert not (tmp_path / "p.toml").exists()


def test_json_is_strict_and_states_the_sigmas(tmp_path, cli):
    """``--json`` for scripts: a term the record cannot show is null, not NaN (which JSON
    does not have: JavaScript's JSON.parse and other strict parsers refused the output);
    N and B come with their 1-sigma, in the text output too."""
    rng = np.random.default_rng(7)
    src = tmp_path / "rest.csv"
    t = np.arange(60_000) / FS
    np.savetxt(src, np.column_stack([t, 0.01 * rng.normal(size=t.size)]), delimiter=",",
               header="time,ax", comments="", fmt="%.6f")
    r = cli("allan", src, "--json")
    assert r.code == 0, r.err

    def refuse(c):
        raise ValueError(f"not JSON: {c}")

    (ch,) = json.loads(r.out, parse_constant=refuse)["channels"]
    assert ch["rate_random_walk"] is None                        # white noise: no +1/2 slope
    assert 0 < ch["noise_density_sd"] < 0.05 * ch["noise_density"]
    assert ch["bias_instability_sd"] > 0
    r = cli("allan", src)
    assert r.code == 0 and "ug/sqrt(Hz)" in r.out and " +/- " in r.out


# ---- through the file in chunks -----------------------------------------------------------
def _rest_table(path, n, seed, *, gyro=True, moving=False, gap=False, bad=None):
    """A 6-DOF record at rest at 100 Hz (noise, gravity on z as an FRD sensor reads it, slow
    drifts), as CSV or Parquet; ``moving``: a 0.5 Hz swing of 0.2 m/s^2 on ax (the rest test warns);
    ``gap``: 5 samples missing at 60 %; ``bad``: ``"nan"`` in the last row's ay, ``"flat"``
    (ay constant)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    rng = np.random.default_rng(seed)
    t = 50.0 + np.arange(n) / FS
    cols = {"time": t}
    for j, a in enumerate("xyz"):
        cols[f"a{a}"] = (0.1 * j - (9.80665 if a == "z" else 0.0) + 2e-3 * rng.normal(size=n)
                         + np.cumsum(1e-6 * rng.normal(size=n)))
    if moving:
        cols["ax"] += 0.2 * np.sin(2 * np.pi * 0.5 * t)
    if gyro:
        for a in "xyz":
            cols[f"g{a}"] = 1e-3 + 5e-4 * rng.normal(size=n) + np.cumsum(1e-7 * rng.normal(size=n))
    if bad == "nan":
        cols["ay"][-1] = np.nan
    elif bad == "flat":
        cols["ay"][:] = 0.25
    if gap:
        keep = np.ones(n, bool)
        keep[int(0.6 * n):int(0.6 * n) + 5] = False
        cols = {k: v[keep] for k, v in cols.items()}
    tab = pa.table(cols)
    if path.suffix == ".parquet":
        pq.write_table(tab, path)
    else:
        pacsv.write_csv(tab, path)
    return ["--gyro-cols", "gx,gy,gz"] if gyro else []


_POLICIES = [[], ["--on-gap", "interpolate"], ["--on-jitter", "nominal", "--on-gap",
                                                "interpolate"]]


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(suffix=st.sampled_from([".csv", ".parquet"]), block=st.integers(2000, 60_000),
       rows=st.integers(1, 4000), gyro=st.booleans(), policy=st.integers(0, 2),
       window=st.sampled_from([64, 1000, 1 << 15]))
def test_chunks_give_the_json_of_the_whole_record(tmp_path, cli, suffix, block, rows, gyro,
                                                  policy, window):
    """The JSON of the chunked run (the reader's chunks made small, the windows of the
    passes over the temporary file too) is that of the whole-record path, byte for byte."""
    import tempfile
    from contextlib import ExitStack
    from unittest import mock

    import inscomp.cli.sensors as S
    from inscomp.sensors.allan import AllanStream

    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))      # one folder per example
    src = tmp_path / f"rest{suffix}"
    args = ["allan", src, "--json", *_rest_table(src, 9000, 3, gyro=gyro, gap=policy > 0),
            *_POLICIES[policy]]
    with ExitStack() as stack:
        stack.enter_context(small_chunks(block, rows))
        stack.enter_context(mock.patch.object(_allan_module(), "WINDOW_ROWS", window))
        pushes = counted_pushes(stack, AllanStream)
        rc = cli(*args)
    rw = whole_path(cli, S, "_allan_chunked", *args)
    assert rc.code == 0, rc.err
    assert (rc.code, rc.out, rc.err) == (rw.code, rw.out, rw.err)
    assert sum(pushes) == 9000 and len(pushes) > 1          # the chunked path ran, in chunks
    assert len(json.loads(rc.out)["channels"]) == (6 if gyro else 3)


def test_the_rest_warning_and_the_text_are_those_of_the_whole_record(tmp_path, cli):
    """A record that moves: the same warning (from the windows of the temporary file), the
    same lines of terms, the same report's numbers."""
    import inscomp.cli.sensors as S

    src = tmp_path / "swing.parquet"
    args = ["allan", src, *_rest_table(src, 12_000, 4, moving=True)]
    with small_chunks(4096, 777):
        rc = cli(*args)
    rw = whole_path(cli, S, "_allan_chunked", *args)
    assert rc.code == 0, rc.err
    assert (rc.out, rc.err) == (rw.out, rw.err)
    assert rc.err.count("does not look at rest") == 1 and "ax (" in rc.err


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("bad", [None, "nan", "flat", "split", "short"])
def test_bad_input_in_the_last_chunk_fails_as_whole_and_leaves_nothing(tmp_path, cli,
                                                                       monkeypatch, suffix,
                                                                       bad):
    """A NaN in the last row, a channel that never changes, a record the gap policy split, a
    record too short: exit 2, the whole-record path's message naming the file, no profile
    nor report written; with or without an error, the temporary file is gone (its
    descriptor and mapping, which only /proc shows: it has no name)."""
    import tempfile

    import inscomp.cli.sensors as S

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.setattr(tempfile, "tempdir", None)          # TMPDIR read again
    src = tmp_path / f"rest{suffix}"
    n = 90 if bad == "short" else 6000
    gyro = _rest_table(src, n, 5, bad=bad if bad in ("nan", "flat") else None,
                       gap=bad == "split")
    policy = ["--on-gap", "split"] if bad == "split" else []
    outs = ["--profile", "adis16405", "--profile-out", tmp_path / "p.toml", "--report",
            tmp_path / "rep"]
    with small_chunks(4096, 500):
        rc = cli("allan", src, *gyro, *policy, *outs)
    assert _open_in(tmp) == []
    made = sorted(p.name for p in tmp_path.iterdir())
    rw = whole_path(cli, S, "_allan_chunked", "allan", src, *gyro, *policy, "--profile",
                    "adis16405", "--profile-out", tmp_path / "w.toml", "--report",
                    tmp_path / "wrep")
    assert rc.err == rw.err.replace("w.toml", "p.toml").replace("wrep", "rep")
    if bad is None:
        assert rc.code == rw.code == 0, rc.err
        assert made == sorted(["p.toml", "rep", src.name, "tmp"])
        assert (tmp_path / "p.toml").read_text() == (tmp_path / "w.toml").read_text()
        return
    assert rc.code == rw.code == 2
    assert made == sorted([src.name, "tmp"])
    error = rc.err.splitlines()[-1]                          # after the notes, if any
    assert error.startswith(f"inscomp: error: {src}: ") and rc.err.count("error") == 1, rc.err
    want = {"nan": "line 6001" if suffix == ".csv" else "index 5999",
            "flat": "channel(s) ay: expected a sensor's noise",
            "split": "got 2 segments", "short": "at least 100 samples"}[bad]
    assert want in error, rc.err


def _open_in(folder):
    """This process's open files and mappings in ``folder``, removed ones included (an
    anonymous temporary file has no name in the folder: only /proc shows it)."""
    where = str(folder)
    fds = [str(p.readlink()) for p in Path("/proc/self/fd").iterdir() if p.exists()]
    maps = Path("/proc/self/maps").read_text().splitlines()
    return [x for x in fds + maps if where in x] + [str(p) for p in Path(folder).iterdir()]


def _allan_module():
    import importlib

    return importlib.import_module("inscomp.sensors.allan")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("bad", [None, "nan"])
def test_a_temporary_folder_without_the_room_reads_the_record_into_memory(tmp_path, cli,
                                                                         monkeypatch, suffix,
                                                                         bad):
    """The samples go to a temporary file (48 bytes a sample of 6 channels, and the rest
    test's statistics): where TMPDIR has not the room for the record (its rows, or its size
    over the bytes of its first rows), the run says so and reads the record into memory, as
    the whole-record path does: the same numbers and profile, or the file's own error (a NaN
    in its last row), not the room's."""
    import shutil

    src = tmp_path / f"rest{suffix}"
    gyro = _rest_table(src, 6000, 6, bad=bad)
    args = ("allan", src, *gyro, "--profile", "adis16405")
    roomy = cli(*args, "--profile-out", tmp_path / "a.toml")
    real = shutil.disk_usage

    def little(path):
        return real(path)._replace(free=48 * 3000)        # room for 3000 of 6000 samples

    monkeypatch.setattr(shutil, "disk_usage", little)
    from inscomp_testing.chunked import small_chunks

    with small_chunks(20_000, 500):     # several chunks: the NaN comes after the room's check
        tight = cli(*args, "--profile-out", tmp_path / "b.toml")
    notes = [ln for ln in tight.err.splitlines() if "read into memory" in ln]
    rest = [ln for ln in tight.err.splitlines() if "read into memory" not in ln]
    assert tight.code == roomy.code and rest == roomy.err.splitlines()
    assert len(notes) == 1 and "set TMPDIR to a folder with the room" in notes[0]
    if bad:
        assert tight.code == 2 and "expected a finite number" in tight.err
        assert not (tmp_path / "b.toml").exists()
    else:
        assert "for 6000 samples" in notes[0] or suffix == ".csv"  # a text's rows: estimated
        assert tight.code == 0 and tight.out == roomy.out
        assert (tmp_path / "a.toml").read_bytes() == (tmp_path / "b.toml").read_bytes()
