"""``motion``'s delayed mode over a record given in chunks, in memory bounded by the chunk.

:class:`DelayedMotion` gives the numbers of :func:`inscomp.motion.motion` with
``mode="delayed"`` (the VRU's attitude and displacement, any lever arm), bit for bit, for a
record of any length:

1. :meth:`~DelayedMotion.push` runs the forward VRU on each chunk as it comes (its state
   carried, as the realtime mode's) and appends the samples and the forward rows to
   temporary files (:class:`inscomp._spill.TempRows`: 48 + 96 bytes a sample);
2. :meth:`~DelayedMotion.finish` maps the files and takes the rest of the whole-record
   steps in windows of rows, each window's pages given back once it is done: the backward
   runs over their blocks and the fusion (written over the forward rows, as the whole-record
   path writes them), the lever arm (its record mean summed over the windows in order), the
   zero-phase high-pass forwards over the windows and backwards over them in reverse
   (:class:`inscomp._kernels.motion.FiltFilt`), its blended edges;
3. :meth:`~DelayedMotion.columns` gives the output rows of any range, for the writer.

Memory: a window of rows (:data:`WINDOW_ROWS`, at least a block of ``delay_s / 2`` per
thread) and each backward run's rows (``delay_s`` of samples, 96 bytes each, per thread): it
is bounded by the delay, not the record, and a delay of the record's length or more holds
the record; disk: 144 bytes a sample, in anonymous temporary files (nothing is left behind).
"""

from __future__ import annotations

import math

import numpy as np

from inscomp._kernels import motion as _k
from inscomp._spill import TempRows, release_rows
from inscomp.errors import ConfigError, InputError

__all__ = ["DelayedMotion", "WINDOW_ROWS", "BYTES_PER_SAMPLE"]

#: Rows of a window of :meth:`DelayedMotion.finish` (rounded up to whole blocks of the
#: backward runs for their pass).
WINDOW_ROWS = 1 << 18
#: Bytes of temporary files per sample: the samples (6 values) and the forward rows (12).
BYTES_PER_SAMPLE = 8 * (3 + 3 + _k.OUT_SIZE)


class DelayedMotion:
    """:func:`inscomp.motion.motion` delayed, over a record pushed in chunks.

    Parameters
    ----------
    dt : float
        Sample interval [s].
    options : MotionOptions
        ``mode="delayed"``, ``attitude="vru"``, ``displacement="vru"`` (any lever arm and
        delay).
    folder : str or Path, optional
        Where the temporary files are made (default the system's, ``TMPDIR``).
    expected_rows : int, optional
        The record's length as far as it is known (a file's rows, or its size over the bytes
        of a row): the folder must have room for its :data:`BYTES_PER_SAMPLE`.

    Raises
    ------
    ConfigError
        Options this class does not compute (the vqf attitudes and the FFT displacement
        need the whole record in memory: :func:`~inscomp.motion.motion`).
    OSError
        ``ENOSPC``, before anything is written, where the folder has not the room for
        ``expected_rows`` (the message says how much and what to do).
    """

    def __init__(self, dt: float, options, *, folder=None, expected_rows: int | None = None):
        from inscomp.motion.vru import VruState

        if (options.mode, options.attitude, options.displacement) != ("delayed", "vru", "vru"):
            raise ConfigError(f"DelayedMotion computes mode delayed with the VRU's attitude and "
                              f"displacement, got mode {options.mode!r}, attitude "
                              f"{options.attitude!r}, displacement {options.displacement!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"Expected a sample interval > 0 s, got {dt!r}")
        self.dt = float(dt)
        self.options = options
        self.settings = options.vru_settings()
        self.prm = self.settings.params(self.dt)
        self.state = VruState()
        self.omega0 = float("nan")
        self.count = 0
        self._out = None
        self._finished = False
        if expected_rows:
            _check_room(folder, int(expected_rows))
        self._files = []
        try:
            for width in (3, 3, _k.OUT_SIZE):
                self._files.append(TempRows(width, folder))
        except BaseException:
            self.close()
            raise
        self._f, self._w, self._fwd = self._files

    # -- the forward pass -------------------------------------------------------------

    def push(self, f_b, omega_b) -> None:
        """The next samples (body FRD, SI, on the record's step).

        Raises
        ------
        InputError
            Arrays of another shape than ``(k, 3)`` each, or a value that is not finite
            (nothing of the chunk is kept).
        ValueError
            After :meth:`finish`.
        """
        if self._finished:
            raise ValueError("DelayedMotion: push after finish (the record is closed)")
        from inscomp.motion.pipeline import check_finite_rows

        f_b = np.ascontiguousarray(f_b, dtype=np.float64)
        omega_b = np.ascontiguousarray(omega_b, dtype=np.float64)
        for name, a in (("f_b", f_b), ("omega_b", omega_b)):
            if a.ndim != 2 or a.shape[1] != 3 or a.shape != f_b.shape:
                raise InputError(f"Expected f_b and omega_b of the same shape (k, 3), got "
                                 f"{f_b.shape} and {omega_b.shape}")
            check_finite_rows(name, a, self.count)
        st = self.state
        for a in range(0, f_b.shape[0], WINDOW_ROWS):     # the forward rows a window at a time
            f, w = f_b[a:a + WINDOW_ROWS], omega_b[a:a + WINDOW_ROWS]
            fwd = np.empty((f.shape[0], _k.OUT_SIZE))
            _k.vru_run(f, w, self.dt, self.prm, st.nom, st.P, st.fst, fwd)
            self._fwd.append(fwd)
        self._f.append(f_b)
        self._w.append(omega_b)
        self.count += f_b.shape[0]

    @property
    def faults(self) -> int:
        """Faults the forward run saw so far (:attr:`inscomp.motion.MotionResult.faults`)."""
        return self.state.faults

    @property
    def first_fault(self) -> int:
        """The sample at which the first was detected (-1 if none)."""
        return self.state.first_fault

    # -- the passes over the mapped record --------------------------------------------

    def finish(self, progress=None) -> DelayedMotion:
        """The backward runs, the fusion, the lever arm and the high-pass over the whole
        record, after the last :meth:`push`.

        ``progress``, if given, is called with the share of these passes done (0 to 1) after
        each window.

        Raises
        ------
        ValueError
            Fewer than 2 samples, or a second call.
        """
        from inscomp.motion.pipeline import HP_EDGE, blend_edges, highpass_plan
        from inscomp.motion.vru import HP_FACTOR, backward_blocks, block_samples

        n, dt = self.count, self.dt
        if self._finished:
            raise ValueError("DelayedMotion: finish called twice")
        if n < 2:
            raise ValueError(f"Expected at least 2 samples, got {n}")
        self._finished = True
        f, w, fwd = self._f.map(), self._w.map(), self._fwd.map()
        self.omega0 = self.state.omega0
        half = block_samples(self.options.delay_s, dt, n)
        arm_b = np.asarray(self.options.lever_arm_m, dtype=np.float64)
        # the passes over the record, for the progress: the backward runs (weighed as 4),
        # the lever arm's two, the high-pass's two
        work = 4 + (2 if np.any(arm_b) else 0) + 2
        done = [0.0]

        def step(weight: float, rows: int) -> None:
            done[0] += weight * rows / n
            if progress is not None:
                progress(min(1.0, done[0] / work))

        # 1. backward runs over the blocks, fused over the forward rows (a block reads the
        #    samples of its own rows and of the next half)
        win = half * max(1, -(-WINDOW_ROWS // half))
        for a in range(0, n, win):
            b = min(n, a + win)
            backward_blocks(f, w, dt, self.prm, half, fwd, fwd, a, b)
            release_rows(f, a, min(n, b + half))
            release_rows(w, a, min(n, b + half))
            release_rows(fwd, a, b)
            step(4, b - a)
        # 2. the lever arm about the record's mean (motion(): r + (arm - mean), v + dv)
        P, V = slice(_k.OUT_P, _k.OUT_P + 3), slice(_k.OUT_V, _k.OUT_V + 3)
        if np.any(arm_b):
            sums = np.zeros(3)
            for a, b in _windows(n):
                arm, _ = _lever(fwd[a:b], w[a:b], arm_b)
                _k.column_sums(arm, sums)
                release_rows(fwd, a, b)
                release_rows(w, a, b)
                step(1, b - a)
            mean = sums / n
            for a, b in _windows(n):
                arm, dv = _lever(fwd[a:b], w[a:b], arm_b)
                fwd[a:b, P] = fwd[a:b, P] + (arm - mean)
                fwd[a:b, V] = fwd[a:b, V] + dv
                release_rows(fwd, a, b)
                release_rows(w, a, b)
                step(1, b - a)
        release_rows(f, 0, n)
        # 3. the zero-phase high-pass of the displacement and the velocity (motion() filters
        #    each on its own; the columns are independent, so one pass over the six gives
        #    the same numbers), the blend of its edges for each
        assert V.start == P.stop                      # the six columns side by side
        x = fwd[:, P.start:V.stop]
        plan = highpass_plan(n, dt, HP_FACTOR * self.omega0 / (2.0 * np.pi))
        if plan is None:
            sums = np.zeros(6)
            for a, b in _windows(n):
                _k.column_sums(x[a:b], sums)
                release_rows(fwd, a, b)
                step(1, b - a)
            mean = sums / n
            for a, b in _windows(n):
                x[a:b] = x[a:b] - mean
                release_rows(fwd, a, b)
                step(1, b - a)
        else:
            sos, zi, m = plan
            head, tail = x[:2 * m].copy(), x[n - 2 * m:].copy()
            ff = _k.FiltFilt(np.array(x[:HP_EDGE + 1]), np.array(x[n - HP_EDGE - 1:]), sos, zi)
            for a, b in _windows(n):
                ff.forward(x[a:b], x[a:b])
                release_rows(fwd, a, b)
                step(1, b - a)
            ff.turn()
            for a, b in reversed(list(_windows(n))):
                ff.backward(x[a:b], x[a:b])
                release_rows(fwd, a, b)
                step(1, b - a)
            if m > 1:
                for c in (slice(0, 3), slice(3, 6)):       # as motion() blends each
                    ends = np.concatenate([x[:m, c], x[n - m:, c]])
                    blend_edges(ends, head[:, c].copy(), tail[:, c].copy(), m)
                    x[:m, c], x[n - m:, c] = ends[:m], ends[m:]
        self._out = fwd
        return self

    def columns(self, start: int, stop: int) -> dict:
        """The output columns of rows ``[start, stop)`` (:data:`inscomp.motion.OUTPUT_COLUMNS`
        but ``time``), after :meth:`finish`; their pages are given back."""
        from inscomp.motion.pipeline import vessel_columns

        fwd = self._out
        if fwd is None:
            raise ValueError("DelayedMotion: columns before finish")
        q = fwd[start:stop, _k.OUT_Q:_k.OUT_Q + 4]
        rpy, surge, sway, heave, v_surge, v_sway, v_heave = vessel_columns(
            q, fwd[start:stop, _k.OUT_P:_k.OUT_P + 3], fwd[start:stop, _k.OUT_V:_k.OUT_V + 3])
        cols = {"roll_deg": np.rad2deg(rpy[:, 0]), "pitch_deg": np.rad2deg(rpy[:, 1]),
                "yaw_deg": np.rad2deg(rpy[:, 2]), "surge_m": surge, "sway_m": sway,
                "heave_m": heave, "v_surge": v_surge, "v_sway": v_sway, "v_heave": v_heave}
        release_rows(fwd, start, stop)
        return cols

    def close(self) -> None:
        """Remove the temporary files."""
        self._out = None
        for t in self._files:
            t.close()
        self._files = []

    def __enter__(self) -> DelayedMotion:
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def _check_room(folder, rows: int) -> None:
    """Raise ``OSError(ENOSPC)`` where ``folder`` (default the temporary one) has not the room
    for ``rows`` samples of :class:`DelayedMotion`."""
    from inscomp._spill import check_room

    check_room(folder, rows * BYTES_PER_SAMPLE, rows,
               "motion --mode delayed keeps its record in temporary files",
               ", or use --mode realtime")


def _windows(n: int):
    for a in range(0, n, WINDOW_ROWS):
        yield a, min(n, a + WINDOW_ROWS)


def _lever(rows, w, arm_b):
    from inscomp.motion.pipeline import lever_arm_terms

    return lever_arm_terms(rows[:, _k.OUT_Q:_k.OUT_Q + 4], w, arm_b)
