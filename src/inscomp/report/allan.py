"""The report of ``inscomp allan``: the Allan deviation per channel and the noise terms read
off it."""

from __future__ import annotations

import numpy as np

from inscomp.constants import G0
from inscomp.report.html import Report, figure

__all__ = ["allan_report"]


def _accel_row(r) -> list:
    return [r.name, f"{r.noise_density / (G0 * 1e-6):.0f}", f"{r.noise_density * 60:.4f}",
            f"{r.bias_instability / (G0 * 1e-6):.1f}", f"{r.tau_min_s:.3g}",
            "—" if not np.isfinite(r.rate_random_walk) else f"{r.rate_random_walk:.2e}"]


def _gyro_row(r) -> list:
    return [r.name, f"{np.rad2deg(r.noise_density) * 60:.3f}",
            f"{np.rad2deg(r.bias_instability) * 3600:.2f}", f"{r.tau_min_s:.3g}",
            "—" if not np.isfinite(r.rate_random_walk) else f"{r.rate_random_walk:.2e}"]


def allan_report(results, folder, *, source: str, fs_hz: float, n: int, title: str | None = None):
    """Write the HTML report of an Allan analysis into ``folder``.

    Parameters
    ----------
    results : list of inscomp.sensors.allan.AllanResult
    folder : str or Path
        A new folder, or one inscomp made (see :mod:`inscomp.outputs`).
    source : str
        The record analysed.
    fs_hz : float
        Its sample rate [Hz].
    n : int
        Its number of samples.
    title : str, optional

    Returns
    -------
    Path
    """
    rep = Report(title or f"inscomp allan — {source}")
    accel = [r for r in results if r.kind == "accel"]
    gyro = [r for r in results if r.kind == "gyro"]
    fig, ax = figure(1, 2 if gyro else 1, width_in=11 if gyro else 6.5, height_in=4.2, sharex=False)
    for r in accel:
        ax[0, 0].loglog(r.taus_s, r.adev, marker=".", label=r.name)
    ax[0, 0].set_ylabel("Allan deviation [m/s²]")
    if gyro:
        for r in gyro:
            ax[0, 1].loglog(r.taus_s, np.rad2deg(r.adev) * 3600, marker=".", label=r.name)
        ax[0, 1].set_ylabel("Allan deviation [deg/h]")
    for a in ax[0]:
        a.set_xlabel("averaging time τ [s]")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    rep.add_figure("allan", fig, "Overlapping Allan deviation per channel")
    note = ("N on the slope −1/2 part, B the floor / 0.664 at τ(B), K on the slope +1/2 part "
            "(— where the record is too short to show it); IEEE Std 952.")
    if accel:
        rep.add_table("Accelerometers", ["channel", "N [µg/√Hz]", "N [m/s/√h]", "B [µg]",
                                         "τ(B) [s]", "K [m/s³/√Hz]"],
                      [_accel_row(r) for r in accel], note="" if gyro else note)
    if gyro:
        rep.add_table("Gyros", ["channel", "N [deg/√h]", "B [deg/h]", "τ(B) [s]",
                                "K [rad/s²/√Hz]"], [_gyro_row(r) for r in gyro], note=note)
    duration_h = n / fs_hz / 3600.0
    rep.add_settings({"source": source, "fs_hz": float(f"{fs_hz:.9g}"), "n": n,
                      "duration_h": round(duration_h, 3)})
    return rep.write(folder)
