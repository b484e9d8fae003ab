"""Real data: heave of a 2D ship section in a wave flume (``flume/`` of the real recordings,
CC0; skipped when absent).

The still-water segment calibrates; each method reconstructs the heave from one body-fixed
vertical accelerometer; the camera-measured heave is the reference (its time stamps are known
to be slightly off, so correlation is not 1 even for a perfect method). Each case is one row
of the README's table: the file (its heave RMS), the method (its correlation and RMS error)
and whether it meets the README's bar (correlation > 0.88, RMS error below 55 % of the heave
RMS), so that a wrong file, method or figure fails.
"""

import numpy as np
import pandas as pd
import pytest

from inscomp.io import read_imu
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.pipeline import process
from inscomp.validate import validate_record

pytestmark = pytest.mark.slow

CORR_MIN = 0.88            # the README's bar: correlation above it ...
RMS_MAX_FRACTION = 0.55    # ... and RMS error below this fraction of the heave RMS

# The README table: file, method, correlation, RMS error [mm], heave RMS [mm], meets the bar.
CASES = [
    ("4021_1.csv", "constant", 0.616, 18.5, 10.6, False),
    ("4021_1.csv", "periodic-thesis", 0.895, 5.2, 10.6, True),
    ("4021_1.csv", "periodic", 0.905, 5.1, 10.6, True),
    ("4061_1.csv", "constant", 0.876, 13.1, 15.0, False),
    ("4061_1.csv", "periodic-thesis", 0.942, 5.6, 15.0, True),
    ("4061_1.csv", "periodic", 0.945, 5.4, 15.0, True),
]
# The table's figures are rounded to 0.001 and to 0.1 mm; these tolerances add a margin of the
# same size and still tell the methods apart (on 4061_1 the thesis law and inscomp's method
# differ by 0.0026 in correlation and 0.23 mm in RMS error).
CORR_TOL = 0.001
MM_TOL = 0.1               # mm


def _heave(path, method):
    """(reconstructed heave, camera heave) [m] once the wave train has arrived (t >= 30 s)."""
    rec = validate_record(read_imu(path, time_col="Time [s]",
                                   accel_cols=["z=ACC_Heave_SB [m/s2]"])).record
    cal = calibrate(rec, segment=(0.0, 20.0))           # s: still water
    res = process(rec, method=method, calibration=cal)
    heave = pd.read_csv(path)["Heave [m]"].to_numpy()
    waves = rec.time - rec.time[0] >= 30.0              # s
    return res.x[waves, 0], heave[waves]


def _rms(x):
    return float(np.sqrt(np.mean(x ** 2)))


@pytest.mark.parametrize("name, method, corr_reached, rms_mm, heave_rms_mm, meets_bar", CASES)
def test_each_method_reconstructs_the_camera_heave_as_measured(shared_data, name, method,
                                                               corr_reached, rms_mm,
                                                               heave_rms_mm, meets_bar):
    path = shared_data / "flume" / name
    x, h = _heave(path, method)
    corr = float(np.corrcoef(x, h)[0, 1])
    rms = _rms(x - h)                                    # m
    assert _rms(h) * 1e3 == pytest.approx(heave_rms_mm, abs=MM_TOL)     # the file's heave
    assert corr == pytest.approx(corr_reached, abs=CORR_TOL)
    assert rms * 1e3 == pytest.approx(rms_mm, abs=MM_TOL)
    assert (corr > CORR_MIN and rms < RMS_MAX_FRACTION * _rms(h)) == meets_bar
    if method != "constant":
        # better than double integration with constant compensation (drift-limited)
        const, _ = _heave(path, "constant")
        assert rms < 0.6 * _rms(const - h)
