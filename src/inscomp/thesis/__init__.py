"""The thesis pipeline: Kalman denoising, integration, constant and periodic drift compensation.

Nguyen Duy Anh's 2006 thesis, each step a module: :mod:`~inscomp.thesis.kalman` (Fig. 8-9),
:mod:`~inscomp.thesis.integrate` (eq. 11, 13 and the "future work" rules),
:mod:`~inscomp.thesis.calibration` (the constant gains of eq. 10-14, Table 1),
:mod:`~inscomp.thesis.spectrum` (the dominant frequency, Fig. 15),
:mod:`~inscomp.thesis.compensate` (eq. 12, 14 and the periodic law of eq. 15-16, Table 2) and
inscomp's own periodic method :mod:`~inscomp.thesis.harmonic`. :func:`process` chains them
offline, :class:`OnlineProcessor` chunk by chunk and :func:`run_stream` on a live line
stream; every per-sample recursion is a kernel of :mod:`inscomp._kernels`.
"""

from inscomp.thesis.calibration import Calibration, calibrate, default_kalman, parse_segment
from inscomp.thesis.compensate import TABLE2, ThesisGains, constant, thesis_periodic
from inscomp.thesis.harmonic import HarmonicModel, harmonic_periodic, model_for
from inscomp.thesis.integrate import RULES, cumulative
from inscomp.thesis.kalman import (
    MODELS,
    KalmanModel,
    kalman_filter,
    kalman_smooth,
    noise_variance,
    q_for_cutoff,
    steady_state_gain,
    tune_q,
)
from inscomp.thesis.online import OnlineOptions, OnlineProcessor, process_online
from inscomp.thesis.pipeline import METHODS, ProcessOptions, ProcessResult, check_f0, process
from inscomp.thesis.spectrum import (
    DEFAULT_F_MAX_HZ,
    Spectrum,
    amplitude_spectrum,
    dominant_frequency,
)
from inscomp.thesis.stream import StreamConfig, StreamSummary, open_source, run_stream

__all__ = ["Calibration", "calibrate", "default_kalman", "parse_segment", "TABLE2",
           "ThesisGains", "constant", "thesis_periodic", "HarmonicModel", "harmonic_periodic",
           "model_for", "RULES", "cumulative", "MODELS", "KalmanModel", "kalman_filter",
           "kalman_smooth", "noise_variance", "q_for_cutoff", "steady_state_gain", "tune_q",
           "OnlineOptions", "OnlineProcessor", "process_online", "METHODS", "ProcessOptions",
           "ProcessResult", "check_f0", "process", "DEFAULT_F_MAX_HZ", "Spectrum",
           "amplitude_spectrum", "dominant_frequency", "StreamConfig", "StreamSummary",
           "open_source", "run_stream"]
