"""The thesis pipeline as one call: filter -> integrate -> compensate.

:func:`process` is a thin chain over the plain functions of :mod:`inscomp.thesis.kalman`,
:mod:`inscomp.thesis.integrate`, :mod:`inscomp.thesis.compensate`,
:mod:`inscomp.thesis.harmonic` and :mod:`inscomp.thesis.spectrum`. Methods:

``"none"``
    Kalman-filtered acceleration double-integrated (thesis Fig. 10).
``"constant"``
    ... with the constant drift gains of a calibration (eq. 10-14, Fig. 11-14); needs one.
``"periodic-thesis"``
    ... with the thesis's periodic law (eq. 15-16, Table 2 gains by default, Fig. 16-18), on
    top of the constant gains when a calibration is given.
``"periodic"``
    inscomp's harmonic-resonator Kalman filter (:mod:`inscomp.thesis.harmonic`) on the
    (unfiltered) acceleration; a calibration gives it the initial bias and the noise.

The sensor is assumed not to rotate (the thesis's setting): gravity, if the axes see it, is
a constant part of the bias. Rotating sensors need the strapdown navigation.

The periodic methods need the dominant frequency; offline it comes from the FFT of the
whole record (:func:`inscomp.thesis.spectrum.dominant_frequency`), or it is given (``f0_hz``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from inscomp.errors import ConfigError
from inscomp.records import ImuRecord
from inscomp.thesis.calibration import Calibration, default_kalman
from inscomp.thesis.compensate import DriftState, ThesisGains, ThesisLawState, run_drift, run_law
from inscomp.thesis.harmonic import harmonic_periodic, model_for
from inscomp.thesis.integrate import rule_code
from inscomp.thesis.kalman import (
    MODELS,
    KalmanModel,
    kalman_filter,
    new_state,
    noise_variance_moving,
    tune_q,
)
from inscomp.thesis.spectrum import DEFAULT_F_MAX_HZ, Spectrum, dominant_frequency

__all__ = ["METHODS", "ProcessOptions", "ProcessResult", "process", "check_f0"]

METHODS = ("none", "constant", "periodic-thesis", "periodic")
#: Longest period [samples] of the periodic methods (their data table holds one period: a
#: day at 100 Hz is 8.6e6).
MAX_PERIOD_SAMPLES = 10 ** 7


@dataclass(frozen=True, kw_only=True)
class ProcessOptions:
    """Settings of :func:`process` (every one is recorded in the result and the report).

    Parameters
    ----------
    rule : {"rectangular", "trapezoidal", "simpson"}
        Integration rule of the thesis methods.
    kalman_model : {"random-walk", "constant-jerk"}
        Denoising model when no calibration gives one.
    cutoff_hz : float, optional
        Denoising bandwidth [Hz] when no calibration gives one (default 5 % of the rate).
    f0_hz : float, optional
        Dominant frequency [Hz] for the periodic methods; default: found by FFT.
    band_hz : (float, float), optional
        Band searched for the dominant frequency [Hz]; default two cycles over the record
        up to ``min(DEFAULT_F_MAX_HZ, Nyquist)`` (2 Hz: the wave band, see
        :data:`inscomp.thesis.spectrum.DEFAULT_F_MAX_HZ`).
    gains : ThesisGains, optional
        Thesis law gains; default Table 2.
    harmonics : int
        Harmonics of the resonator filter.
    amp_bandwidth_ratio : float
        Its amplitude tracking bandwidth as a fraction of ``f0``.
    bias_bandwidth_hz : float
        Its bias tracking bandwidth [Hz].
    keep_filtered : bool
        Return the filtered acceleration (memory: 8 bytes per sample and axis).
    tune_q : bool
        Tune the denoising filter's process noise on the record by maximum likelihood
        (:func:`inscomp.thesis.kalman.tune_q`, offline), keeping ``r`` from the calibration.
    """

    rule: str = "trapezoidal"
    kalman_model: str = "random-walk"
    cutoff_hz: float | None = None
    f0_hz: float | None = None
    band_hz: tuple | None = None
    gains: ThesisGains | None = None
    harmonics: int = 3
    amp_bandwidth_ratio: float = 1.0
    bias_bandwidth_hz: float = 0.005
    keep_filtered: bool = False
    tune_q: bool = False

    def __post_init__(self):
        rule_code(self.rule)
        if self.kalman_model not in MODELS:
            raise ConfigError(f"Expected kalman_model in {sorted(MODELS)}, got "
                              f"{self.kalman_model!r}")
        if self.f0_hz is not None and not self.f0_hz > 0:
            raise ConfigError(f"Expected f0_hz > 0, got {self.f0_hz}")
        if self.band_hz is not None and not (len(self.band_hz) == 2
                                             and 0 < self.band_hz[0] < self.band_hz[1]):
            raise ConfigError(f"Expected band_hz = (f_min, f_max) with 0 < f_min < f_max, got "
                              f"{self.band_hz}")
        if not self.amp_bandwidth_ratio > 0 or not self.bias_bandwidth_hz > 0:
            raise ConfigError("Expected amp_bandwidth_ratio > 0 and bias_bandwidth_hz > 0")


@dataclass
class ProcessResult:
    """What :func:`process` computed.

    Attributes
    ----------
    method : str
    axes : tuple of str
    dt : float
        Sample interval [s].
    v : (n, k) ndarray
        Velocity [m/s].
    x : (n, k) ndarray
        Position [m] (relative to the start for none/constant, to the mean position for the
        periodic methods).
    a_filtered : (n, k) ndarray or None
        Filtered acceleration [m/s^2] (``keep_filtered``).
    spectrum : Spectrum or None
        Dominant-frequency analysis (periodic methods).
    settings : dict
        Every parameter used, for the report and for reproducing the run.
    """

    method: str
    axes: tuple
    dt: float
    v: np.ndarray
    x: np.ndarray
    a_filtered: np.ndarray | None = None
    spectrum: Spectrum | None = None
    settings: dict = field(default_factory=dict)


def _kalman_for(record: ImuRecord, dt: float, cal: Calibration | None,
                opts: ProcessOptions) -> KalmanModel:
    if cal is not None:
        km = cal.kalman()
    else:
        km = default_kalman(noise_variance_moving(record.f_b), dt, opts.kalman_model,
                            opts.cutoff_hz)
    if opts.tune_q:
        _, r = km.arrays(len(record.axes))
        q = [tune_q(record.f_b[:, j], dt, float(r[j]), km.model) for j in range(len(record.axes))]
        km = KalmanModel(model=km.model, q=tuple(q), r=tuple(float(v) for v in r))
    return km


def check_f0(f0_hz: float, dt: float, duration_s: float | None = None) -> float:
    """A given dominant frequency that the periodic methods can use at interval ``dt``.

    Raises
    ------
    ConfigError
        If ``f0_hz`` is not below the Nyquist frequency ``0.5 / dt`` (a period of fewer than
        two samples: the thesis law's table would have one row and blow up), or gives a
        period longer than the record (``duration_s``), whose data table could never fill.
    """
    f0 = float(f0_hz)
    nyq = 0.5 / dt
    if not (np.isfinite(f0) and 0 < f0 < nyq):
        raise ConfigError(f"Expected --f0-hz between 0 and the Nyquist frequency {nyq:g} Hz of "
                          f"the record (sampled at {1.0 / dt:g} Hz), got {f0:g}")
    if duration_s is not None and 1.0 / f0 > duration_s:
        raise ConfigError(f"Expected --f0-hz of at least {1.0 / duration_s:.4g} Hz (one period "
                          f"within the {duration_s:g} s of the record), got {f0:g}")
    if 1.0 / (f0 * dt) > MAX_PERIOD_SAMPLES:
        raise ConfigError(f"Expected --f0-hz of at least {1.0 / (MAX_PERIOD_SAMPLES * dt):.4g} Hz "
                          f"(a period of at most {MAX_PERIOD_SAMPLES:.0e} samples, the size of "
                          f"the periodic data table), got {f0:g}")
    return f0


def _f0(a: np.ndarray, dt: float, opts: ProcessOptions) -> tuple[float, Spectrum | None]:
    if opts.f0_hz is not None:
        return check_f0(opts.f0_hz, dt, a.shape[0] * dt), None
    fs = 1.0 / dt
    lo, hi = (None, min(DEFAULT_F_MAX_HZ, 0.5 * fs)) if opts.band_hz is None else opts.band_hz
    spec = dominant_frequency(a, fs, f_min=lo, f_max=hi)
    return spec.f0_hz, spec


def process(record: ImuRecord, *, method: str = "periodic", dt: float | None = None,
            calibration: Calibration | None = None,
            options: ProcessOptions | None = None) -> ProcessResult:
    """Velocity and position of a (validated) record by one compensation method.

    Parameters
    ----------
    record : ImuRecord
        Uniformly sampled accelerations (see :func:`inscomp.validate.policies.validate_record`).
    method : {"none", "constant", "periodic-thesis", "periodic"}
    dt : float, optional
        Sample interval [s]; default the record's median step.
    calibration : Calibration, optional
        From :func:`inscomp.thesis.calibration.calibrate` on a stationary record (required by
        ``"constant"``).
    options : ProcessOptions, optional

    Returns
    -------
    ProcessResult

    Raises
    ------
    ConfigError
        Unknown method, ``"constant"`` without a calibration, or a calibration for other axes.
    """
    if method not in METHODS:
        raise ConfigError(f"Expected method in {METHODS}, got {method!r}")
    opts = ProcessOptions() if options is None else options
    dt = record.dt if dt is None else float(dt)
    k = len(record.axes)
    cal = None if calibration is None else calibration.for_axes(record.axes)
    if method == "constant" and cal is None:
        raise ConfigError("method 'constant' needs a calibration from a stationary record "
                          "(inscomp calibrate, then --calibration CAL.json)")
    settings: dict = {"method": method, "dt_s": dt, "n": record.n, "axes": list(record.axes),
                      "options": {k_: (asdict(v) if isinstance(v, ThesisGains) else v)
                                  for k_, v in asdict(opts).items()},
                      "calibration": None if cal is None else cal.to_dict()}
    z = record.f_b
    if method == "periodic":
        r = np.asarray(cal.noise_var) if cal is not None else noise_variance_moving(z)
        f0, spec = _f0(z, dt, opts)
        # without a calibration the first sample is the (causal) bias guess; its
        # uncertainty (sigma_bias0 = 0.5 m/s^2) lets the filter correct it
        bias0 = cal.bias if cal is not None else z[0]
        model = model_for(f0, r, dt, harmonics=opts.harmonics,
                          amp_bandwidth_hz=opts.amp_bandwidth_ratio * f0,
                          bias_bandwidth_hz=opts.bias_bandwidth_hz, bias0=bias0)
        v, x, _, _ = harmonic_periodic(z, dt, model, keep_bias=False)
        settings["harmonic_model"] = asdict(model)
        settings["f0_hz"] = f0
        a_f = None
        if opts.keep_filtered:
            a_f, _ = kalman_filter(z, dt, _kalman_for(record, dt, cal, opts))
        return ProcessResult(method, record.axes, dt, v, x, a_f, spec, settings)

    params = _kalman_for(record, dt, cal, opts)
    q, r = params.arrays(k)
    settings["kalman"] = {"model": params.model, "q": q.tolist(), "r": r.tolist()}
    if cal is not None:
        d_v, d_p = cal.gains(dt)
    else:
        d_v = d_p = np.zeros(k)
    settings["d_v"] = list(map(float, d_v))
    settings["d_p"] = list(map(float, d_p))
    if method in ("none", "constant"):
        v = np.empty_like(z)
        x = np.empty_like(z)
        gv, gp = (d_v, d_p) if method == "constant" else (np.zeros(k), np.zeros(k))
        a_out = np.empty_like(z) if opts.keep_filtered else None
        run_drift(z, dt, params, new_state(k, params, dt), opts.rule, gv, gp, DriftState.new(k),
                  v, x, a_out)
        return ProcessResult(method, record.axes, dt, v, x, a_out, None, settings)
    # periodic-thesis: the FFT of the measured acceleration (the denoising filter leaves the
    # band searched untouched), then the filter and the law in one pass
    f0, spec = _f0(z, dt, opts)
    period = int(round(1.0 / (f0 * dt)))
    gains = opts.gains if opts.gains is not None else ThesisGains.table2(record.axes)
    settings["f0_hz"] = f0
    settings["period_samples"] = period
    settings["gains"] = asdict(gains)
    v = np.empty_like(z)
    x = np.empty_like(z)
    run_law(z, dt, params, new_state(k, params, dt), opts.rule, period, gains, d_v, d_p,
            ThesisLawState.new(k, period), v, x)
    a_f = kalman_filter(z, dt, params)[0] if opts.keep_filtered else None
    return ProcessResult(method, record.axes, dt, v, x, a_f, spec, settings)
