"""The vector kernels (four axes per LLVM vector) and their scalar twins: the same bits on
random inputs, a safe fallback when a numba/llvmlite release rejects the vector code, and
stream states that record the lane layout."""

import json
import os
import warnings

import llvmlite
import numba
import numpy as np
import pytest

from inscomp._kernels import accel, lanes
from inscomp.errors import ConfigError
from inscomp.thesis import online
from inscomp.thesis.compensate import ThesisGains, ThesisLawState, run_law
from inscomp.thesis.harmonic import harmonic_periodic, model_for
from inscomp.thesis.kalman import KalmanModel, new_state
from inscomp.thesis.pipeline import ProcessOptions
from inscomp.thesis.spectrum import dominant_frequency

DT = 0.01   # s
AXES = (1, 2, 3, 4, 5, 8)


@pytest.fixture
def paths(monkeypatch):
    """``run(fn)``: ``fn()`` on the vector path, then on the scalar path; the decision of the
    process is restored afterwards."""
    previous, passed = lanes._decided, set(lanes._passed)
    monkeypatch.delenv(lanes.ENV_VAR, raising=False)
    lanes.force(None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lanes.LanesFallbackWarning)
        if not lanes.enabled():
            pytest.skip("the vector kernels do not run with this numba/llvmlite")

    def run(fn):
        out = []
        for use_vectors in (True, False):
            lanes.force(use_vectors)
            out.append(fn())
        return out

    yield run
    lanes.force(previous)
    lanes._passed.update(passed)


@pytest.fixture
def fresh_decision(monkeypatch):
    """The decision taken again at the next use (checks included, whatever the environment
    of the test run says); restored afterwards."""
    previous, passed = lanes._decided, set(lanes._passed)
    monkeypatch.delenv(lanes.ENV_VAR, raising=False)
    lanes.force(None)
    yield
    lanes.force(previous)
    lanes._passed.update(passed)


def _assert_same_bits(a, b):
    for x, y in zip(a, b, strict=True):
        assert x.shape == y.shape
        assert np.array_equal(x.view(np.uint64), y.view(np.uint64))   # bit for bit


def _law_run(a, k, model, rule):
    gains = ThesisGains(alpha_v=np.linspace(0.2, 0.6, k), alpha_p=np.linspace(0.1, 0.5, k),
                        beta_v=np.linspace(1.0, 6.0, k), beta_p=np.linspace(0.5, 4.0, k))
    km = None if model is None else KalmanModel(model=model, q=0.04 if model == "random-walk"
                                                else 40.0, r=4e-4)
    kf = None if km is None else new_state(k, km, DT)
    st = ThesisLawState.new(k, 37)
    v, x = np.empty_like(a), np.empty_like(a)
    run_law(a, DT, km, kf, rule, 37, gains, np.linspace(-1e-4, 1e-4, k), np.full(k, 1e-6), st,
            v, x)
    # the lanes of the axes (a partial group's unused lanes are scratch)
    tabs = [st.tab[j // lanes.LANES, :, :, j % lanes.LANES] for j in range(k)]
    return [v, x, st.int_a, st.int_v, st.vx, st.law, *tabs] + ([] if kf is None else [kf])


@pytest.mark.parametrize("k", AXES)
@pytest.mark.parametrize("model, rule", [(None, "trapezoidal"), ("random-walk", "simpson"),
                                         ("constant-jerk", "rectangular")])
def test_thesis_law_same_bits_on_both_paths(paths, rng, k, model, rule):
    """Several blocks of the 37-sample period and two tiles of the steady loop."""
    a = np.cumsum(rng.normal(scale=0.05, size=(2 * accel.LAW_TILE + 500, k)), axis=0)
    vec, sca = paths(lambda: _law_run(a, k, model, rule))
    _assert_same_bits(vec, sca)


@pytest.mark.parametrize("k", AXES)
@pytest.mark.parametrize("harmonics", [3, 2])
def test_harmonic_filter_same_bits_on_both_paths(paths, rng, k, harmonics):
    t = np.arange(6000) * DT
    z = (np.sin(2 * np.pi * 0.2 * t)[:, None] * rng.uniform(0.5, 2.0, k)
         + 0.1 + 0.02 * rng.normal(size=(t.size, k)))
    model = model_for(0.2, np.full(k, 4e-4), DT, harmonics=harmonics)

    def run():
        v, x, b, st = harmonic_periodic(z, DT, model)
        return [v, x, b, st.X, st.P, st.K, st.flags]

    vec, sca = paths(run)
    _assert_same_bits(vec, sca)


@pytest.mark.parametrize("k", AXES)
def test_cic_decimation_same_bits_on_both_paths(paths, rng, k):
    """A record long enough to be decimated (by 12 for the 2 Hz band at 100 Hz)."""
    n = (1 << 18) + 777
    t = np.arange(n) * DT
    x = np.sin(2 * np.pi * 0.17 * t)[:, None] + 0.3 * rng.normal(size=(n, k))

    def run():
        spec = dominant_frequency(x, 1.0 / DT, f_max=2.0)
        return [np.array([spec.f0_hz]), spec.magnitude, spec.amplitude]

    vec, sca = paths(run)
    _assert_same_bits(vec, sca)


def _all_three(rng):
    """Outputs of the three vector-capable kernels through their wrappers."""
    a = np.cumsum(rng.normal(scale=0.05, size=(3000, 5)), axis=0)
    law = _law_run(a, 5, "random-walk", "trapezoidal")
    v, x, b, _ = harmonic_periodic(a, DT, model_for(0.2, np.full(5, 4e-4), DT))
    spec = dominant_frequency(np.tile(a, (90, 1)), 1.0 / DT, f_max=2.0)
    return law + [v, x, b, spec.amplitude]


def _rejected_intrinsics():
    # what LLVM says of an intrinsic whose mangled name does not match the pointer type
    raise RuntimeError("LLVM ERROR: Intrinsic name not mangled correctly for type arguments! "
                       "Should be: llvm.masked.load.v4f64.p0")


def _wrong_cic(real):
    def lanes_kernel(x, dec, w, out):
        real(x, dec, w, out)
        out[0, -1] = np.nextafter(out[0, -1], np.inf)   # one unit in the last place
    return lanes_kernel


@pytest.mark.parametrize("failure", ["rejected", "wrong number"])
def test_fallback_warns_once_and_gives_the_same_numbers(fresh_decision, monkeypatch, failure):
    lanes.force(True)
    expected = _all_three(np.random.default_rng(5))
    lanes.force(None)
    if failure == "rejected":
        monkeypatch.setattr(lanes, "_check_intrinsics", _rejected_intrinsics)
    else:
        monkeypatch.setattr(accel, "_decimate_cic3_lanes", _wrong_cic(accel._decimate_cic3_lanes))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = _all_three(np.random.default_rng(5))
        again = _all_three(np.random.default_rng(5))
    fallbacks = [w for w in caught if issubclass(w.category, lanes.LanesFallbackWarning)]
    assert len(fallbacks) == 1
    text = str(fallbacks[0].message)
    assert f"numba {numba.__version__}" in text
    assert f"llvmlite {llvmlite.__version__}" in text
    assert ("not mangled correctly" if failure == "rejected" else "other numbers") in text
    assert lanes.enabled() is False
    _assert_same_bits(expected, got)
    _assert_same_bits(expected, again)


def test_environment_variable_selects_the_scalar_path_silently(fresh_decision, monkeypatch):
    monkeypatch.setenv(lanes.ENV_VAR, "0")
    monkeypatch.setattr(lanes, "_check_intrinsics", _rejected_intrinsics)  # never reached
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert lanes.enabled() is False


def test_environment_variable_compiles_no_vector_code(cli_process):
    """A process started with INSCOMP_LANES=0 runs the scalar kernels only."""
    code = ("import numpy as np\n"
            "from inscomp._kernels import accel\n"
            "from inscomp.thesis.compensate import ThesisGains, thesis_periodic\n"
            "a = np.random.default_rng(1).normal(size=(500, 3))\n"
            "thesis_periodic(a, 0.01, 20, ThesisGains.table2())\n"
            "print(len(accel._thesis_law_lanes.signatures), "
            "len(accel._thesis_law_scalar.signatures))\n")
    env = dict(os.environ, **{lanes.ENV_VAR: "0"})
    r = cli_process.python(code, flags=["-W", "error"], env=env)
    assert r.code == 0, r.err
    assert r.out.split() == ["0", "1"]


# ---------------------------------------------------------------------------------------
# stream states: the lane layout of the law's tables travels with them
# ---------------------------------------------------------------------------------------

def _processor():
    return online.OnlineProcessor("periodic-thesis", ("x", "y", "z"), DT,
                                  options=ProcessOptions(f0_hz=0.25))


def _signal(rng, n=4000):
    t = np.arange(n) * DT
    return (np.sin(2 * np.pi * 0.25 * t)[:, None] * [0.5, 1.0, 2.0] + 0.05
            + 0.02 * rng.normal(size=(n, 3)))


def test_a_state_saved_on_one_path_resumes_on_the_other(paths, rng, tmp_path):
    f = _signal(rng)

    def run():
        whole = _processor().push(f)
        first = _processor()
        head = first.push(f[:1500])
        first.save(tmp_path / "state.npz")
        lanes.force(not lanes._decided)          # resume on the other path
        rest = online.OnlineProcessor.load(tmp_path / "state.npz")[0].push(f[1500:])
        return [*whole, *(np.concatenate(p) for p in zip(head, rest, strict=True))]

    vec, sca = paths(run)
    _assert_same_bits(vec[:2], vec[2:])
    _assert_same_bits(vec, sca)


def _rewrite_layout(path, key, value):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["meta"].tobytes().decode())
    meta["layout"][key] = value
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(path, **arrays)


@pytest.mark.parametrize("key, value", [("lanes", 2 * lanes.LANES),
                                        ("kernels", accel.LAYOUT_VERSION + 1)])
def test_a_state_of_another_lane_layout_is_refused(rng, tmp_path, key, value):
    proc = _processor()
    proc.push(_signal(rng, 1000))
    path = proc.save(tmp_path / "state.npz")
    _rewrite_layout(path, key, value)
    with pytest.raises(ConfigError, match=f"layout .*'{key}': {value}.*start again without"):
        online.load_state(path)
