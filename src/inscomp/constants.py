"""Physical constants: the one home of standard gravity and of the WGS84 ellipsoid.

Every module, the numba kernels included, imports these names (the kernels read them as
compile-time globals), so that no number is written twice.
"""

from __future__ import annotations

__all__ = ["G0", "WGS84_A", "WGS84_F", "WGS84_B", "WGS84_E2", "OMEGA_IE", "GM", "GAMMA_E",
           "K_SOMIGLIANA", "M_RATIO", "R_MEAN"]

#: Standard gravity [m/s^2] (3rd CGPM, 1901): converts accelerations given in g.
G0 = 9.80665

# WGS84 (NIMA TR8350.2)
#: Semi-major axis [m].
WGS84_A = 6378137.0
#: Flattening [-].
WGS84_F = 1.0 / 298.257223563
#: Semi-minor axis [m].
WGS84_B = WGS84_A * (1.0 - WGS84_F)
#: First eccentricity squared [-].
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
#: Earth rotation rate [rad/s].
OMEGA_IE = 7.292115e-5
#: Geocentric gravitational constant including the atmosphere [m^3/s^2].
GM = 3.986004418e14
#: Normal gravity at the equator [m/s^2].
GAMMA_E = 9.7803253359
#: Somigliana constant ``k = b gamma_p / (a gamma_e) - 1`` [-].
K_SOMIGLIANA = 0.00193185265241
#: ``m = omega^2 a^2 b / GM`` [-].
M_RATIO = OMEGA_IE ** 2 * WGS84_A ** 2 * WGS84_B / GM
#: Mean Earth radius [m] (IUGG), for small mid-step corrections only.
R_MEAN = 6371000.0
