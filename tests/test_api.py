"""The public API: every name of 0.1 and the names added in 0.2 import from ``inscomp``."""

import pytest

import inscomp

# the public names of inscomp 0.1 (its ``__all__``): they stay importable from the package
NAMES_0_1 = [
    "Calibration", "ConfigError", "GnssRecord", "HarmonicModel", "ImuRecord", "InputError",
    "InscompError", "KalmanModel", "NavOptions", "OnlineProcessor", "ProcessOptions",
    "SensorProfile", "ThesisGains", "calibrate", "cumulative", "dominant_frequency", "fuse",
    "harmonic_periodic", "inspect_file", "kalman_filter", "kalman_smooth", "load_imu",
    "load_profile", "mechanize", "process", "process_online", "read_bag_imu",
    "read_bag_navsatfix", "read_gnss", "read_imu", "read_nmea", "read_table", "read_ubx",
    "smooth", "static_alignment", "steady_state_gain", "thesis_periodic", "validate_record",
    "write_table",
]
NAMES_0_2 = ["navigate", "Validated", "NavResult"]


@pytest.mark.parametrize("name", NAMES_0_1 + NAMES_0_2)
def test_public_names_import_from_the_package(name):
    assert name in inscomp.__all__
    obj = getattr(inscomp, name)
    assert callable(obj) or isinstance(obj, type)


def test_the_version_is_0_2():
    assert inscomp.__version__ == "0.2.0"


def test_importing_the_package_stays_light(cli_process):
    """``import inscomp`` loads no stage (they load on first use of a name)."""
    code = ("import sys, inscomp; heavy = [m for m in ('numpy', 'numba', 'pandas', 'inscomp.io') "
            "if m in sys.modules]; print(','.join(heavy))")
    r = cli_process.python(code)
    assert r.code == 0, r.err
    assert r.out.strip() == ""


def test_reading_and_validating_load_no_kernels(cli_process):
    """The readers and the chunked validation load neither numba nor scipy: a command opens
    its file and starts reading while the kernels load, and a bad path is refused before
    them."""
    code = ("import sys, inscomp.io, inscomp.validate.chunked, inscomp.sensors; "
            "heavy = [m for m in ('numba', 'scipy', 'pandas', 'matplotlib') if m in sys.modules]; "
            "print(','.join(heavy))")
    r = cli_process.python(code)
    assert r.code == 0, r.err
    assert r.out.strip() == ""


def test_the_sensors_package_still_gives_the_allan_names():
    """``AllanResult``, ``AllanStream`` and ``profile_values`` from ``inscomp.sensors`` (imported
    at their first use); ``inscomp.sensors.allan`` is the module."""
    import importlib

    import inscomp.sensors as sensors
    from inscomp.sensors import AllanResult, AllanStream, profile_values

    module = importlib.import_module("inscomp.sensors.allan")
    assert (AllanResult, AllanStream, profile_values) == (
        module.AllanResult, module.AllanStream, module.profile_values)
    assert sensors.allan is module and callable(module.allan)
