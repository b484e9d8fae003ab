"""Dominant frequency of an accelerometer record by FFT (thesis section 4.3, Fig. 15).

Method (documented choices):

1. each axis has its least-squares straight line removed (bias and slow drift are not the
   periodic motion), then a Hann window applied;
2. the single-sided amplitude spectrum is normalised so that a sinusoid of amplitude ``A``
   shows a peak of height ``A`` (the thesis's "magnitude 3.03" has no stated normalisation
   and cannot be compared);
3. the peak is searched in the band ``[f_min, f_max]`` of the power summed over the axes,
   so all axes share one dominant frequency (and one period ``L``), as in the thesis where
   the period found on x serves every axis;
4. the peak bin is refined by Grandke's interpolation for the Hann window (exact for a
   single tone), then polished by maximising the windowed discrete-time Fourier transform
   around it (safeguarded Newton steps on the analytic first and second derivatives of the
   power, :func:`_polish`; ``tests/thesis/test_spectrum.py`` holds it to scipy's bounded
   Brent search, which it replaced: it spares every command scipy.optimize's import), which
   resolves a frequency to a small fraction of a bin: the thesis's 0.199967 Hz from 60 s of
   data is 0.2 % of the 1/60 Hz bin spacing.

Long records are first low-passed and decimated to a rate of at least ``4 f_max`` (a
third-order CIC filter: three cascaded block means), which keeps the FFT short; what lies
above the new Nyquist frequency, a machine's vibration for instance, is attenuated by
``sinc^3`` before it could fold into the band searched (30 dB at 3/4 of the decimated rate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inscomp.errors import ConfigError, InputError

__all__ = ["Spectrum", "SpectrumAccumulator", "amplitude_spectrum", "dominant_frequency",
           "DEFAULT_F_MAX_HZ"]

_POLISH_MAX = 1 << 17

#: Upper edge [Hz] of the band in which the periodic methods look for the dominant frequency
#: unless told otherwise: the band of the periodic disturbances the thesis has in mind --
#: waves and swell (0.05-0.5 Hz at sea, up to about 1.6 Hz in model-scale flumes), tides,
#: day and night. Acceleration spectra weight high frequencies by omega^2, so a machine's
#: vibration above it would otherwise win although it moves nothing; give a band to look
#: elsewhere.
DEFAULT_F_MAX_HZ = 2.0


@dataclass(frozen=True)
class Spectrum:
    """Result of :func:`dominant_frequency`.

    Attributes
    ----------
    freq_hz : (m,) ndarray
        FFT bin frequencies [Hz].
    amplitude : (m, k) ndarray
        Single-sided amplitude spectrum per axis (unit of the input).
    f0_hz : float
        Dominant frequency [Hz], refined between bins.
    magnitude : (k,) ndarray
        Amplitude of each axis at ``f0_hz`` (unit of the input).
    fs_hz : float
        Sample rate of the input [Hz].
    band_hz : tuple of float
        The band searched.
    """

    freq_hz: np.ndarray
    amplitude: np.ndarray
    f0_hz: float
    magnitude: np.ndarray
    fs_hz: float
    band_hz: tuple

    @property
    def period_s(self) -> float:
        """Period of the dominant frequency [s]."""
        return 1.0 / self.f0_hz

    @property
    def period_samples(self) -> int:
        """Period ``L`` in samples of the input, rounded to the nearest integer."""
        return int(round(self.fs_hz / self.f0_hz))

    def as_dict(self) -> dict:
        """The scalar results, for JSON."""
        return {"f0_hz": self.f0_hz, "period_s": self.period_s,
                "period_samples": self.period_samples,
                "magnitude": [float(m) for m in self.magnitude], "fs_hz": self.fs_hz,
                "band_hz": list(self.band_hz)}


def _windowed(x: np.ndarray, dec: int) -> tuple[np.ndarray, float]:
    """Low-passed and decimated by ``dec`` (third-order CIC), line removed, Hann window:
    ``(k, m)`` axis-major, and the sum of the window, ``(m - 1) / 2``."""
    from inscomp._kernels.accel import decimate_cic3, detrend_hann

    x = np.ascontiguousarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    m = x.shape[0] // dec
    y = np.empty((x.shape[1], m))
    box = np.full(dec, 1.0 / dec)
    decimate_cic3(x, dec, np.convolve(np.convolve(box, box), box), y)
    detrend_hann(y)
    return y, (0.5 * (m - 1) if m > 1 else 1.0)


def _amplitudes(y: np.ndarray, w_sum: float, fs: float):
    # numpy's pocketfft: the same algorithm as scipy.fft for a real transform, without
    # scipy.fft's import (50 ms of every command's start)
    freq = np.fft.rfftfreq(y.shape[1], 1.0 / fs)
    amp = np.abs(np.fft.rfft(y, axis=1))
    amp *= 2.0 / w_sum
    return freq, amp.T


def amplitude_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed single-sided amplitude spectrum of each detrended axis.

    Parameters
    ----------
    x : (n,) or (n, k) ndarray
        Samples.
    fs : float
        Sample rate [Hz].

    Returns
    -------
    freq_hz : (m,) ndarray
    amplitude : (m, k) ndarray
        A sinusoid of amplitude ``A`` at a bin frequency reads ``A``.
    """
    y, w_sum = _windowed(x, 1)
    return _amplitudes(y, w_sum, fs)


def _dtft_power(yw: np.ndarray, f: float, fs: float) -> float:
    """Summed power of the windowed axes ``yw`` ``(k, m)`` at frequency ``f``."""
    m = yw.shape[1]
    c = yw @ np.exp(-2j * np.pi * f / fs * np.arange(m))
    return float(np.sum(np.abs(c) ** 2))


def _dtft_power_d(yw: np.ndarray, n: np.ndarray, f: float, fs: float):
    """The summed power ``P(f)`` of :func:`_dtft_power` and its first two derivatives in
    ``f``: with ``S = sum_n y_n e^{-i theta n}``, ``theta = 2 pi f / fs``, ``S' = -i c S1``
    and ``S'' = -c^2 S2`` (``c = 2 pi / fs``, ``S1, S2`` the sums weighted by ``n``, ``n^2``),
    ``P' = 2 Re(S' S*)`` and ``P'' = 2 Re(S'' S* + |S'|^2)``."""
    e = np.exp(-2j * np.pi * f / fs * n)
    ye = yw * e
    s0 = ye.sum(axis=1)
    s1 = ye @ n
    s2 = ye @ (n * n)
    c = 2.0 * np.pi / fs
    d1 = -1j * c * s1
    d2 = -(c * c) * s2
    p = float(np.sum(np.abs(s0) ** 2))
    dp = float(2.0 * np.sum((d1 * s0.conj()).real))
    ddp = float(2.0 * np.sum((d2 * s0.conj()).real + np.abs(d1) ** 2))
    return p, dp, ddp


def _polish(yw: np.ndarray, f0: float, a: float, b: float, fs: float, tol: float) -> float:
    """The frequency in ``[a, b]`` that maximises the windowed DTFT power, from ``f0``.

    Newton steps on ``P'(f) = 0`` while ``P`` is concave there and the step stays inside
    the bracket; otherwise the next point is the middle of the bracket, which every
    evaluation cuts at its point by the sign of ``P'`` (bisection on ``P'``). Stops once a
    Newton step is below ``tol`` [Hz] (its end point is returned) or the bracket is.
    """
    n = np.arange(yw.shape[1], dtype=np.float64)
    f = min(max(f0, a), b)
    for _ in range(60):
        _, dp, ddp = _dtft_power_d(yw, n, f, fs)
        if dp > 0:
            a = f
        elif dp < 0:
            b = f
        else:
            return f
        if ddp < 0 and a < f - dp / ddp < b:
            step = -dp / ddp
            if abs(step) < tol:
                return f + step
            f += step
        else:
            f = 0.5 * (a + b)
        if b - a < tol:
            return f
    return f


def dominant_frequency(x: np.ndarray, fs: float, *, f_min: float | None = None,
                       f_max: float | None = None) -> Spectrum:
    """Dominant frequency shared by the axes of a record, refined between FFT bins.

    Parameters
    ----------
    x : (n,) or (n, k) ndarray
        Acceleration (any unit) sampled at ``fs``.
    fs : float
        Sample rate [Hz].
    f_min : float, optional
        Lowest frequency searched [Hz]; default two cycles over the record (``2 fs / n``),
        which keeps leakage from the removed trend out.
    f_max : float, optional
        Highest frequency searched [Hz]; default the Nyquist frequency.

    Returns
    -------
    Spectrum

    Raises
    ------
    InputError
        If the record holds fewer than 4 cycles' worth of samples of ``f_min`` or no peak
        lies in the band.
    ConfigError
        If the band is empty.
    """
    x = np.asarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    acc = SpectrumAccumulator(x.shape[1], fs, f_min=f_min, f_max=f_max)
    acc.push(x)
    return acc.result()


#: Records longer than this [samples] are decimated before the FFT.
_DECIMATE_ABOVE = 1 << 18


class SpectrumAccumulator:
    """:func:`dominant_frequency` of a record given chunk by chunk.

    Keeps only what the FFT needs: the record while it is short (up to 2^18 samples), then
    its low-passed, decimated form -- the outputs of the CIC filter are computed as soon
    as their window of samples has arrived, each from the same samples in the same order
    as over the whole record, so that :meth:`result` has the same bits as
    ``dominant_frequency`` of the concatenated chunks, whatever the chunks. Memory: the
    decimated record (``k`` values per ``dec`` samples, 2 bytes per sample of 3 axes at
    100 Hz and the default band) and one chunk.

    Parameters
    ----------
    k : int
        Axes.
    fs, f_min, f_max
        As for :func:`dominant_frequency`.
    """

    def __init__(self, k: int, fs: float, *, f_min: float | None = None,
                 f_max: float | None = None):
        self.k = int(k)
        self.fs = float(fs)
        self.f_min, self.f_max = f_min, f_max
        nyq = 0.5 * self.fs
        hi = nyq if f_max is None else min(float(f_max), nyq)
        self.dec_long = max(1, int(self.fs // (4.0 * hi))) if hi > 0 and np.isfinite(hi) else 1
        self.n = 0
        self.scale = 0.0
        self._raw: list = []            # samples of global indices [b0, b0 + held)
        self.b0 = 0
        self.held = 0
        self.dec = None                 # set when the record turns long
        self.next_out = 0               # next decimated output to compute
        self._out: list = []            # (k, m_i) blocks of decimated outputs

    def push(self, x: np.ndarray) -> None:
        """The next samples ``(m, k)`` (or ``(m,)``)."""
        x = np.asarray(x, dtype=np.float64)
        x = x[:, None] if x.ndim == 1 else x
        m = x.shape[0]
        if not m:
            return
        self.scale = max(self.scale, float(np.max(np.abs(x))))
        self.n += m
        self._raw.append(x)
        self.held += m
        if self.dec is None:
            if self.n <= _DECIMATE_ABOVE:
                return
            self.dec = self.dec_long
        self._decimate(final=False)

    def _weights(self, dec: int) -> np.ndarray:
        box = np.full(dec, 1.0 / dec)
        return np.convolve(np.convolve(box, box), box)

    def _decimate(self, *, final: bool) -> None:
        """Compute the decimated outputs whose window has arrived (all at the end)."""
        from inscomp._kernels.accel import decimate_cic3

        dec = self.dec
        w = self._weights(dec)
        L = w.shape[0]
        half = (L - 1) // 2
        b1 = self.b0 + self.held
        last = self.n // dec - 1 if final else (b1 - L + half) // dec
        if last < self.next_out:
            return
        q = max(0, self.next_out - 2)
        s = q * dec                      # the sub-record starts at a multiple of dec
        buf = np.concatenate(self._raw) if len(self._raw) > 1 else self._raw[0]
        sub = np.ascontiguousarray(buf[s - self.b0:])
        out = np.empty((self.k, sub.shape[0] // dec))
        decimate_cic3(sub, dec, w, out)
        self._out.append(out[:, self.next_out - q:last + 1 - q])
        self.next_out = last + 1
        keep = max(0, self.next_out - 2) * dec
        self._raw = [buf[keep - self.b0:]]
        self.held = buf.shape[0] - (keep - self.b0)
        self.b0 = keep

    def result(self) -> Spectrum:
        """The :class:`Spectrum` of all the samples pushed (see :func:`dominant_frequency`)."""
        n, fs = self.n, self.fs
        if n < 16:
            raise InputError(f"Expected at least 16 samples for a spectrum, got {n}")
        nyq = 0.5 * fs
        lo = 2.0 * fs / n if self.f_min is None else float(self.f_min)
        hi = nyq if self.f_max is None else min(float(self.f_max), nyq)
        if not 0 < lo < hi:
            raise ConfigError(f"Expected 0 < f_min < f_max <= {nyq:g} Hz, got band [{lo:g}, "
                              f"{hi:g}] Hz (a record of {n / fs:g} s resolves frequencies from "
                              f"{2 * fs / n:g} Hz)")
        if self.dec is None:
            self.dec = 1
        self._decimate(final=True)
        y = np.ascontiguousarray(np.concatenate(self._out, axis=1)) if len(self._out) > 1 \
            else np.ascontiguousarray(self._out[0])
        return _dominant(y, fs, self.dec, lo, hi, self.scale)


def _dominant(y: np.ndarray, fs: float, dec: int, lo: float, hi: float,
              scale: float) -> Spectrum:
    """The dominant frequency from the decimated record ``y`` ``(k, m)`` (filtered, not yet
    detrended): line removal and window, FFT, peak, refinement."""
    from inscomp._kernels.accel import detrend_hann

    detrend_hann(y)
    m = y.shape[1]
    w_sum = 0.5 * (m - 1) if m > 1 else 1.0
    fs_d = fs / dec
    freq, amp = _amplitudes(y, w_sum, fs_d)
    norm = 2.0 / w_sum
    band = (freq >= lo) & (freq <= hi)
    if not band.any():
        raise InputError(f"Expected FFT bins in [{lo:g}, {hi:g}] Hz, got none (record too short)")
    power = np.einsum("ij,ij->i", amp, amp)
    idx = np.flatnonzero(band)
    kpk = int(idx[np.argmax(power[idx])])
    if not np.sqrt(power[kpk]) > 1e-12 * max(scale, 1e-300):
        raise InputError(f"Expected a record that varies, got one that is flat in [{lo:g}, "
                         f"{hi:g}] Hz once its straight line is removed (constant values: no "
                         f"dominant frequency to find)")
    df = freq[1] - freq[0]
    # Grandke interpolation for the Hann window on the summed magnitude
    mag = np.sqrt(power)
    if 0 < kpk < mag.size - 1:
        if mag[kpk + 1] >= mag[kpk - 1]:
            a = mag[kpk + 1] / mag[kpk]
            delta = (2.0 * a - 1.0) / (a + 1.0)
        else:
            a = mag[kpk - 1] / mag[kpk]
            delta = -(2.0 * a - 1.0) / (a + 1.0)
    else:
        delta = 0.0
    f0 = min(max(float(freq[kpk] + delta * df), lo), hi)
    if m <= _POLISH_MAX:
        # polish on the windowed DTFT (long records have bins fine enough without it)
        f0 = _polish(y, f0, max(lo, f0 - 0.6 * df), min(hi, f0 + 0.6 * df), fs_d, df * 1e-6)
        ph = np.exp(-2j * np.pi * f0 / fs_d * np.arange(m))
        magnitude = np.abs(y @ ph) * norm
    else:
        # amplitude of the peak bin corrected for the Hann response at the offset delta
        d = abs(delta)
        gain = np.sinc(d) / (1.0 - d * d) if d > 1e-12 else 1.0
        magnitude = amp[kpk] / gain
    return Spectrum(freq_hz=freq, amplitude=amp, f0_hz=f0, magnitude=magnitude, fs_hz=fs,
                    band_hz=(lo, hi))
