"""Table readers, raw counts, validation policies, saturation and sanity checks.

Every reader on small files written here, then on the real recordings of ../shared/data
(skipped when absent). Tolerances are written in the units they bound.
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
from inscomp.sensors.adc import (
    AnalogFrontEnd,
    counts_to_si,
    full_scale,
    saturation_mask,
    spec_with_front_end,
)
from inscomp.sensors.profiles import load_profile
from inscomp.validate import (
    find_stationary,
    load_imu,
    sanity_warnings,
    summarize_time,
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


def test_analog_front_end_gives_the_profile_scale():
    # 5 V reference, 10 bits, 2.5 V at 0 g, 250 mV/g: the cxl10lp3 profile's numbers
    fe = AnalogFrontEnd(vref_v=5.0, adc_bits=10, zero_v=2.5, sensitivity_v_per_unit=0.25)
    spec = load_profile("cxl10lp3").accel
    np.testing.assert_allclose(fe.scale_si_per_count, spec.lsb, rtol=1e-12)
    np.testing.assert_allclose(fe.zero_offset_counts, spec.zero_offset, rtol=1e-12)
    counts = np.array([[512.0, 563, 0]])
    np.testing.assert_allclose(fe.counts_to_si(counts), counts_to_si(counts, spec), rtol=1e-12)
    other = spec_with_front_end(spec, AnalogFrontEnd(vref_v=3.3, adc_bits=12, zero_v=1.65,
                                                     sensitivity_v_per_unit=0.1))
    assert other.lsb[0] == pytest.approx(3.3 / 4096 / 0.1 * G0, rel=1e-12)
    with pytest.raises(ConfigError, match="sensitivity_v_per_unit > 0"):
        AnalogFrontEnd(vref_v=5.0, adc_bits=10, zero_v=2.5, sensitivity_v_per_unit=0.0)


def test_full_scale_of_a_signed_converter_is_the_range():
    spec = load_profile("adis16405").accel      # 14 bits x 3.33 mg > 18 g: the range limits
    lo, hi, lsb = full_scale(spec, ("x",))
    assert hi[0] == pytest.approx(18 * G0) and lo[0] == pytest.approx(-18 * G0)
    mask = saturation_mask(np.array([[18 * G0], [17.9 * G0], [-18 * G0]]), lo, hi, lsb)
    np.testing.assert_array_equal(mask[:, 0], [True, False, True])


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


# ---- validation policies -------------------------------------------------------------------

def _rec(t, f=None, **kw):
    t = np.asarray(t, float)
    return ImuRecord(time=t, f_b=np.arange(t.size, dtype=float) if f is None else f,
                     row_offset=2, **kw)


def test_sort_policy_orders_and_keeps_lines():
    rec = _rec([0, 0.01, 0.03, 0.02, 0.04])
    val = validate_record(rec, on_unsorted="sort")
    np.testing.assert_array_equal(val.record.time, [0, 0.01, 0.02, 0.03, 0.04])
    np.testing.assert_array_equal(val.record.f_b[:, 0], [0, 1, 3, 2, 4])
    assert val.notes == ["sorted 2 sample(s) that were out of time order"]
    np.testing.assert_array_equal(val.record.lines, [2, 3, 5, 4, 6])


def test_drop_policy_keeps_the_first_of_a_repeated_stamp():
    val = validate_record(_rec([0, 0.01, 0.01, 0.02, 0.03]), on_duplicate="drop")
    np.testing.assert_array_equal(val.record.f_b[:, 0], [0, 1, 3, 4])
    assert val.notes == ["dropped 1 sample(s) repeating a time stamp (1 with other values than "
                         "the kept one)"]


def test_jitter_error_names_the_policy_and_nominal_uses_the_mean_step():
    t = np.cumsum(np.r_[0.0, np.tile([0.006, 0.006, 0.009], 30)])
    with pytest.raises(InputError, match=r"got 0.009 s at line 5; the sampling is irregular.*"
                                         r"on_jitter='nominal'"):
        validate_record(_rec(t))
    val = validate_record(_rec(t), on_jitter="nominal")
    assert val.dt == pytest.approx(0.007, abs=1e-12)        # the mean, not the median 0.006
    assert "treated 30 irregular time step(s)" in val.notes[0]


def test_nominal_jitter_still_finds_gaps():
    t = np.r_[np.arange(10) * 0.01 + np.tile([0, 0.004], 5), 0.5 + np.arange(10) * 0.01]
    with pytest.raises(InputError, match="got a gap of"):
        validate_record(_rec(t), on_jitter="nominal")


def test_saturation_policies_and_values_beyond_full_scale():
    f = np.zeros((6, 3))
    f[:, 2] = -G0
    f[2, 0] = 10 * G0                                   # at the +10 g full scale
    rec = ImuRecord(time=np.arange(6) * 0.01, f_b=f, columns=("ax", "ay", "az"), row_offset=2)
    val = validate_record(rec, accel_range=10 * G0)
    assert val.saturation == {"ax": 1, "ay": 0, "az": 0}
    with pytest.raises(InputError, match=r"column 'ax': expected samples inside the full scale .* "
                                         r"at line 4"):
        validate_record(rec, accel_range=10 * G0, on_saturation="error")
    f[3, 1] = 30 * G0                                   # cannot come from a 10 g sensor
    with pytest.raises(InputError, match=r"column 'ay': expected values within .* got 294.2 m/s\^2 "
                                         r"at line 5 .*: the unit or the profile is wrong"):
        validate_record(ImuRecord(time=np.arange(6) * 0.01, f_b=f, columns=("ax", "ay", "az"),
                                  row_offset=2), profile="cxl10lp3")


def _at_rest(scale=1.0, z=-1.0, n=3000, fs=100.0, seed=3, gyro=None):
    rng = np.random.default_rng(seed)
    f = rng.normal(0, 0.002 * G0, (n, 3))
    f[:, 2] += z * G0
    return ImuRecord(time=np.arange(n) / fs, f_b=f * scale, omega_ib_b=gyro)


def test_unit_sanity_says_g_and_mg():
    w = sanity_warnings(_at_rest(scale=1 / G0))                # g read as m/s^2
    assert len(w) == 1 and "the data look like g: use --accel-unit g" in w[0]
    w = sanity_warnings(_at_rest(scale=1000 / G0))             # mg read as m/s^2
    assert len(w) == 1 and "the data look like mg" in w[0]
    w = sanity_warnings(_at_rest(scale=G0), accel_unit="g")    # m/s^2 read as g
    assert len(w) == 1 and "the data look like m/s2" in w[0]
    assert sanity_warnings(_at_rest()) == []


def test_frame_sanity_says_z_up():
    w = sanity_warnings(_at_rest(z=+1.0))
    assert len(w) == 1 and "not FRD" in w[0] and "--accel-cols x=ax,y=-ay,z=-az" in w[0]


def test_gyro_and_time_unit_sanity():
    bias = np.tile([0.4, -0.42, -0.29], (3000, 1))             # deg/s read as rad/s
    w = sanity_warnings(_at_rest(gyro=bias))
    assert len(w) == 1 and "gyros read 0.6485 rad/s" in w[0] and "deg/s" in w[0]
    rec = _at_rest()
    slow = ImuRecord(time=rec.time * 1000, f_b=rec.f_b)        # ms read as s
    w = sanity_warnings(slow)
    assert len(w) == 1 and "the time looks like ms: use --time-unit ms" in w[0]


def test_sanity_is_silent_where_gravity_is_absent_by_design(tmp_path):
    from inscomp.sim.thesis import simulate

    for scenario in ("thesis-stationary", "thesis-oscillating"):
        s = simulate(scenario, seed=1)
        write_table(tmp_path / "s.csv", s.columns)
        assert validate_record(read_imu(tmp_path / "s.csv")).warnings == []


def test_stationary_segments_found():
    rec = _at_rest(n=6000)
    f = rec.f_b.copy()
    f[2000:4000] += np.sin(np.arange(2000) / 5.0)[:, None] * 2.0   # 20 s of motion
    st = find_stationary(rec.time, f)
    np.testing.assert_array_equal(st.segments, [[0, 2000], [4000, 6000]])
    assert st.magnitude == pytest.approx(G0, rel=2e-3)
    assert st.z_sign == -1.0


def test_summarize_time_counts_without_raising():
    t = np.r_[0, 0.01, 0.02, 0.02, 0.01, 0.03, 0.08, np.nan, 0.09]
    s = summarize_time(t)
    assert (s.non_monotonic, s.duplicates, s.gaps, s.non_finite) == (1, 1, 2, 1)
    assert s.missing_samples == 5 and s.largest_gap_s == pytest.approx(0.05)


def test_unknown_policy():
    with pytest.raises(InputError, match=r"Expected on_jitter in \('error', 'nominal'\), got 'x'"):
        validate_record(_rec([0, 0.01]), on_jitter="x")


# ---- the real recordings ---------------------------------------------------------------------

def test_real_flume_csv(shared_data):
    val = load_imu(shared_data / "flume" / "4021_1.csv", time_col="Time [s]",
                   accel_cols=["z=ACC_Heave_SB [m/s2]"])
    assert val.record.n == 12329 and val.dt == pytest.approx(0.005, abs=1e-9)
    assert val.warnings == [] and val.notes == []   # gravity removed: no unit or frame message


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


def test_real_walk_sf_file_11_columns(shared_data):
    path = shared_data / "gnss_imu" / "walk_0827" / "imu_1730_sf.csv"
    rec = read_imu(path, time_col="col1", accel_cols="col2,col3,col4", accel_unit="g")
    assert rec.n == 20455 and rec.time[0] == pytest.approx(1756402240.961, abs=1e-6)
