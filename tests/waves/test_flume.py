"""Real data: the NTNU flume's regular waves (../shared/data/flume, CC0), heave accelerometers
of a 2D ship section, against the wave maker's period (README table: 4021 T = 1.269 s,
4061 T = 1.158 s). The analysed span is the wave train after t = 30 s (22 s: 17-18 waves),
one 22 s window, band 0.3-3 Hz.

Measured (docs/waves.md): the zero-up-crossing period Tz of the accelerometer-derived heave
is within 1 % of the wave maker's on both records (-0.3 %, +0.9 %); Tp within 1 % on 4021
(+0.2 %) but +2.0 % on 4061, where the flume's own wave probes read +0.8 to +1.3 % (Tz) over
the same span and the 22 s window resolves 0.045 Hz (5 % of the frequency).
"""

import numpy as np
import pytest

from inscomp.waves import WaveOptions, sea_state

NOMINAL_T = {"4021_1": 1.269, "4061_1": 1.158}
OPTIONS = WaveOptions(window_s=22.0, band_hz=(0.3, 3.0))


def _flume(shared_data, name):
    from inscomp.io import read_table

    path = shared_data / "flume" / f"{name}.csv"
    if not path.exists():
        pytest.skip(f"{path} absent")
    df = read_table(path, columns=["Time [s]", "ACC_Heave_SB [m/s2]", "ACC_HEAVE_PS [m/s2]"])
    t = df["Time [s]"].to_numpy()
    a = 0.5 * (df["ACC_Heave_SB [m/s2]"].to_numpy() + df["ACC_HEAVE_PS [m/s2]"].to_numpy())
    keep = t >= 30.0
    return t[keep], a[keep]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(NOMINAL_T))
def test_flume_wave_period_within_one_percent(shared_data, name):
    t, a = _flume(shared_data, name)
    r = sea_state(t, a, quantity="acceleration", options=OPTIONS)
    T = NOMINAL_T[name]
    assert r.n_windows == 1 and r.n_waves[0] >= 16
    assert r.tz_s[0] == pytest.approx(T, rel=0.01)                   # [s]
    # the spectral periods of a regular wave: Tp, Tm01 and Tm02 within 2.5 % (4061: +2.0 %)
    for k in ("tp_s", "tm01_s", "tm02_s"):
        assert getattr(r, k)[0] == pytest.approx(T, rel=0.025), k
    if name == "4021_1":
        assert r.tp_s[0] == pytest.approx(T, rel=0.01)
    # a regular wave: H1/3 is the wave height, Hm0 = 4 std = sqrt(2) H for a sine (20 %)
    assert r.hm0_m[0] == pytest.approx(np.sqrt(2) * r.h13_m[0], rel=0.2)
