"""Live motion: the causal processor of ``inscomp stream --method motion`` and the TSS1 sentence.

:class:`MotionProcessor` runs ``motion``'s realtime mode chunk by chunk, the VRU's state and
the lever arm's running mean carried between chunks, so that any chunking gives the numbers of
``inscomp motion --mode realtime`` on the same samples, bit for bit (the kernel is the batch
one; the rest is elementwise).

:func:`run_motion_stream` reads lines in the CSV layout of ``inscomp motion``'s input (a header
line first, or ``columns``) from a source of :func:`inscomp.thesis.stream.open_source`
(standard input, a file, a serial port), checks them as they come (field count, numbers,
finite values, strictly increasing time on the nominal step of the first
:data:`inscomp.records.DT_STEPS` steps, +/- 25 %) and writes, flushed per batch of lines, the
rows of ``inscomp motion`` or TSS1 sentences. At a bad line it writes every row before it and
raises an :class:`~inscomp.errors.InputError` naming the line. (Unlike the thesis methods it
keeps no state file: ``--resume`` is refused.)

TSS1 (Teledyne TSS; the sounder sentence multibeam echosounders read), one per sample::

    :aabbbb shhhhxsrrrr spppp<CR><LF>

``aa`` horizontal acceleration magnitude, hex, 0.03835 m/s^2 per bit (0..9.81 m/s^2);
``bbbb`` vertical acceleration, positive up, 16-bit two's complement hex, 0.000625 m/s^2 per
bit; heave [cm] positive up; status ``u`` (unaided, settling: the first 60 s) or ``U``
(unaided, stable); roll [0.01 deg] positive port up (= starboard down, as inscomp's roll);
pitch [0.01 deg] positive bow up; each with its sign character (space or ``-``).
"""

from __future__ import annotations

import math
import time as _time

import numpy as np

from inscomp.constants import G0
from inscomp.errors import InputError, shown

__all__ = ["MotionProcessor", "tss1_sentence", "run_motion_stream", "STREAM_COLUMNS"]

#: Input columns of a motion stream (canonical names).
STREAM_COLUMNS = ("time", "ax", "ay", "az", "gx", "gy", "gz")
#: The TSS1 status is "settling" for this long [s].
SETTLING_S = 60.0


class MotionProcessor:
    """Realtime motion, chunk by chunk.

    Parameters
    ----------
    dt : float
        Sample interval [s].
    settings : VruSettings, optional
    lever_arm_m : (3,) tuple
        From the IMU to the point, body FRD [m].
    attitude : {"vru", "vqf"}
        The attitude of the columns: the VRU's, or vqf's causal ``VQF`` (its state carried
        between chunks in its own object: the bits of one ``updateBatch`` over the whole
        record). The displacement is the VRU's either way, as in ``motion``; the VRU's
        heading is the magnetometer's where :meth:`push` is given one.
    """

    def __init__(self, dt: float, *, settings=None, lever_arm_m=(0.0, 0.0, 0.0),
                 attitude: str = "vru"):
        from inscomp.motion.vru import VruState, vru_settings

        if attitude not in ("vru", "vqf"):
            raise ValueError(f"Expected attitude 'vru' or 'vqf', got {attitude!r}")
        self.dt = float(dt)
        self.settings = vru_settings() if settings is None else settings
        self.lever = np.asarray(lever_arm_m, dtype=np.float64)
        self.state = VruState()
        self.attitude = attitude
        self._vqf = None             # vqf's VQF, made at the first samples
        self._mag = None             # whether it is given a magnetometer (fixed then)
        self._mag_state = None       # the VRU's magnetic heading filter (mag_heading)
        self.arm_zi = None           # the lever arm's running mean (lfilter state)
        self.count = 0

    def _vqf_q(self, f_b, omega_b, mag_b):
        """vqf's causal attitude of the next samples as ``q_nb``: ``vqf_orientation``'s,
        chunk by chunk."""
        from vqf import VQF

        from inscomp.motion.orientation import vqf_update

        if self._vqf is None:
            self._vqf = VQF(self.dt)
        return vqf_update(self._vqf, f_b, omega_b, mag_b)

    def _mag_given(self, mag_b) -> bool:
        """Whether the chunk has a magnetometer: fixed at the first chunk, as is the VRU's
        magnetic heading filter's state."""
        if self._mag is None:
            from inscomp.motion.pipeline import MAG_STATE

            self._mag = mag_b is not None
            self._mag_state = np.zeros(MAG_STATE)
        elif self._mag != (mag_b is not None):
            raise ValueError("Expected a magnetometer with every chunk or with none")
        return self._mag

    def check_mag(self) -> None:
        """At the record's end: raise :class:`~inscomp.errors.InputError` where the VRU was
        given a magnetometer that never read a horizontal field (zero or vertical
        throughout: :func:`~inscomp.motion.pipeline.check_mag_used`)."""
        if self.attitude == "vru" and self._mag:
            from inscomp.motion.pipeline import check_mag_used

            check_mag_used(self._mag_state)

    def push(self, f_b, omega_b, *, a_n: bool = True, mag_b=None) -> dict:
        """Process the next samples; returns the output columns (``OUTPUT_COLUMNS`` but
        ``time``) and, with ``a_n``, ``a_n`` (the level-frame acceleration [m/s^2], for
        TSS1; its rotation matrices are a third of the work without a lever arm).
        ``mag_b`` (body FRD, any unit; with every chunk or with none) sets the heading:
        vqf's own, or the VRU's through :func:`~inscomp.motion.pipeline.mag_heading`
        (realtime, its mean carried from chunk to chunk)."""
        from inscomp.motion.pipeline import _dcm, lever_arm_terms, vessel_columns
        from inscomp.motion.vru import run_vru

        f_b = np.ascontiguousarray(f_b, dtype=np.float64)
        omega_b = np.ascontiguousarray(omega_b, dtype=np.float64)
        if mag_b is not None:
            from inscomp.motion.pipeline import checked_mag

            mag_b = checked_mag(mag_b, f_b.shape[0])
        out = run_vru(f_b, omega_b, self.dt, self.settings, self.state)
        mag = self._mag_given(mag_b)
        if self.attitude == "vqf":
            q = self._vqf_q(f_b, omega_b, mag_b)
        elif mag:                                  # the VRU's heading from the magnetometer
            from inscomp.motion.pipeline import mag_heading

            q = mag_heading(out.q_nb, mag_b, self.dt, self.settings.mag_tau_s,
                            state=self._mag_state)
        else:
            q = out.q_nb
        r_n, v_n = out.p_n, out.v_n
        if q is not out.q_nb:
            from inscomp.motion.pipeline import to_attitude_frame

            to_attitude_frame(r_n, v_n, out.q_nb, q)
        if np.any(self.lever):
            from scipy.signal import lfilter  # (half a second of imports: only for an arm)

            arm, dv = lever_arm_terms(q, omega_b, self.lever)
            a = 1.0 / max(1.0, self.settings.stats_tau_s / self.dt)
            if self.arm_zi is None:
                self.arm_zi = (1.0 - a) * arm[0]
            run = np.empty_like(arm)
            for j in range(3):
                run[:, j], zf = lfilter([a], [1.0, -(1.0 - a)], arm[:, j],
                                        zi=np.array([self.arm_zi[j]]))
                self.arm_zi[j] = zf[0]
            r_n = r_n + (arm - run)
            v_n = v_n + dv
        rpy, surge, sway, heave, v_surge, v_sway, v_heave = vessel_columns(q, r_n, v_n)
        self.count += f_b.shape[0]
        cols = {"roll_deg": np.rad2deg(rpy[:, 0]), "pitch_deg": np.rad2deg(rpy[:, 1]),
                "yaw_deg": np.rad2deg(rpy[:, 2]), "surge_m": surge, "sway_m": sway,
                "heave_m": heave, "v_surge": v_surge, "v_sway": v_sway, "v_heave": v_heave}
        if a_n:
            acc = np.einsum("kij,kj->ki", _dcm(q), f_b)
            acc[:, 2] += G0
            cols["a_n"] = acc
        return cols


def _signed(value: float, scale: float, limit: int) -> str:
    k = int(round(value * scale))
    k = max(-limit, min(limit, k))
    return ("-" if k < 0 else " ") + f"{abs(k):04d}"


def tss1_sentence(*, heave_m: float, roll_deg: float, pitch_deg: float, a_h: float,
                  a_up: float, settled: bool) -> str:
    """One TSS1 sentence (with its CR LF) from heave [m, up], roll and pitch [deg, inscomp's
    signs], the horizontal acceleration magnitude and the vertical acceleration [m/s^2, up]."""
    aa = max(0, min(255, int(round(abs(a_h) / 0.03835))))
    bb = max(-32768, min(32767, int(round(a_up / 0.000625)))) & 0xFFFF
    return (f":{aa:02X}{bb:04X} {_signed(heave_m, 100.0, 9999)}{'U' if settled else 'u'}"
            f"{_signed(roll_deg, 100.0, 8999)} {_signed(pitch_deg, 100.0, 8999)}\r\n")


def _rows_csv(texts, cols) -> str:
    from inscomp.motion.pipeline import OUTPUT_COLUMNS

    names = OUTPUT_COLUMNS[1:]
    arr = np.column_stack([cols[c] for c in names])
    return "".join(t + "," + ",".join(repr(float(v)) for v in row) + "\n"
                   for t, row in zip(texts, arr, strict=True))


def _rows_tss1(times, t0, cols, unsettled=()) -> str:
    """TSS1 sentences; status "settling" for the first ``SETTLING_S`` and in the spans
    ``unsettled`` (``(start, end)`` times: after each fault the VRU saw)."""
    a = cols["a_n"]
    out = []
    for i in range(len(times)):
        t = times[i]
        settled = t - t0 >= SETTLING_S and not any(s <= t < e for s, e in unsettled)
        out.append(tss1_sentence(heave_m=cols["heave_m"][i], roll_deg=cols["roll_deg"][i],
                                 pitch_deg=cols["pitch_deg"][i],
                                 a_h=math.hypot(a[i, 0], a[i, 1]), a_up=-a[i, 2],
                                 settled=settled))
    return "".join(out)


def run_motion_stream(source, *, out_fh, emit: str = "csv", columns=None, imu_cols=None,
                      time_unit: str = "s", accel_unit: str = "m/s2", gyro_unit: str = "rad/s",
                      imu_frame: str = "frd", delimiter: str = ",", settings=None,
                      lever_arm_m=(0.0, 0.0, 0.0), mag_cols=None, warn=None) -> dict:
    """Process a live stream of 6-DOF samples until its end; returns a summary dict.

    Parameters
    ----------
    source
        From :func:`inscomp.thesis.stream.open_source`.
    out_fh : text file
        Where rows (``emit="csv"``: a header, then ``inscomp motion``'s columns, time as the
        input wrote it) or TSS1 sentences (``emit="tss1"``) go; flushed per batch.
    columns : sequence of str, optional
        Column names of lines without a header.
    imu_cols : dict, optional
        Canonical name (``time, ax, ..., gz``) -> the stream's column.
    time_unit, accel_unit, gyro_unit : str
        Units of the input (``s|ms|us|ns``, ``m/s2|g|mg``, ``rad/s|deg/s``).
    imu_frame : {"frd", "flu"}
    settings : VruSettings, optional
    lever_arm_m : (3,) tuple
    mag_cols : (3,) tuple of str, optional
        The stream's magnetometer columns (body axes as the IMU's, any unit): the VRU's
        heading from magnetic north (:func:`~inscomp.motion.pipeline.mag_heading`, causal);
        at the end of a stream whose magnetometer never read a horizontal field, an
        :class:`~inscomp.errors.InputError` (the rows stay written).
    warn : callable, optional
        ``warn(text)`` as soon as the VRU sees a fault in the vertical acceleration (a knock,
        a jump, a seam: :attr:`inscomp.motion.vru.VruOutput.faults`), naming its time.

    Raises
    ------
    InputError
        At a bad line, after every row before it is written: the line and what was expected.
    """
    from inscomp.errors import ConfigError
    from inscomp.motion.pipeline import OUTPUT_COLUMNS, fault_text
    from inscomp.records import DT_STEPS, nominal_dt
    from inscomp.units import ACCEL_UNITS, TIME_UNITS

    if emit not in ("csv", "tss1"):
        raise ConfigError(f"Expected --emit csv or tss1, got {shown(emit)}")
    gyro_units = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
    for what, unit, table in (("--time-unit", time_unit, TIME_UNITS),
                              ("--accel-unit", accel_unit, ACCEL_UNITS),
                              ("--gyro-unit", gyro_unit, gyro_units)):
        if unit not in table:
            raise ConfigError(f"Expected {what} in {sorted(table)}, got {shown(unit)}")
    if imu_frame not in ("frd", "flu"):
        raise ConfigError(f"Expected --imu-frame frd or flu, got {shown(imu_frame)}")
    mapping = {c: c for c in STREAM_COLUMNS}
    mapping.update(imu_cols or {})
    sign = np.array([1.0, -1.0, -1.0]) if imu_frame == "flu" else np.ones(3)
    scale_t = TIME_UNITS[time_unit]
    scale_a, scale_g = ACCEL_UNITS[accel_unit], gyro_units[gyro_unit]
    name = source.name
    names = list(columns) if columns else None
    idx = None
    line_no = 0
    head = []            # (text, t, f, w, line) before the step is known
    proc = None
    dt = None
    last_t = None
    t0 = None
    n_out = 0
    faults = 0
    unsettled = []       # the span after the latest fault, TSS1 status "settling"
    wall0 = _time.perf_counter()

    mags = tuple(mag_cols) if mag_cols else ()

    def setup(cols):
        missing = [mapping[c] for c in STREAM_COLUMNS if mapping[c] not in cols]
        if missing:
            raise InputError(f"{name}: expected the columns {[mapping[c] for c in STREAM_COLUMNS]}"
                             f" (or --imu-cols NAME=COLUMN), got {cols}; missing {missing}",
                             path=name, column=missing[0])
        missing = [c for c in mags if c not in cols]
        if missing:
            raise InputError(f"{name}: expected the magnetometer columns {list(mags)} "
                             f"(--mag-cols), got {cols}; missing {missing}", path=name,
                             column=missing[0])
        return [cols.index(mapping[c]) for c in STREAM_COLUMNS] + [cols.index(c) for c in mags]

    if names is not None:
        idx = setup(names)

    def flush(samples):
        nonlocal proc, n_out, faults
        if not samples:
            return
        f = np.array([s[2] for s in samples])
        w = np.array([s[3] for s in samples])
        m = np.array([s[5] for s in samples]) if mags else None
        before = n_out
        cols = proc.push(f, w, mag_b=m)
        if proc.state.faults > faults:
            new, faults = proc.state.faults - faults, proc.state.faults
            at = samples[proc.state.last_fault - before][1]         # the sample's own time
            # TSS1 says "settling" again for SETTLING_S from the fault's detection
            unsettled[:] = [(at, at + SETTLING_S)]
            if warn is not None:
                warn(f"{name}: {fault_text(new, at, which='last')}")
        if emit == "csv":
            out_fh.write(_rows_csv([s[0] for s in samples], cols))
        else:
            out_fh.write(_rows_tss1([s[1] for s in samples], t0, cols, unsettled))
        out_fh.flush()
        n_out += len(samples)

    def start(samples):
        nonlocal proc, dt, t0
        dt = nominal_dt(np.array([s[1] for s in samples]))
        t0 = samples[0][1]
        proc = MotionProcessor(dt, settings=settings, lever_arm_m=lever_arm_m)
        if emit == "csv":
            out_fh.write(",".join(OUTPUT_COLUMNS) + "\n")
        good = []
        for i, s in enumerate(samples):
            if i and abs((s[1] - samples[i - 1][1]) - dt) > 0.25 * dt:
                flush(good)
                raise _step_error(s, samples[i - 1][1])
            good.append(s)
        flush(good)

    def _step_error(s, prev):
        return InputError(f"{name}: column '{mapping['time']}': expected a step of "
                          f"{dt:.6g} s (+/- 25 %) after {prev!r}, got {s[1] - prev:.6g} s at "
                          f"line {s[4]}", path=name, row=s[4], time=s[1])

    error = None
    try:
        while error is None:
            lines = source.lines()
            if lines is None:
                break
            batch = []
            for raw in lines:
                line_no += 1
                try:
                    text = raw.decode("utf-8").strip().lstrip("\ufeff")
                except UnicodeDecodeError:
                    error = InputError(f"{name}: line {line_no}: expected text (UTF-8), got "
                                       f"{shown(raw)}", path=name, row=line_no)
                    break
                if not text or text.startswith("#"):
                    continue
                fields = [x.strip() for x in text.split(delimiter)]
                if names is None:
                    names = [x.strip('"') for x in fields]
                    idx = setup(names)
                    continue
                if fields == names:
                    continue
                if len(fields) != len(names):
                    error = InputError(f"{name}: line {line_no}: expected {len(names)} fields "
                                       f"({delimiter.join(names)}), got {len(fields)}: "
                                       f"{shown(text)}", path=name, row=line_no)
                    break
                try:
                    vals = [float(fields[i]) for i in idx]
                except ValueError:
                    bad = next(i for i in idx if not _is_float(fields[i]))
                    error = InputError(f"{name}: column '{names[bad]}': expected a number, got "
                                       f"{shown(fields[bad])} at line {line_no}", path=name,
                                       row=line_no, column=names[bad])
                    break
                if not all(math.isfinite(v) for v in vals):
                    error = InputError(f"{name}: line {line_no}: expected finite numbers, got "
                                       f"{shown(text)}", path=name, row=line_no)
                    break
                t = vals[0] * scale_t
                if last_t is not None and not t > last_t:
                    error = InputError(f"{name}: column '{mapping['time']}': expected "
                                       f"increasing time, got {t!r} after {last_t!r} at line "
                                       f"{line_no}", path=name, row=line_no, time=t)
                    break
                s = (fields[idx[0]], t, np.array(vals[1:4]) * scale_a * sign,
                     np.array(vals[4:7]) * scale_g * sign, line_no,
                     np.array(vals[7:10]) * sign if mags else None)
                if proc is not None and abs((t - last_t) - dt) > 0.25 * dt:
                    error = _step_error(s, last_t)
                    break
                last_t = t
                batch.append(s)
            if proc is None:
                head.extend(batch)
                if len(head) > DT_STEPS:
                    try:
                        start(head)
                    except InputError as exc:
                        error = exc
                    head = []
            else:
                flush(batch)
        if proc is None and head and error is None:
            if len(head) < 2:
                raise InputError(f"{name}: expected at least 2 samples, got {len(head)}",
                                 path=name)
            start(head)
        elif proc is None and len(head) >= 2:
            try:
                start(head)           # the good samples before the bad line
            except InputError:
                pass
    finally:
        source.close()
    if error is not None:
        raise error
    if proc is not None:
        try:
            proc.check_mag()         # a magnetometer that never read a horizontal field
        except InputError as exc:
            raise InputError(f"{name}: {exc}", path=name) from None
    return {"samples": n_out, "wall_s": _time.perf_counter() - wall0, "dt": dt, "faults": faults}


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
