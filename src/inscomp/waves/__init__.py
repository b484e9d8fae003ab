"""Sea-state statistics like a wave buoy's: per-window spectra, Hm0, Tp, Tm01, Tm02, Hmax,
H1/3, Tz and directions, in the formats oceanographers read.

Conventions (beyond the package's, :mod:`inscomp`)
==================================================

Vertical
    Heave and vertical acceleration are positive **up** (the ``heave_m`` of ``inscomp
    motion``); an accelerometer's FRD ``z`` (down) enters with its sign changed. A constant
    (gravity, a bias) and a slow trend are removed.
Directions
    The direction the waves come **from**, clockwise from north (degrees true, from
    north/east displacements) or from the vessel's bow (from surge/sway): ``Dp``, ``Dm``.
    Spread is the circular standard deviation ``sqrt(2 (1 - r1))``. Radians inside,
    degrees in ``WAVES.csv`` (``dp_deg``...) and in the netCDF file only.
Spectra
    One-sided variance densities [m^2/Hz] on the Welch bins inside the band, zero below the
    window's cut-off ``f_low``.
Windows
    ``window_s`` long (1200 s default), starting at the record's first sample, every
    ``window_s (1 - overlap)``; a window's time is its first sample's; only whole windows
    are analysed.

Modules
=======

==========================  ===============================================================
``waves.spectra``           :class:`WaveOptions`, windows, Welch, the noise-floor cut-off,
                            the band-limited heave series
``waves.parameters``        moments, the parabolic peak, zero-up-crossing waves
``waves.directional``       ``a1, b1, a2, b2``, Dp, Dm, spread, the MEM distribution
``waves.quality``           per-window quality control: QARTOD's flags (1 pass, 2 not
                            evaluated, 3 suspect, 4 fail) from eight tests
``waves.seastate``          :func:`sea_state` -> :class:`SeaStateResult`; the same of a record
                            pushed in pieces (:class:`SeaStateStream`), in groups of windows
``waves.netcdf``            :func:`write_spectra`: CF netCDF that wavespectra reads
==========================  ===============================================================

Methods, measured accuracy and the comparison with buoys: ``docs/waves.md``.
"""

from inscomp.waves.directional import direction_parameters, fourier_coefficients, mem_distribution
from inscomp.waves.netcdf import to_dataset, write_spectra
from inscomp.waves.parameters import (
    peak_frequency,
    spectral_moments,
    spectral_parameters,
    zero_crossing,
)
from inscomp.waves.quality import (
    QC_FAIL,
    QC_FLAG_MEANINGS,
    QC_FLAG_VALUES,
    QC_LIMITS,
    QC_NOT_EVALUATED,
    QC_PASS,
    QC_SUSPECT,
    QC_TESTS,
)
from inscomp.waves.seastate import (
    DIRECTION_REFERENCES,
    HeavePreview,
    SeaStateResult,
    SeaStateStream,
    concatenate,
    sea_state,
)
from inscomp.waves.spectra import QUANTITIES, WaveOptions, band_series, noise_cutoff

__all__ = ["WaveOptions", "QUANTITIES", "DIRECTION_REFERENCES", "SeaStateResult", "sea_state",
           "SeaStateStream", "HeavePreview",
           "concatenate", "spectral_moments", "peak_frequency", "spectral_parameters",
           "zero_crossing", "fourier_coefficients", "direction_parameters", "mem_distribution",
           "noise_cutoff", "band_series", "to_dataset", "write_spectra", "QC_TESTS",
           "QC_LIMITS", "QC_FLAG_VALUES", "QC_FLAG_MEANINGS", "QC_PASS", "QC_NOT_EVALUATED",
           "QC_SUSPECT", "QC_FAIL"]
