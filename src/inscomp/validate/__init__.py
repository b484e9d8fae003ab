"""Validation at the edge: time base, stationary detection, sanity, saturation, inspection.

The kernels of inscomp assume uniformly sampled, finite data; every record passes through
:func:`validate_record` after it is read (:func:`load_imu` does both), which raises on the
first problem or applies an explicit policy, and returns a :class:`Validated`.

============================  ==============================================================
module                        what it owns
============================  ==============================================================
``validate.timebase``         :func:`check_time`, :func:`check_finite`,
                              :func:`summarize_time`: finite, increasing, uniform time
``validate.stationary``       :func:`find_stationary`, :func:`rest_warnings`: rest found in
                              the samples
``validate.sanity``           :func:`sanity_warnings`: unit, frame and rate warnings
``validate.saturation``       samples at a sensor's full scale
``validate.policies``         :func:`validate_record`, :class:`Validated`, :func:`load_imu`
                              and the policies (gaps, order, duplicates, jitter, repeats)
``validate.inspect``          :func:`inspect_file`: what a file holds, counted not rejected
``validate.chunked``          :class:`ValidatedChunks`, :class:`ChunkValidator`: the same
                              checks and policies on a record read chunk by chunk
============================  ==============================================================
"""

from inscomp.validate.chunked import (
    ChunkValidator,
    RecordChunks,
    StreamSummary,
    ValidatedChunks,
    ValidChunk,
    validate_chunks,
)
from inscomp.validate.inspect import (
    Inspection,
    guess_accel_unit,
    guess_gyro_unit,
    guess_time_unit,
    inspect_file,
)
from inscomp.validate.policies import (
    DUPLICATE_POLICIES,
    GAP_POLICIES,
    ORDER_POLICIES,
    REPEAT_POLICIES,
    Validated,
    load_imu,
    validate_record,
)
from inscomp.validate.sanity import sanity_warnings
from inscomp.validate.saturation import SATURATION_POLICIES
from inscomp.validate.stationary import Stationary, find_stationary, rest_warnings
from inscomp.validate.timebase import (
    JITTER_POLICIES,
    TimeBase,
    TimeSummary,
    check_finite,
    check_time,
    summarize_time,
)

__all__ = ["validate_record", "Validated", "load_imu", "GAP_POLICIES", "JITTER_POLICIES",
           "ORDER_POLICIES", "DUPLICATE_POLICIES", "REPEAT_POLICIES", "SATURATION_POLICIES",
           "check_time", "check_finite", "summarize_time", "TimeBase", "TimeSummary",
           "find_stationary", "Stationary", "rest_warnings", "sanity_warnings",
           "inspect_file", "Inspection", "guess_time_unit", "guess_accel_unit",
           "guess_gyro_unit", "ChunkValidator", "ValidatedChunks", "ValidChunk", "StreamSummary",
           "RecordChunks", "validate_chunks"]
