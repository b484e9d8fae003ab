"""Numba kernels: every per-sample recursion of inscomp lives under this package.

Conventions shared by all kernels:

- compiled with ``@njit(cache=True)``; inputs are C-contiguous float64 arrays, time on axis 0;
- outputs are written into preallocated arrays passed by the caller;
- every kernel takes its state as arrays, updates them in place and leaves them ready for
  the next call, so that calling a kernel on consecutive chunks gives exactly the numbers of
  one call on the whole record (batch and streaming share the same code);
- a state is "fresh" when its ``count`` entry is 0 (the first sample then initialises it);
- the recursions are serial in time but independent across axes: the steady loops of the
  thesis law, the harmonic filter and the spectrum's decimation advance four axes at once
  in the lanes of one vector (:mod:`.lanes`), with the same scalar helpers, so that each
  lane computes exactly what the per-axis code computes.

Each state has a named layout next to its kernel (column constants, sizes and ``new_*``
constructors; see each module's docstring), so that no caller indexes a state by hand.

The public wrappers in :mod:`inscomp.thesis.kalman`, :mod:`inscomp.thesis.integrate`,
:mod:`inscomp.thesis.compensate`, :mod:`inscomp.thesis.harmonic`,
:mod:`inscomp.thesis.spectrum`, :mod:`inscomp.nav.strapdown`, :mod:`inscomp.nav.fusion` and
:mod:`inscomp.sensors.allan` allocate states and outputs and document units; call those, not
these.
"""
