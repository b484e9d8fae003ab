"""Constant drift calibration from a stationary record (thesis eq. 10-14, Table 1).

The thesis compensates velocity and position once per sample (eq. 12 and 14)::

    v[k+1] = v[k] + I_a[k] + d_v          (I_a: integral of a over the step)
    x[k+1] = x[k] + I_v[k] + d_p          (I_v: integral of the compensated v)

so ``d_v`` [m/s per step] and ``d_p`` [m per step] are per-step gains. Our reading of the
bars in eq. 11-14: ``v-bar[k+1]`` is the velocity after the integration step and before the
compensation of that step, integrated from the *compensated* ``v[k]`` (the compensation is
fed back, "on-line"); otherwise a constant ``d_p`` could not cancel the quadratic growth of
an uncompensated velocity integral.

Calibration, from a record in which the sensor does not move:

1. the noise variance ``r`` per axis (line removed) and the denoising filter (section 2);
2. the filtered acceleration is integrated without compensation; ``d_v`` is minus the
   least-squares slope of that velocity per step (the thesis's Table 1 velocity bias,
   about -0.0013 m/s per 0.01 s step, i.e. a bias of 0.13 m/s^2);
3. with ``d_v`` applied, the velocity is integrated to position; ``d_p`` is minus the
   least-squares slope of that position per step (Table 1's distance bias).

Equivalently ``bias = -d_v / dt`` [m/s^2] and ``velocity_offset = -d_p / dt`` [m/s]; these
are what the JSON file stores beside the per-step gains, so a calibration made at one rate
applies at another (gains are rescaled to the new step).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from inscomp.constants import G0
from inscomp.errors import ConfigError, InputError
from inscomp.records import DT_STEPS, ImuRecord, nominal_dt
from inscomp.thesis.compensate import constant
from inscomp.thesis.integrate import rule_code
from inscomp.thesis.kalman import KalmanModel, kalman_filter, q_for_cutoff

__all__ = ["Calibration", "Calibrator", "calibrate", "default_kalman", "parse_segment",
           "DEFAULT_CUTOFF_RATIO", "MAX_BIAS_M_S2", "SUM_BLOCK"]

#: Largest accelerometer bias [m/s^2] a calibration may hold (16 g: the widest full scale of
#: common MEMS accelerometers; gravity on an axis is part of the bias in the thesis pipeline).
MAX_BIAS_M_S2 = 16 * G0
#: Largest residual velocity [m/s] at rest that ``d_p`` may remove.
MAX_VELOCITY_OFFSET_M_S = 10.0
#: A residual velocity at rest (``-d_p / dt``) more than this many times what the segment's
#: white noise explains (``sqrt(r dt T / 3)``: the mean over ``T`` of the velocity random
#: walk the noise makes) is warned about: the bias moved during the record.
DRIFT_WARN_RATIO = 10.0

#: Default bandwidth of the denoising filter as a fraction of the sample rate (5 Hz at 100 Hz).
DEFAULT_CUTOFF_RATIO = 0.05
#: Smallest noise variance used by the filter [m^2/s^4].
NOISE_FLOOR = 1e-12
_VERSION = 1


def default_kalman(r: np.ndarray, dt: float, model: str = "random-walk",
                   cutoff_hz: float | None = None) -> KalmanModel:
    """Denoising filter with noise ``r`` and its -3 dB point at ``cutoff_hz``.

    Parameters
    ----------
    r : (k,) ndarray
        Measurement variance per axis [m^2/s^4].
    dt : float
        Sample interval [s].
    model : {"random-walk", "constant-jerk"}
    cutoff_hz : float, optional
        Bandwidth [Hz]; default ``DEFAULT_CUTOFF_RATIO / dt``.
    """
    fc = DEFAULT_CUTOFF_RATIO / dt if cutoff_hz is None else cutoff_hz
    # noise-free (simulated) data: a floor of (1 um/s^2)^2 keeps the Riccati equation regular
    r = np.maximum(np.asarray(r, dtype=np.float64), NOISE_FLOOR)
    q = [q_for_cutoff(fc, dt, float(ri), model) for ri in r]
    return KalmanModel(model=model, q=tuple(q), r=tuple(float(x) for x in r))


@dataclass(frozen=True, kw_only=True)
class Calibration:
    """Constant drift gains and noise of a sensor, from a stationary record.

    Parameters
    ----------
    axes : tuple of str
        Axis names the gains belong to (``"x"``, ``"y"``, ``"z"``).
    dt : float
        Sample interval [s] the per-step gains refer to.
    d_v : tuple of float
        Velocity drift gain per axis [m/s per step] (eq. 12).
    d_p : tuple of float
        Position drift gain per axis [m per step] (eq. 14).
    noise_var : tuple of float
        White-noise variance per axis [m^2/s^4] (the filter's ``r``).
    kalman_model : str
        Denoising model used during calibration.
    kalman_q : tuple of float
        Its process noise per axis (see :class:`~inscomp.thesis.kalman.KalmanModel`).
    rule : str
        Integration rule used during calibration.
    duration_s : float
        Length of the stationary segment [s].
    segment_s : tuple of float
        Start and end [s, from the first sample of the file] of the segment used.
    source : str
        The file it came from.
    """

    axes: tuple
    dt: float
    d_v: tuple
    d_p: tuple
    noise_var: tuple
    kalman_model: str = "random-walk"
    kalman_q: tuple = ()
    rule: str = "trapezoidal"
    duration_s: float = float("nan")
    segment_s: tuple = ()
    source: str = ""
    notes: tuple = field(default=())

    def __post_init__(self):
        k = len(self.axes)
        if k < 1 or any(a not in ("x", "y", "z") for a in self.axes):
            raise ConfigError(f"Expected axes from x, y, z, got {self.axes}")
        for name in ("d_v", "d_p", "noise_var"):
            vals = getattr(self, name)
            if len(vals) != k or not all(math.isfinite(float(v)) for v in vals):
                raise ConfigError(f"Expected {k} finite values in {name}, got {vals}")
            object.__setattr__(self, name, tuple(float(v) for v in vals))
        if not (math.isfinite(self.dt) and 1e-6 <= self.dt <= 10.0):
            raise ConfigError(f"Expected dt between 1e-6 and 10 s, got {self.dt:g}")
        bias = [-v / self.dt for v in self.d_v]
        if any(abs(b) > MAX_BIAS_M_S2 for b in bias):
            raise ConfigError(f"Expected d_v giving an accelerometer bias within +/- "
                              f"{MAX_BIAS_M_S2:.1f} m/s^2 (16 g), got d_v = {list(self.d_v)} "
                              f"({', '.join(f'{b:.4g}' for b in bias)} m/s^2 at dt = "
                              f"{self.dt:g} s)")
        vel = [-p / self.dt for p in self.d_p]
        if any(abs(v) > MAX_VELOCITY_OFFSET_M_S for v in vel):
            raise ConfigError(f"Expected d_p giving a velocity offset within +/- "
                              f"{MAX_VELOCITY_OFFSET_M_S:g} m/s at rest, got d_p = "
                              f"{list(self.d_p)} ({', '.join(f'{v:.4g}' for v in vel)} m/s)")
        if any(not 0 <= v <= MAX_BIAS_M_S2 ** 2 for v in self.noise_var):
            raise ConfigError(f"Expected noise_var between 0 and {MAX_BIAS_M_S2 ** 2:.4g} "
                              f"(m/s^2)^2, got {list(self.noise_var)}")
        from inscomp.thesis.kalman import model_code

        model_code(self.kalman_model)
        rule_code(self.rule)
        object.__setattr__(self, "axes", tuple(self.axes))
        object.__setattr__(self, "kalman_q", tuple(float(v) for v in self.kalman_q))
        object.__setattr__(self, "segment_s", tuple(float(v) for v in self.segment_s))
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def bias(self) -> np.ndarray:
        """Accelerometer bias per axis [m/s^2] (``-d_v / dt``)."""
        return -np.asarray(self.d_v) / self.dt

    @property
    def velocity_offset(self) -> np.ndarray:
        """Residual velocity per axis [m/s] that ``d_p`` removes (``-d_p / dt``)."""
        return -np.asarray(self.d_p) / self.dt

    def kalman(self) -> KalmanModel:
        """The denoising filter the calibration used (noise from the stationary record)."""
        return KalmanModel(model=self.kalman_model, q=self.kalman_q, r=self.noise_var)

    def for_axes(self, axes) -> Calibration:
        """The calibration restricted (and ordered) to ``axes``; raises if one is missing."""
        missing = [a for a in axes if a not in self.axes]
        if missing:
            raise ConfigError(f"Expected a calibration for axes {list(axes)}, it holds "
                              f"{list(self.axes)} (missing {missing})")
        idx = [self.axes.index(a) for a in axes]
        pick = lambda t: tuple(t[i] for i in idx) if t else t  # noqa: E731
        return Calibration(axes=tuple(axes), dt=self.dt, d_v=pick(self.d_v), d_p=pick(self.d_p),
                           noise_var=pick(self.noise_var), kalman_model=self.kalman_model,
                           kalman_q=pick(self.kalman_q), rule=self.rule,
                           duration_s=self.duration_s, segment_s=self.segment_s,
                           source=self.source, notes=self.notes)

    def gains(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-step gains ``d_v``, ``d_p`` for data sampled every ``dt`` [s].

        The calibrated bias and velocity offset are physical; the gains scale with the step.
        """
        s = dt / self.dt
        return np.asarray(self.d_v) * s, np.asarray(self.d_p) * s

    # -- JSON --------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = asdict(self)
        d = {"format": "inscomp-calibration", "version": _VERSION, **d}
        d["bias_m_s2"] = self.bias.tolist()
        d["velocity_offset_m_s"] = self.velocity_offset.tolist()
        return d

    def save(self, path) -> Path:
        """Write the calibration as JSON (atomically)."""
        from inscomp.outputs import atomic_path

        path = Path(path)
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path) -> Calibration:
        """Read a calibration JSON file.

        Raises
        ------
        ConfigError
            If the file is missing, not JSON, or not a valid calibration.
        """
        path = Path(path)
        try:
            d = json.loads(path.read_text())
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such calibration file") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: not a calibration JSON file: {exc}") from None
        if not isinstance(d, dict) or d.get("format") != "inscomp-calibration":
            raise ConfigError(f"{path}: expected an inscomp calibration (\"format\": "
                              f"\"inscomp-calibration\"), got {type(d).__name__}")
        if d.get("version") != _VERSION:
            raise ConfigError(f"{path}: expected calibration version {_VERSION}, got "
                              f"{d.get('version')}")
        fields = {f for f in cls.__dataclass_fields__}
        kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items() if k in fields}
        required = {"axes", "dt", "d_v", "d_p", "noise_var"}
        missing = sorted(required - set(kw))
        if missing:
            raise ConfigError(f"{path}: expected keys {missing} in the calibration")
        try:
            return cls(**kw)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: {exc}") from None


def parse_segment(text: str | None) -> tuple[float, float] | None:
    """Parse ``START:END`` [s]; either side may be empty (record start / end)."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise ConfigError(f"Expected a segment START:END in seconds, got {text!r}")
    try:
        start = float(parts[0]) if parts[0].strip() else 0.0
        end = float(parts[1]) if parts[1].strip() else math.inf
    except ValueError:
        raise ConfigError(f"Expected a segment START:END in seconds, got {text!r}") from None
    if not end > start >= 0:
        raise ConfigError(f"Expected 0 <= START < END in segment, got {text!r}")
    return start, end


def calibrate(record: ImuRecord, *, segment: tuple[float, float] | None = None,
              kalman: KalmanModel | None = None, model: str = "random-walk",
              cutoff_hz: float | None = None, rule: str = "trapezoidal",
              min_duration_s: float = 5.0) -> Calibration:
    """Constant drift gains ``d_v``, ``d_p`` and noise from a stationary record.

    The record is one chunk of :class:`Calibrator`, which computes the same numbers from
    the record given in chunks of any size, in three passes (what ``inscomp calibrate``
    runs on a file).

    Parameters
    ----------
    record : ImuRecord
        Validated samples; only ``segment`` of them is used.
    segment : (float, float), optional
        Start and end [s] from the first sample (end may be ``inf``); default all.
    kalman : KalmanModel, optional
        Denoising filter; default: ``r`` from the segment, ``q`` for ``cutoff_hz``.
    model : {"random-walk", "constant-jerk"}
        Denoising model when ``kalman`` is not given.
    cutoff_hz : float, optional
        Denoising bandwidth [Hz] when ``kalman`` is not given (default 5 % of the rate).
    rule : {"rectangular", "trapezoidal", "simpson"}
        Integration rule.
    min_duration_s : float
        Shortest segment accepted [s].

    Returns
    -------
    Calibration

    Raises
    ------
    InputError
        If the segment is outside the record or shorter than ``min_duration_s``.
    """
    rule_code(rule)   # an unknown rule fails before any work
    c = Calibrator(axes=record.axes, columns=record.columns, source=record.source,
                   segment=segment, kalman=kalman, model=model, cutoff_hz=cutoff_hz, rule=rule,
                   min_duration_s=min_duration_s)
    for p in range(Calibrator.PASSES):
        c.push(p, record.time, record.f_b)
        c.end_pass(p)
    return c.result()


#: Samples summed at a time: the sums of :class:`Calibrator` are made of the sums of these
#: blocks from the segment's first sample, so that they do not depend on the chunks.
SUM_BLOCK = 1 << 16


class _BlockSums:
    """Sums over the samples of a segment, block by block of :data:`SUM_BLOCK` samples
    from its start: ``fn(values, i0)`` of each block added in order."""

    def __init__(self, fn):
        self.fn = fn
        self.buf: list = []
        self.n_buf = 0
        self.i0 = 0
        self.total = None

    def push(self, x: np.ndarray) -> None:
        if not x.shape[0]:
            return
        self.buf.append(x)
        self.n_buf += x.shape[0]
        if self.n_buf < SUM_BLOCK:
            return
        allx = np.concatenate(self.buf) if len(self.buf) > 1 else self.buf[0]
        full = (allx.shape[0] // SUM_BLOCK) * SUM_BLOCK
        for a in range(0, full, SUM_BLOCK):
            self._add(allx[a:a + SUM_BLOCK])
        rest = allx[full:]
        self.buf, self.n_buf = ([rest] if rest.shape[0] else []), rest.shape[0]

    def _add(self, block: np.ndarray) -> None:
        s = self.fn(block, self.i0)
        self.total = s if self.total is None else self.total + s
        self.i0 += block.shape[0]

    def finish(self):
        if self.n_buf:
            self._add(np.concatenate(self.buf) if len(self.buf) > 1 else self.buf[0])
            self.buf, self.n_buf = [], 0
        return self.total


class Calibrator:
    """:func:`calibrate` of a record given chunk by chunk, in :data:`PASSES` passes.

    Pass 0 finds the segment, the noise of its samples (a straight line removed) and the
    rest test's window statistics; pass 1 filters and integrates the segment and takes
    ``d_v`` from the slope of its velocity; pass 2 integrates again with ``d_v`` fed back
    and takes ``d_p`` from the slope of the position. The sums are made over fixed blocks
    (:data:`SUM_BLOCK`), and the kernels keep their state between chunks, so the result is
    the same for any chunks. Memory: a chunk, and the rest test's two numbers per channel
    and 0.2 s window, in memory up to 14.6 h of segment and in a temporary file beyond
    (``RestStream(spill=None)``): nothing that grows with the record.

    Parameters
    ----------
    axes, columns : tuple of str
        The record's axes and their column names.
    source : str
        The file.
    segment, kalman, model, cutoff_hz, rule, min_duration_s
        As for :func:`calibrate`.
    """

    PASSES = 3

    def __init__(self, *, axes, columns, source: str = "", segment=None, kalman=None,
                 model: str = "random-walk", cutoff_hz: float | None = None,
                 rule: str = "trapezoidal", min_duration_s: float = 5.0):
        self.axes = tuple(axes)
        self.columns = tuple(columns) or tuple(f"a{a}" for a in self.axes)
        self.source = source
        self.k = len(self.axes)
        self.start, self.end = (0.0, math.inf) if segment is None else segment
        self.kalman, self.model, self.cutoff_hz = kalman, model, cutoff_hz
        self.rule, self.min_duration_s = rule, min_duration_s
        self._i = 0                    # index of the next sample of the pass
        self.t0 = None                 # the record's first time [s]
        self._rel_head: list = []      # rel. times of the record's start (the nominal step)
        self.span = 0.0                # last time from the first [s]
        self.i0 = self.i1 = None       # the segment's first and last sample
        self.seg_t = [None, None]      # their times [s]
        self._seg_head: list = []      # the segment's first times (its step)
        self._seg_head_n = 0
        self.f0 = None
        self._held: list = []          # segment samples before the rest test knows its step
        self.rest = None
        self._noise = _BlockSums(self._noise_sums)

    # -- pass 0: segment, noise, rest --------------------------------------------------------
    def _noise_sums(self, u: np.ndarray, i0: int) -> np.ndarray:
        i = i0 + np.arange(u.shape[0], dtype=np.float64)
        return np.stack([u.sum(axis=0), i @ u, np.einsum("ij,ij->j", u, u)])

    def push(self, pass_index: int, time: np.ndarray, f: np.ndarray) -> None:
        """The next samples of pass ``pass_index``: times [s] ``(m,)``, ``f`` ``(m, k)``."""
        m = time.shape[0]
        if not m:
            return
        i, self._i = self._i, self._i + m
        if pass_index:
            a = max(self.i0 - i, 0)
            b = min(self.i1 + 1 - i, m)
            if a < b:
                self._integrate(pass_index, f[a:b])
            return
        if self.t0 is None:
            self.t0 = time[0]
        rel = time - self.t0
        if sum(r.shape[0] for r in self._rel_head) < DT_STEPS + 1:
            self._rel_head.append(rel[: DT_STEPS + 1])
        self.span = float(rel[-1])
        sel = np.flatnonzero((rel >= self.start) & (rel <= self.end))
        if not sel.size:
            return
        if self.i0 is None:
            self.i0 = i + int(sel[0])
            self.seg_t[0] = time[sel[0]]
            self.f0 = f[sel[0]].copy()
        self.i1 = i + int(sel[-1])
        self.seg_t[1] = time[sel[-1]]
        fs = f[sel[0]:sel[-1] + 1]
        self._noise.push(fs - self.f0)
        if self._seg_head_n < DT_STEPS + 1:
            self._seg_head.append(time[sel[0]:sel[-1] + 1][: DT_STEPS + 1 - self._seg_head_n])
            self._seg_head_n += self._seg_head[-1].shape[0]
        if self.rest is None:
            self._held.append(fs)
            if self._seg_head_n >= DT_STEPS + 1:
                self._start_rest()
        else:
            self.rest.push(fs)

    def _start_rest(self) -> None:
        from inscomp.validate.stationary import RestStream

        self.dt = nominal_dt(np.concatenate(self._seg_head))
        # the window statistics to a temporary file once the record is long (memory that
        # does not grow with it; a short record makes no file)
        self.rest = RestStream(self.k, self.dt, spill=None)
        for x in self._held:
            self.rest.push(x)
        self._held = []

    def end_pass(self, pass_index: int) -> None:
        """The end of a pass: after pass 0 the checks of :func:`calibrate` (raising its
        errors) and the noise; after pass 1 ``d_v``."""
        self._i = 0
        if pass_index == 0:
            self._end_scan()
        elif pass_index == 1:
            self.d_v = -self._slope.finish() / self._ii
            self._pass_state(2)
        else:
            self.d_p = -self._slope.finish() / self._ii

    def _end_scan(self) -> None:
        rule_code(self.rule)
        start, end, span = self.start, self.end, self.span
        rel = np.concatenate(self._rel_head) if self._rel_head else np.zeros(0)
        step = nominal_dt(rel) if rel.size > 1 else 0.0
        if start > span or (math.isfinite(end) and end > span + step):
            raise InputError(f"Expected --segment {start:g}:{end:g} s within the record, which "
                             f"spans 0 to {span:.6g} s from its first sample (leave END empty "
                             f"for the end of the record)", column="time")
        n = 0 if self.i0 is None else self.i1 - self.i0 + 1
        if n < 2:
            raise InputError(f"Expected samples in the segment {start:g}:{end:g} s, got {n} "
                             f"(the record spans 0 to {span:g} s)", column="time")
        self.n = n
        if self.rest is None:
            self._start_rest()
        duration = self.seg_t[1] - self.seg_t[0]
        if duration < self.min_duration_s:
            raise InputError(f"Expected a stationary segment of at least "
                             f"{self.min_duration_s:g} s, got {duration:g} s", column="time")
        self.duration = duration
        su, siu, suu = self._noise.finish()
        nf = float(n)
        si = float(n * (n - 1) // 2)
        sii = float((n - 1) * n * (2 * n - 1) // 6)
        b = (nf * siu - si * su) / (nf * sii - si * si)
        a = (su - b * si) / nf
        rss = np.maximum(suu - a * su - b * siu, 0.0)
        r = rss / (nf - 2.0)
        self.params = self.kalman if self.kalman is not None else \
            default_kalman(r, self.dt, self.model, self.cutoff_hz)
        self._ii = float((n - 1) * n * (n + 1)) / 12.0     # sum of the centred indices squared
        self._pass_state(1)

    # -- passes 1 and 2: filter, integrate, slope -------------------------------------------
    def _pass_state(self, pass_index: int) -> None:
        from inscomp.thesis.compensate import DriftState
        from inscomp.thesis.kalman import new_state

        self.kf_state = new_state(self.k, self.params, self.dt)
        self.drift = DriftState.new(self.k)
        half = 0.5 * (self.n - 1)
        self._slope = _BlockSums(
            lambda y, i0: (i0 + np.arange(y.shape[0], dtype=np.float64) - half) @ y)
        self._gain_v = np.zeros(self.k) if pass_index == 1 else self.d_v

    def _integrate(self, pass_index: int, f: np.ndarray) -> None:
        a, _ = kalman_filter(f, self.dt, self.params, state=self.kf_state)
        v, x, _ = constant(a, self.dt, d_v=self._gain_v, rule=self.rule, state=self.drift)
        self._slope.push(v if pass_index == 1 else x)

    def _drift(self, r_arr) -> list[str]:
        """Warnings of a residual velocity at rest that the noise does not explain; the
        :class:`InputError` of a bias or a residual velocity no calibration may hold."""
        where = f"{self.source}: " if self.source else ""
        bias = -np.asarray(self.d_v) / self.dt
        bad = np.flatnonzero(~(np.abs(bias) <= MAX_BIAS_M_S2))
        if bad.size:
            j = int(bad[0])
            raise InputError(f"{where}column '{self.columns[j]}': expected an accelerometer bias "
                             f"within +/- {MAX_BIAS_M_S2:.1f} m/s^2 (16 g) at rest, got "
                             f"{bias[j]:.4g} m/s^2: is the unit right (--accel-unit)?",
                             column=self.columns[j], path=self.source or None)
        vel = -np.asarray(self.d_p) / self.dt
        sd = np.sqrt(np.maximum(np.asarray(r_arr), NOISE_FLOOR) * self.dt * self.duration / 3.0)
        ratio = np.abs(vel) / sd
        out = []
        for j in range(self.k):
            told = (f"{ratio[j]:.0f} times what the noise explains over the {self.duration:.6g} "
                    f"s of the segment ({sd[j]:.2g} m/s): the bias moved during the record "
                    f"(bias instability, temperature), which constant gains do not model")
            if not abs(vel[j]) <= MAX_VELOCITY_OFFSET_M_S:
                raise InputError(f"{where}column '{self.columns[j]}': expected a residual "
                                 f"velocity at rest (-d_p/dt) within +/- "
                                 f"{MAX_VELOCITY_OFFSET_M_S:g} m/s, got {vel[j]:.4g} m/s, "
                                 f"{told}; calibrate on a shorter stationary segment "
                                 f"(--segment START:END: seconds to minutes, not hours)",
                                 column=self.columns[j], path=self.source or None)
            if ratio[j] > DRIFT_WARN_RATIO:
                out.append(f"column '{self.columns[j]}': the residual velocity at rest "
                           f"(-d_p/dt = {vel[j]:.3g} m/s) is {told}: the gains will not hold; "
                           f"calibrate on a shorter stationary segment (--segment)")
        return out

    def result(self) -> Calibration:
        """The :class:`Calibration`, after the three passes.

        Raises
        ------
        InputError
            A bias beyond 16 g, or a residual velocity at rest beyond
            :data:`MAX_VELOCITY_OFFSET_M_S` (a record too long for constant gains), naming
            the column.
        """
        q_arr, r_arr = self.params.arrays(self.k)
        drift = self._drift(r_arr)
        return Calibration(axes=self.axes, dt=self.dt, d_v=tuple(self.d_v),
                           d_p=tuple(self.d_p), noise_var=tuple(r_arr),
                           kalman_model=self.params.model, kalman_q=tuple(q_arr),
                           rule=self.rule, duration_s=float(self.duration),
                           segment_s=(float(self.seg_t[0] - self.t0),
                                      float(self.seg_t[1] - self.t0)),
                           source=self.source,
                           notes=tuple(self.rest.warnings(self.columns)) + tuple(drift))
