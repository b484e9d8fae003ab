"""Table readers: layout, time, units and signs, raw counts through a profile, malformed
lines, round trips.

Every reader on small files written here, then on the real recordings (``$INSCOMP_DATA``,
default ../shared/data; skipped when absent). Validation of what they read:
``tests/validate``. Tolerances are written in the units they bound.
"""

import gzip

import numpy as np
import pandas as pd
import pytest

from inscomp.constants import G0
from inscomp.errors import ConfigError, InputError
from inscomp.io import (
    imu_columns,
    parse_time,
    read_imu,
    read_table,
    sniff_layout,
    write_table,
)
from inscomp.records import ImuFileRecord, ImuRecord
from inscomp.validate import (
    load_imu,
    validate_record,
)

DEG = np.pi / 180.0


def _write(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _rows(n=20, dt=0.01, sep=","):
    """time, ax, ay, az with az = -1 g in g units and a ramp on ax."""
    return "".join(sep.join((f"{i * dt:.2f}", f"{0.001 * i:.3f}", "0.000", "-1.000")) + "\n"
                   for i in range(n))


# ---- layout -----------------------------------------------------------------------------

@pytest.mark.parametrize("sep", [",", ";", "\t", "|", " ", "   "])
def test_every_delimiter_reads_the_same_numbers(tmp_path, sep):
    text = sep.join(("time", "ax", "ay", "az")) + "\n" + _rows(sep=sep)
    rec = read_imu(_write(tmp_path, text), accel_unit="g")
    assert rec.n == 20
    np.testing.assert_array_equal(rec.f_b[:, 0], np.array([float(f"{0.001 * i:.3f}")
                                                            for i in range(20)]) * G0)
    np.testing.assert_array_equal(rec.f_b[:, 2], -G0)


def test_delimiter_is_the_one_that_splits_every_line_alike(tmp_path):
    # a comma inside the header names must not win over the semicolon of every line
    text = "time;acc x, raw;acc y, raw\n" + "".join(f"{i / 100};1;2\n" for i in range(5))
    layout = sniff_layout(_write(tmp_path, text))
    assert layout.delimiter == ";" and layout.names == ("time", "acc x, raw", "acc y, raw")


def test_a_first_row_of_numbers_means_no_header(tmp_path):
    p = _write(tmp_path, _rows(5))
    layout = sniff_layout(p)
    assert not layout.has_header and layout.names == ("col1", "col2", "col3", "col4")
    rec = read_imu(p, time_col="col1", accel_cols="col2,col3,col4", accel_unit="g")
    assert rec.row_offset == 1 and rec.columns == ("col2", "col3", "col4")
    np.testing.assert_allclose(rec.time, np.arange(5) * 0.01, atol=1e-15)


def test_names_for_a_headerless_file(tmp_path):
    p = _write(tmp_path, _rows(5))
    rec = read_imu(p, names=["t", "a1", "a2", "a3"], time_col="t", accel_cols="a1,a2,a3")
    assert rec.columns == ("a1", "a2", "a3")
    with pytest.raises(InputError, match=r"expected 4 column names for the 4 fields of each row, "
                                         r"got 3"):
        read_imu(p, names=["t", "a1", "a2"], time_col="t", accel_cols="a1")


def test_iso_first_row_is_data_not_a_header(tmp_path):
    p = _write(tmp_path, "2025-08-28T10:00:00.000Z,1.0\n2025-08-28T10:00:00.010Z,2.0\n")
    assert not sniff_layout(p).has_header


def test_comments_before_the_header_and_blank_lines_after_the_rows(tmp_path):
    text = "# logger v2\n# sensor cxl10lp3\ntime,ax\n" + "".join(f"{i / 100},1\n" for i in range(5))
    rec = read_imu(_write(tmp_path, text + "\n\n"))
    assert rec.n == 5 and rec.row_offset == 4
    with pytest.raises(InputError, match=r"line 6: expected 2 fields, got 3"):
        read_imu(_write(tmp_path, text.replace("0.02,1", "0.02,1,5"), "b.csv"))


def test_gz_and_parquet_read_as_the_plain_file(tmp_path):
    p = _write(tmp_path, "time;ax;ay;az\n" + _rows(sep=";"))
    gz = tmp_path / "in.csv.gz"
    gz.write_bytes(gzip.compress(p.read_bytes()))
    pd.read_csv(p, sep=";").to_parquet(tmp_path / "in.parquet")
    ref = read_imu(p)
    for other in (gz, tmp_path / "in.parquet"):
        rec = read_imu(other)
        np.testing.assert_array_equal(rec.f_b, ref.f_b)
        np.testing.assert_array_equal(rec.time, ref.time)


# ---- time -------------------------------------------------------------------------------

@pytest.mark.parametrize("unit,factor", [("ms", 1e-3), ("us", 1e-6), ("\u00b5s", 1e-6),
                                         ("ns", 1e-9)])
def test_time_units(tmp_path, unit, factor):
    step = round(0.01 / factor)
    text = "t,ax\n" + "".join(f"{i * step},1\n" for i in range(5))
    rec = read_imu(_write(tmp_path, text), time_col="t", accel_cols="ax", time_unit=unit)
    np.testing.assert_allclose(rec.time, np.arange(5) * 0.01, rtol=0, atol=1e-12)  # s
    assert rec.time_raw[1] == str(step)


def test_iso_datetimes_become_utc_seconds_and_keep_their_text(tmp_path):
    stamps = ["2025-08-28T10:00:00.000Z", "2025-08-28T10:00:00.010Z",
              "2025-08-28T12:00:00.020+02:00"]
    text = "time,ax\n" + "".join(f"{s},1\n" for s in stamps)
    p = _write(tmp_path, text)
    t0 = pd.Timestamp("2025-08-28T10:00:00Z").timestamp()
    for unit in ("s", "iso"):  # recognised whatever time_unit says
        rec = read_imu(p, time_unit=unit)
        np.testing.assert_allclose(rec.time - t0, [0.0, 0.01, 0.02], atol=1e-6)  # s
        assert rec.time_raw[2] == stamps[2]
    naive = _write(tmp_path, "time,ax\n2025-08-28 10:00:00.5,1\n2025-08-28 10:00:01.5,1\n", "n.csv")
    assert read_imu(naive).time[0] - t0 == pytest.approx(0.5, abs=1e-6)  # naive = UTC


def test_bad_iso_datetime_names_column_and_line(tmp_path):
    text = "time,ax\n2025-08-28T10:00:00Z,1\n2025-08-28T10:00:01Z,1\nyesterday,1\n"
    with pytest.raises(InputError, match=r"column 'time': expected an ISO 8601 date-time .* "
                                         r"got 'yesterday' at line 4"):
        read_imu(_write(tmp_path, text))


def test_parquet_timestamp_column(tmp_path):
    t = pd.date_range("2025-08-28T10:00:00", periods=4, freq="10ms", tz="UTC")
    pd.DataFrame({"time": t, "ax": [1.0, 2, 3, 4]}).to_parquet(tmp_path / "t.parquet")
    rec = read_imu(tmp_path / "t.parquet")
    np.testing.assert_allclose(np.diff(rec.time), 0.01, atol=1e-6)
    assert rec.time[0] == pytest.approx(t[0].timestamp(), abs=1e-6)


def test_parse_time_rejects_unknown_units():
    with pytest.raises(InputError, match="expected time_unit in"):
        parse_time(np.array([0.0, 1.0]), "fortnights")


def test_time_offset(tmp_path):
    rec = read_imu(_write(tmp_path, "time,ax\n0,1\n1,1\n"), time_offset_s=18.0)
    np.testing.assert_array_equal(rec.time, [18.0, 19.0])


# ---- units, signs, raw counts -------------------------------------------------------------

def test_mg_deg_s_and_mdeg_s(tmp_path):
    text = "time,ax,gx,gy,gz\n0,1000,180,0,-90000\n0.01,500,0,90,0\n"
    p = _write(tmp_path, text)
    rec = read_imu(p, accel_cols="ax", accel_unit="mg", gyro_cols=["gx", "gy", "gz"],
                   gyro_unit="deg/s")
    assert rec.f_b[0, 0] == pytest.approx(G0, rel=1e-15)
    assert rec.omega_ib_b[0, 0] == pytest.approx(np.pi, rel=1e-15)
    rec = read_imu(p, accel_cols="ax", gyro_cols=["gx", "gy", "gz"], gyro_unit="mdeg/s")
    assert rec.omega_ib_b[0, 2] == pytest.approx(-np.pi / 2, rel=1e-15)


def test_minus_name_negates_a_column(tmp_path):
    p = _write(tmp_path, "time,ax,ay,az,gx,gy,gz\n0,1,2,3,4,5,6\n0.01,1,2,3,4,5,6\n")
    rec = read_imu(p, accel_cols="x=ax,y=-ay,z=-az", gyro_cols=["gx", "-gy", "-gz"])
    np.testing.assert_array_equal(rec.f_b[0], [1, -2, -3])
    np.testing.assert_array_equal(rec.omega_ib_b[0], [4, -5, -6])
    assert rec.columns == ("ax", "-ay", "-az")


def test_counts_through_the_thesis_profile(tmp_path):
    # CXL10LP3 on a 10-bit ADC: 512 counts = 0 g, 19.53125 mg per count
    text = "time,cz\n" + "".join(f"{i / 100},{c}\n" for i, c in enumerate([512, 563, 461, 1023, 0]))
    rec = read_imu(_write(tmp_path, text), accel_cols="z=cz", accel_unit="counts",
                   profile="cxl10lp3")
    lsb = 19.53125e-3 * G0
    np.testing.assert_allclose(rec.f_b[:, 0], np.array([0, 51, -51, 511, -512]) * lsb, rtol=1e-15)
    val = validate_record(rec)
    assert val.saturation == {"cz": 2}            # the first and last codes
    np.testing.assert_array_equal(val.saturated[0], [False, False, False, True, True])
    assert "2 sample(s) at full scale" in val.warnings[0]


def test_counts_need_a_profile(tmp_path):
    with pytest.raises(ConfigError, match="expected a sensor profile"):
        read_imu(_write(tmp_path, "time,ax\n0,512\n0.01,512\n"), accel_unit="counts")


def test_user_profile_in_toml(tmp_path):
    toml = tmp_path / "mine.toml"
    toml.write_text('name = "mine"\n[accel]\nrange_g = 2.0\nadc_bits = 12\n'
                    "zero_offset_counts = 2048\nnoise_density_ug_rt_hz = 100.0\n"
                    "bias_instability_mg = 1.0\n")
    rec = read_imu(_write(tmp_path, "time,ax\n0,2048\n0.01,3072\n"), accel_unit="counts",
                   profile=toml)
    np.testing.assert_allclose(rec.f_b[:, 0], [0.0, 1024 * 4 * G0 / 4096], rtol=1e-15)


# ---- malformed lines -----------------------------------------------------------------------

def _walk_like(n=30):
    """Headerless logger lines ax,ay,az [g], gx,gy,gz [deg/s], t_ms, first and last cut."""
    lines = [f"{0.01 * (i % 3):.3f},-0.007,1.011,0.038,-0.160,0.160,{1000 + 6 * i}"
             for i in range(n)]
    lines[0] = lines[0].split(",", 1)[1]          # the logger started mid-line
    lines[-1] = lines[-1].rsplit(",", 1)[0]       # and stopped mid-line
    return "\n".join(lines) + "\n"


def test_truncated_first_and_last_lines_skipped_and_counted(tmp_path):
    p = _write(tmp_path, _walk_like())
    assert sniff_layout(p).n_fields == 7           # the commonest count, not the first line's
    val = load_imu(p, time_col="col7", time_unit="ms", accel_cols="col1,col2,col3",
                   accel_unit="g", gyro_cols=["col4", "col5", "col6"], gyro_unit="deg/s",
                   on_bad_line="skip")
    rec = val.record
    assert rec.n == 28 and rec.row_offset == 2
    assert val.notes[0] == "skipped 2 line(s) of in.csv without 7 fields (lines 1, 30)"
    np.testing.assert_allclose(rec.time, (1006 + 6 * np.arange(28)) * 1e-3, atol=1e-12)


def test_truncated_lines_without_the_policy_are_errors(tmp_path):
    p = _write(tmp_path, _walk_like())
    with pytest.raises(InputError, match=r"column 'col7': expected a value, got an empty field at "
                                         r"line 1"):
        read_imu(p, time_col="col7", accel_cols="col1,col2,col3")


def test_lines_skipped_inside_the_rows_keep_exact_line_numbers(tmp_path):
    rows = [f"{i / 100},1.0" for i in range(10)]
    rows[3] = "0.03"                                # truncated
    rows[7] = "0.07,nan"                            # a real NaN after it
    p = _write(tmp_path, "time,ax\n" + "\n".join(rows) + "\n")
    rec = read_imu(p, on_bad_line="skip")
    assert isinstance(rec, ImuFileRecord) and rec.lines is not None
    with pytest.raises(InputError, match=r"column 'ax': expected a finite number, got nan at "
                                         r"line 9 "):
        validate_record(rec)


def test_short_line_that_empties_only_unread_columns_is_refused(tmp_path):
    text = "time,ax,temp\n0,1,20\n0.01,1\n0.02,1,20\n"
    with pytest.raises(InputError, match=r"line 3: expected 3 fields, got 2 \(a truncated line"):
        read_imu(_write(tmp_path, text), accel_cols="ax")


def test_text_after_skipped_lines_names_its_own_line(tmp_path):
    text = "time,ax\n0,1\n0.01\n0.02,1\n0.03,x\n"
    with pytest.raises(InputError, match=r"column 'ax': expected a number, got 'x' at line 5"):
        read_table(_write(tmp_path, text), on_bad_line="skip")


def test_a_file_without_a_final_line_end_is_warned_about(tmp_path):
    val = load_imu(_write(tmp_path, "time,ax\n0,1\n0.01,1\n0.02,1"))
    assert val.warnings[0] == "in.csv does not end with a line end: its last line (line 4) " \
                              "may be truncated"


# ---- round trip ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["o.csv", "o.csv.gz", "o.parquet"])
def test_write_read_round_trip_is_bit_exact(tmp_path, rng, name):
    n = 500
    rec = ImuRecord(time=np.cumsum(rng.uniform(0.009, 0.011, n)), f_b=rng.normal(size=(n, 3)),
                    omega_ib_b=rng.normal(size=(n, 3)) * 1e-3)
    write_table(tmp_path / name, imu_columns(rec))
    back = read_imu(tmp_path / name, gyro_cols=["gx", "gy", "gz"])
    np.testing.assert_array_equal(back.time, rec.time)
    np.testing.assert_array_equal(back.f_b, rec.f_b)
    np.testing.assert_array_equal(back.omega_ib_b, rec.omega_ib_b)


def test_round_trip_keeps_the_source_time_text(tmp_path):
    p = _write(tmp_path, "t_ms,ax\n1000,1\n1010,2\n1020,3\n")
    rec = read_imu(p, time_col="t_ms", time_unit="ms")
    write_table(tmp_path / "o.csv", imu_columns(rec))
    assert (tmp_path / "o.csv").read_text().splitlines()[1] == "1000,1"


# ---- the real recordings ---------------------------------------------------------------------

@pytest.mark.slow
def test_real_flume_csv(shared_data):
    val = load_imu(shared_data / "flume" / "4021_1.csv", time_col="Time [s]",
                   accel_cols=["z=ACC_Heave_SB [m/s2]"])
    assert val.record.n == 12329 and val.dt == pytest.approx(0.005, abs=1e-9)
    assert val.warnings == [] and val.notes == []   # gravity removed: no unit or frame message


@pytest.mark.slow
def test_real_adis16405_static_gz(shared_data):
    path = shared_data / "static_adis16405" / "adis16405_static_1.csv.gz"
    kw = dict(time_col="time_s", accel_cols="accel_x_g,accel_y_g,accel_z_g",
              gyro_cols=["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"])
    val = load_imu(path, accel_unit="g", gyro_unit="deg/s", profile="adis16405", **kw)
    rec = val.record
    assert rec.n == 1_000_000 and val.dt == pytest.approx(0.01, abs=1e-9)
    assert val.warnings == [] and sum(val.saturation.values()) == 0
    assert np.mean(rec.f_b[:, 2]) == pytest.approx(-1.016 * G0, abs=0.002 * G0)   # FRD, z down
    wrong = load_imu(path, **kw).warnings               # left in the file's g and deg/s
    assert len(wrong) == 2 and "look like g" in wrong[0] and "look like deg/s" in wrong[1]


@pytest.mark.slow
def test_real_walk_raw_imu_csv(shared_data):
    from inscomp.io import read_raw_imu

    path = shared_data / "gnss_imu" / "walk_0827" / "imu_1730.csv"
    val = load_imu(path, time_col="col7", time_unit="ms", accel_cols="col1,col2,col3",
                   accel_unit="g", gyro_cols=["col4", "col5", "col6"], gyro_unit="deg/s",
                   on_bad_line="skip", on_jitter="nominal", profile="icm45686")
    rec = val.record
    assert rec.n == 20455 and rec.row_offset == 2
    ref = read_raw_imu(path, drop_repeats=False).record  # the dedicated reader of that logger
    np.testing.assert_array_equal(rec.f_b, ref.f_b)
    np.testing.assert_array_equal(rec.omega_ib_b, ref.omega_ib_b)
    assert any("6958 sample(s) (34 %) repeat the previous sample" in w for w in val.warnings)
    dropped = validate_record(rec, on_repeat="drop", on_jitter="nominal").record
    np.testing.assert_array_equal(dropped.f_b, read_raw_imu(path).record.f_b)
    assert len(val.warnings) == 2
    assert "z axis (column 'col3') reads +g" in val.warnings[1]          # z up
    assert val.dt == pytest.approx(134.252 / 20454, rel=1e-6)


@pytest.mark.slow
def test_real_walk_sf_file_11_columns(shared_data):
    path = shared_data / "gnss_imu" / "walk_0827" / "imu_1730_sf.csv"
    rec = read_imu(path, time_col="col1", accel_cols="col2,col3,col4", accel_unit="g")
    assert rec.n == 20455 and rec.time[0] == pytest.approx(1756402240.961, abs=1e-6)
