"""Directions from heave and horizontal displacements against a synthetic sea of known
direction; the maximum entropy distribution against its moments; SPEC.nc as wavespectra
reads it, against the parameters of WAVES.csv."""

import numpy as np
import pytest

from inscomp.waves import (
    WaveOptions,
    direction_parameters,
    mem_distribution,
    sea_state,
    write_spectra,
)


def _sea(rng, from_deg, spread_s=None, fs=2.0, duration=2400.0, n=300):
    """Linear deep-water sea: heave z (up), horizontal displacement x, y along the two axes
    (north/east), each component coming from a direction drawn around ``from_deg``."""
    t = np.arange(0, duration, 1 / fs)
    f = np.linspace(0.06, 0.3, n)
    amp = 0.08 * np.exp(-0.5 * ((f - 0.11) / 0.025) ** 2)
    ph = rng.uniform(0, 2 * np.pi, n)
    th = np.deg2rad(from_deg) + (0 if spread_s is None else rng.normal(0, spread_s, n))
    travel = th + np.pi
    chi = np.outer(t, 2 * np.pi * f) + ph
    z = np.cos(chi) @ amp
    x = np.sin(chi) @ (amp * np.cos(travel))
    y = np.sin(chi) @ (amp * np.sin(travel))
    return t, z, np.column_stack([x, y]), amp, th


@pytest.mark.parametrize("from_deg", [0.0, 45.0, 250.0, 359.0])
def test_long_crested_sea_gives_its_direction(rng, from_deg):
    t, z, xy, _, _ = _sea(rng, from_deg)
    r = sea_state(t, z, horizontal=xy)
    d = (np.rad2deg(r.dm_rad) - from_deg + 180) % 360 - 180
    np.testing.assert_allclose(d, 0.0, atol=0.5)                       # [deg]
    np.testing.assert_allclose((np.rad2deg(r.dp_rad) - from_deg + 180) % 360 - 180, 0.0,
                               atol=0.5)
    assert np.all(np.rad2deg(r.spread_rad) < 3.0)                     # one direction [deg]
    assert r.direction_reference == "true"


def test_spread_sea_mean_and_spread(rng):
    """Directions drawn N(250 deg, 20 deg): Dm within 2 deg of the components' circular
    mean, spread within 2 deg of theirs (sqrt(2 (1 - r1)))."""
    t, z, xy, amp, th = _sea(rng, 250.0, spread_s=np.deg2rad(20.0), n=600)
    r = sea_state(t, z, horizontal=xy)
    w = amp ** 2
    c = np.sum(w * np.exp(1j * th)) / np.sum(w)
    mean = np.rad2deg(np.angle(c)) % 360
    spread = np.rad2deg(np.sqrt(2 * (1 - np.abs(c))))
    np.testing.assert_allclose((np.rad2deg(r.dm_rad) - mean + 180) % 360 - 180, 0, atol=2.0)
    np.testing.assert_allclose(np.rad2deg(r.spread_rad), spread, atol=2.0)


def test_mem_reproduces_the_first_four_moments():
    s, m = 10.0, np.deg2rad(40.0)
    r1, r2 = s / (s + 1), s * (s - 1) / ((s + 1) * (s + 2))        # cos^2s moments
    th = np.deg2rad(np.arange(0, 360, 0.25))
    D = mem_distribution(r1 * np.cos(m), r1 * np.sin(m), r2 * np.cos(2 * m), r2 * np.sin(2 * m),
                         th)
    dth = np.deg2rad(0.25)
    assert np.sum(D) * dth == pytest.approx(1.0, abs=1e-9)
    assert np.sum(D * np.cos(th)) * dth == pytest.approx(r1 * np.cos(m), abs=1e-9)
    assert np.sum(D * np.sin(2 * th)) * dth == pytest.approx(r2 * np.sin(2 * m), abs=1e-9)


def test_direction_parameters_of_a_zero_spectrum_are_nan():
    z = np.zeros((1, 5))
    p = direction_parameters(np.arange(5.0), z, z, z)
    assert np.isnan(p["dm_rad"][0]) and np.isnan(p["spread_rad"][0])


@pytest.mark.parametrize("directional", [False, True])
def test_wavespectra_reads_spec_nc_and_agrees_with_waves_csv(rng, tmp_path, directional):
    wavespectra = pytest.importorskip("wavespectra")
    t, z, xy, _, _ = _sea(rng, 250.0, spread_s=np.deg2rad(25.0), duration=3600.0, n=400)
    z = z + 0.002 * rng.normal(size=z.size)
    r = sea_state(t, z, horizontal=xy if directional else None,
                  options=WaveOptions(window_s=1200.0, overlap=0.5))
    path = write_spectra(tmp_path / "spec.nc", r)
    ds = (wavespectra.read_netcdf(path) if directional
          else wavespectra.read_netcdf(path, specname="ef"))
    spec = ds.spec
    # Hm0 without wavespectra's f^-5 tail (WAVES.csv is the band's); Tp from the same
    # parabola (wavespectra evaluates frequencies in float32: 1e-6)
    np.testing.assert_allclose(spec.hs(tail=False).values, r.hm0_m, rtol=1e-9)
    np.testing.assert_allclose(spec.tp(smooth=True).values, r.tp_s, rtol=1e-5)
    np.testing.assert_allclose(spec.tm02().values, r.tm02_s, rtol=1e-9)
    np.testing.assert_allclose(spec.tm01().values, r.tm01_s, rtol=1e-9)
    assert ds.efth.attrs["units"] in ("m2 s", "m2 s degree-1")
    import xarray as xr

    raw = xr.open_dataset(path)
    assert raw.attrs["Conventions"] == "CF-1.8"
    assert raw["ef"].attrs["units"] == "m2 s" and raw["freq"].attrs["units"] == "Hz"
    assert raw["time"].dtype.kind == "M"                              # CF time decodes
    np.testing.assert_allclose(raw["hm0"].values, r.hm0_m)
    if directional:
        # the MEM spectrum keeps a1 and b1: wavespectra's Dm and spread are ours (1 deg)
        d = (spec.dm().values - np.rad2deg(r.dm_rad) + 180) % 360 - 180
        np.testing.assert_allclose(d, 0.0, atol=1.0)
        np.testing.assert_allclose(spec.dspr().values, np.rad2deg(r.spread_rad), atol=1.0)
        assert raw["dir"].attrs["standard_name"] == "sea_surface_wave_from_direction"
        assert "true north" in raw.attrs["direction_convention"]


@pytest.mark.parametrize("directional", [False, True])
def test_spec_nc_is_what_xarray_would_write(rng, tmp_path, directional):
    """write_spectra's own netCDF-3 writer against to_dataset(...).to_netcdf (scipy engine):
    the same variables, values, types and attributes read back, decoded or not (float
    attributes stay float64: scipy's writer alone would round them to float32)."""
    import xarray as xr

    from inscomp.waves import to_dataset

    t, z, xy, _, _ = _sea(rng, 250.0, spread_s=np.deg2rad(25.0), duration=2400.0, n=200)
    r = sea_state(t, z, horizontal=xy if directional else None)
    extra = {"command_line": "inscomp waves x.csv", "count": 3, "rate": 0.1 + 0.2}
    ours = write_spectra(tmp_path / "ours.nc", r, attrs=extra)
    theirs = tmp_path / "theirs.nc"
    to_dataset(r, attrs=extra).to_netcdf(theirs, engine="scipy", format="NETCDF3_64BIT")
    for decode in (False, True):
        with xr.open_dataset(ours, decode_times=decode) as a, \
                xr.open_dataset(theirs, decode_times=decode) as b:
            xr.testing.assert_identical(a, b)
            for v in b.variables:
                assert a[v].encoding.get("dtype") == b[v].encoding.get("dtype"), v
            assert a.attrs["rate"] == 0.1 + 0.2                   # float64 kept
            assert {k: type(v) for k, v in a.attrs.items()} == \
                {k: type(v) for k, v in b.attrs.items()}
