"""Raw ADC counts: the analog front end of a sensor profile, the full scale of a converter
and which samples sit at it."""

import numpy as np
import pytest

from inscomp.constants import G0
from inscomp.errors import ConfigError
from inscomp.sensors.adc import (
    AnalogFrontEnd,
    counts_to_si,
    full_scale,
    saturation_mask,
    spec_with_front_end,
)
from inscomp.sensors.profiles import load_profile


def test_analog_front_end_gives_the_profile_scale():
    # 5 V reference, 10 bits, 2.5 V at 0 g, 250 mV/g: the cxl10lp3 profile's numbers
    fe = AnalogFrontEnd(vref_v=5.0, adc_bits=10, zero_v=2.5, sensitivity_v_per_unit=0.25)
    spec = load_profile("cxl10lp3").accel
    np.testing.assert_allclose(fe.scale_si_per_count, spec.lsb, rtol=1e-12)
    np.testing.assert_allclose(fe.zero_offset_counts, spec.zero_offset, rtol=1e-12)
    counts = np.array([[512.0, 563, 0]])
    np.testing.assert_allclose(fe.counts_to_si(counts), counts_to_si(counts, spec), rtol=1e-12)
    other = spec_with_front_end(spec, AnalogFrontEnd(vref_v=3.3, adc_bits=12, zero_v=1.65,
                                                     sensitivity_v_per_unit=0.1))
    assert other.lsb[0] == pytest.approx(3.3 / 4096 / 0.1 * G0, rel=1e-12)
    with pytest.raises(ConfigError, match="sensitivity_v_per_unit > 0"):
        AnalogFrontEnd(vref_v=5.0, adc_bits=10, zero_v=2.5, sensitivity_v_per_unit=0.0)


def test_full_scale_of_a_signed_converter_is_the_range():
    spec = load_profile("adis16405").accel      # 14 bits x 3.33 mg > 18 g: the range limits
    lo, hi, lsb = full_scale(spec, ("x",))
    assert hi[0] == pytest.approx(18 * G0) and lo[0] == pytest.approx(-18 * G0)
    mask = saturation_mask(np.array([[18 * G0], [17.9 * G0], [-18 * G0]]), lo, hi, lsb)
    np.testing.assert_array_equal(mask[:, 0], [True, False, True])
