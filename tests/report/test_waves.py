"""report.waves.fig_heave: the heave of every window, a line or an envelope, stopping at the
gaps between parts; the window drawn sample by sample is the preview's."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from inscomp.report.waves import fig_heave  # noqa: E402
from inscomp.waves import WaveOptions, concatenate, sea_state  # noqa: E402

FS = 4.0  # Hz
OPTS = WaveOptions(window_s=60.0, segment_s=20.0)


def _parts(heave_limit):
    res = []
    for i, start in enumerate((0.0, 1000.0)):      # two parts, 760 s apart
        t = start + np.arange(960) / FS
        z = (0.2 + 0.1 * i) * np.sin(2 * np.pi * 0.12 * t)
        res.append(sea_state(t, z, options=OPTS, heave_limit=heave_limit))
    return concatenate(res)


@pytest.mark.parametrize("heave_limit", [None, 0])
def test_the_heave_stops_at_the_gap_between_parts(heave_limit):
    """With every window's heave (a line) or only the preview (an envelope), the top panel
    has no value between the parts (a NaN where the line or the band breaks), and the
    bottom panel draws the preview's window: the largest Hm0, in the second part."""
    import matplotlib.pyplot as plt

    res = _parts(heave_limit)
    assert (res.heave_m is None) == (heave_limit == 0)
    fig = fig_heave(res)
    top, bottom = fig.axes[0], fig.axes[1]
    if heave_limit is None:
        x, y = top.lines[0].get_xdata(), top.lines[0].get_ydata()
        assert np.count_nonzero(np.isnan(y)) == 1    # one break: the line stops at the gap
    else:
        path = top.collections[0].get_paths()
        x = np.concatenate([p.vertices[:, 0] for p in path])
        y = np.concatenate([p.vertices[:, 1] for p in path])
        assert len(path) == 2                       # one band per part
    x = np.asarray(x, float)
    between = (x > 240.0 / 3600.0 + 1e-9) & (x < 1000.0 / 3600.0 - 1e-9)   # h
    assert not np.isfinite(np.asarray(y, float)[between]).any()
    i = int(np.flatnonzero(res.start_s == res.heave_preview.shown_start_s)[0])
    assert res.start_s[i] >= 1000.0                 # the larger sea, in the second part
    np.testing.assert_array_equal(bottom.lines[0].get_ydata(), res.heave_preview.samples)
    plt.close(fig)
