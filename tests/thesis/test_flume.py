"""Real data: heave of a 2D ship section in a wave flume (../shared/data/flume, CC0).

The still-water segment calibrates; the periodic method reconstructs the heave from one
body-fixed vertical accelerometer; the camera-measured heave is the reference (its time
stamps are known to be slightly off, so correlation is not 1 even for a perfect method).
"""

import numpy as np
import pandas as pd
import pytest

from inscomp.io import read_imu
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.pipeline import process
from inscomp.validate import validate_record

# (file, correlation reached, RMS error reached [m]) -- measured, see README
CASES = [("4021_1.csv", 0.905, 0.0051), ("4061_1.csv", 0.945, 0.0054)]


@pytest.mark.parametrize("name,corr_reached,rms_reached", CASES)
def test_periodic_method_reconstructs_the_camera_heave(shared_data, name, corr_reached,
                                                       rms_reached):
    path = shared_data / "flume" / name
    rec = validate_record(read_imu(path, time_col="Time [s]",
                                   accel_cols=["z=ACC_Heave_SB [m/s2]"])).record
    cal = calibrate(rec, segment=(0.0, 20.0))           # still water
    res = process(rec, method="periodic", calibration=cal)
    heave = pd.read_csv(path)["Heave [m]"].to_numpy()
    waves = rec.time - rec.time[0] >= 30.0              # the wave train has arrived
    x = res.x[waves, 0]
    h = heave[waves]
    corr = np.corrcoef(x, h)[0, 1]
    rms = np.sqrt(np.mean((x - h) ** 2))
    assert corr > 0.88                                   # reached corr_reached
    assert rms < 0.55 * np.sqrt(np.mean(h ** 2))         # m; reached rms_reached
    # better than double integration with constant compensation (drift-limited)
    const = process(rec, method="constant", calibration=cal)
    assert rms < 0.6 * np.sqrt(np.mean((const.x[waves, 0] - h) ** 2))
