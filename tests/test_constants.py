"""``constants`` and ``units``: standard gravity and WGS84 have one home, and every number
derived from them is derived, never written again (the rule of the package layout)."""

import io
import math
import tokenize
from pathlib import Path

import pytest

import inscomp
from inscomp import constants as c
from inscomp.units import ACCEL_UNITS, ANGLE_UNITS, GYRO_UNITS, TIME_UNITS

PACKAGE = Path(inscomp.__file__).parent


def test_the_defining_values():
    assert c.G0 == 9.80665                               # m/s^2, exact by definition
    assert c.WGS84_A == 6378137.0                        # m, exact by definition
    assert 1.0 / c.WGS84_F == pytest.approx(298.257223563, rel=1e-15)
    assert c.OMEGA_IE == 7.292115e-5                     # rad/s
    # derived, against NIMA TR8350.2 table 3.1 (b to 0.1 mm, e^2 to its 14 decimals)
    assert c.WGS84_B == pytest.approx(6356752.3142, abs=1e-4)
    assert c.WGS84_E2 == pytest.approx(6.69437999014e-3, abs=1e-14)


def test_the_unit_tables_use_the_constants():
    assert ACCEL_UNITS["g"] == c.G0 and ACCEL_UNITS["mg"] == pytest.approx(c.G0 / 1000, rel=1e-15)
    assert GYRO_UNITS["deg/s"] == ANGLE_UNITS["deg"] == math.pi / 180.0
    assert GYRO_UNITS["mdeg/s"] == pytest.approx(math.pi / 180e3, rel=1e-15)
    assert TIME_UNITS["us"] == TIME_UNITS["\u00b5s"] == 1e-6
    assert ACCEL_UNITS["m/s2"] == ACCEL_UNITS["m/s^2"] == GYRO_UNITS["rad/s"] == 1.0


def _numbers(path: Path):
    """(line, text) of every number literal in a Python file (comments and text ignored)."""
    tokens = tokenize.generate_tokens(io.StringIO(path.read_text(encoding="utf-8")).readline)
    for tok in tokens:
        if tok.type == tokenize.NUMBER:
            yield tok.start[0], tok.string


def _is_a_copy(text: str) -> bool:
    """Standard gravity (in m/s^2, mg or ug steps) or the WGS84 axis or inverse flattening."""
    try:
        value = float(text.replace("_", ""))
    except ValueError:                                   # complex or hex literals
        return False
    if value == 0.0:
        return False
    g_like = any(math.isclose(value, c.G0 * 10.0 ** k, rel_tol=1e-12) for k in range(-9, 4))
    wgs84 = any(math.isclose(value, v, rel_tol=1e-12)
                for v in (c.WGS84_A, c.WGS84_A / 1000.0, 1.0 / c.WGS84_F))
    return g_like or wgs84


def test_only_constants_holds_standard_gravity_and_wgs84():
    files = [p for p in sorted(PACKAGE.rglob("*.py")) if p != PACKAGE / "constants.py"]
    assert PACKAGE / "_kernels" / "strapdown.py" in files and len(files) > 50   # all of them
    copies = [f"{p.relative_to(PACKAGE)}:{line}: {text}"
              for p in files for line, text in _numbers(p) if _is_a_copy(text)]
    assert copies == []


def test_the_scan_finds_a_copy(tmp_path):
    """The scan above would see a second home (numbers only, not prose)."""
    p = tmp_path / "m.py"
    p.write_text('"""g = 9.80665 m/s^2 in prose is fine."""\nG = 9.80665e-6  # ug\nA = 6_378_137\n')
    assert [t for _, t in _numbers(p) if _is_a_copy(t)] == ["9.80665e-6", "6_378_137"]
