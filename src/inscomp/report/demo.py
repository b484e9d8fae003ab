"""``inscomp demo``: the thesis's experiments on built-in simulated data, measured.

1. ``thesis-stationary`` (60 s at rest) -> calibration of ``d_v``, ``d_p`` (Table 1).
2. ``thesis-oscillating`` (0.3 m at 0.2 Hz on three axes) -> Kalman filter (Fig. 8-9),
   double integration without / with constant compensation (Fig. 10-14), FFT (Fig. 15),
   periodic compensation by the thesis's law and by inscomp's harmonic filter (Fig. 16-18).
3. ``metrics.json``: per method and axis, the maximum and RMS position error against the
   truth after the first two periods; the comparison of the integration rules and of the
   denoising filters; the targets of the thesis-pipeline issue with pass/fail.

Everything is written into one folder that appears only when complete.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from inscomp.records import ImuRecord
from inscomp.report.html import Report
from inscomp.report.thesis import fig_acceleration, fig_axis, fig_position, fig_spectrum
from inscomp.sim.thesis import simulate
from inscomp.thesis.calibration import calibrate
from inscomp.thesis.compensate import ThesisGains
from inscomp.thesis.integrate import RULES, cumulative
from inscomp.thesis.kalman import KalmanModel, kalman_filter, kalman_smooth, q_for_cutoff
from inscomp.thesis.pipeline import METHODS, ProcessOptions, process
from inscomp.validate import validate_record

__all__ = ["run_demo", "TARGETS"]

#: Targets of the thesis-pipeline issue on the thesis-oscillating scenario.
TARGETS = {
    "constant_min_max_error_m": 1.0,   # constant compensation leaves metre-level error
    "thesis_law_max_error_m": 0.05,    # the thesis reports 0.05 m
    "best_max_error_m": 0.01,          # inscomp's best method
}
#: The thesis's Table 1 (velocity bias per step [m/s], distance bias per step [m]).
THESIS_TABLE1 = {"x": (-0.0012955, -0.000081), "y": (-0.0017321, 0.000041),
                 "z": (-0.0021636, -0.000024)}

_LABELS = {"none": "no compensation", "constant": "constant (eq. 10-14)",
           "periodic-thesis": "thesis periodic law (eq. 15-16)",
           "periodic": "inscomp harmonic filter"}


def _record(sim) -> ImuRecord:
    c = sim.columns
    rec = ImuRecord(time=c["time"], f_b=np.stack([c["ax"], c["ay"], c["az"]], axis=1),
                    source="simulated")
    return validate_record(rec).record


def _truth(sim, prefix: str) -> np.ndarray:
    c = sim.columns
    return np.stack([c[f"{prefix}{a}_true"] for a in "xyz"], axis=1)


def _errors(est, truth, mask, axes="xyz") -> dict:
    e = est[mask] - truth[mask]
    return {a: {"max_abs_m": float(np.abs(e[:, j]).max()),
                "rms_m": float(np.sqrt(np.mean(e[:, j] ** 2)))} for j, a in enumerate(axes)}


def _rule_orders() -> dict:
    """Closed-form check of the rules: error of the integral of cos t over [0, 2] vs step."""
    out = {}
    for rule in RULES:
        errs = []
        steps = [0.1, 0.05, 0.025, 0.0125]
        for h in steps:
            t = np.arange(0.0, 2.0 + h / 2, h)
            s = cumulative(np.cos(t), h, rule)
            errs.append(float(abs(s[-1] - np.sin(t[-1]))))
        order = float(np.polyfit(np.log(steps), np.log(errs), 1)[0])
        out[rule] = {"steps_s": steps, "abs_error": errs, "observed_order": order}
    return out


def run_demo(out, *, seed: int = 0, quiet: bool = False) -> dict:
    """Run the demo into folder ``out``; returns the metrics (also in ``metrics.json``).

    Parameters
    ----------
    out : path
        Folder to write (replaced if it exists, once the new one is complete).
    seed : int
        Seed of the stationary record; the oscillating record uses ``seed + 1``.
    quiet : bool
        Unused for now (the demo takes a few seconds).
    """
    out = Path(out)
    st_sim = simulate("thesis-stationary", seed=seed)
    osc_sim = simulate("thesis-oscillating", seed=seed + 1)
    st = _record(st_sim)
    osc = _record(osc_sim)
    dt = st.dt
    axes = osc.axes

    # 1. calibration (Table 1)
    cal = calibrate(st)
    # stationary record: distance without / with constant compensation (Fig. 10-11)
    st_none = process(st, method="none", calibration=cal,
                      options=ProcessOptions(keep_filtered=True))
    st_const = process(st, method="constant", calibration=cal)

    # 2. oscillating record, every method
    opts = ProcessOptions(keep_filtered=True)
    res = {m: process(osc, method=m, calibration=cal, options=opts) for m in METHODS}
    p_true = _truth(osc_sim, "p")
    v_true = _truth(osc_sim, "v")
    a_true = _truth(osc_sim, "a")
    f_true = osc_sim.config["motion"]["frequency_hz"]
    t = osc.time - osc.time[0]
    mask = t >= 2.0 / f_true
    metrics: dict = {"scenario": {"stationary": st_sim.config, "oscillating": osc_sim.config,
                                  "seed": seed},
                     "error_window": f"t >= {2.0 / f_true:g} s (after the first two periods)",
                     "methods": {}}
    for m, r in res.items():
        metrics["methods"][m] = {
            "label": _LABELS[m], "position_error": _errors(r.x, p_true, mask),
            "velocity_error": {
                a: {"max_abs_m_s": float(np.abs(r.v[mask, j] - v_true[mask, j]).max()),
                    "rms_m_s": float(np.sqrt(np.mean((r.v[mask, j] - v_true[mask, j]) ** 2)))}
                for j, a in enumerate(axes)}}
    spec = res["periodic-thesis"].spectrum
    metrics["spectrum"] = spec.as_dict()
    metrics["calibration"] = cal.to_dict()
    metrics["thesis_table1"] = THESIS_TABLE1

    # integration rules on the constant method, and their order on a closed form
    rule_err = {}
    for rule in RULES:
        r = process(osc, method="constant", calibration=cal, options=ProcessOptions(rule=rule))
        rule_err[rule] = _errors(r.x, p_true, mask)
    metrics["integration_rules"] = {"constant_method_position_error": rule_err,
                                    "closed_form_cos": _rule_orders()}

    # denoising filters: RMS error of the filtered acceleration against the true one
    r_noise = np.asarray(cal.noise_var)
    kal = {}
    for model in ("random-walk", "constant-jerk"):
        km = KalmanModel(model=model,
                         q=tuple(q_for_cutoff(0.05 / dt, dt, float(r), model) for r in r_noise),
                         r=tuple(r_noise))
        filt, _ = kalman_filter(osc.f_b, dt, km)
        smooth = kalman_smooth(osc.f_b, dt, km)
        bias = osc_sim.columns
        b_true = np.stack([bias[f"b{a}_true"] for a in "xyz"], axis=1)
        kal[model] = {
            "filter_rms_m_s2": [float(v) for v in
                                np.sqrt(np.mean((filt - b_true - a_true)[mask] ** 2, axis=0))],
            "smoother_rms_m_s2": [float(v) for v in
                                  np.sqrt(np.mean((smooth - b_true - a_true)[mask] ** 2, axis=0))],
        }
    kal["raw_rms_m_s2"] = [float(v) for v in
                           np.sqrt(np.mean((osc.f_b - b_true - a_true)[mask] ** 2, axis=0))]
    metrics["kalman"] = kal

    worst = {m: max(e["max_abs_m"] for e in metrics["methods"][m]["position_error"].values())
             for m in METHODS}
    metrics["targets"] = {
        "constant_leaves_metre_level": {"target_min_m": TARGETS["constant_min_max_error_m"],
                                        "achieved_m": worst["constant"],
                                        "met": (worst["constant"]
                                                >= TARGETS["constant_min_max_error_m"])},
        "thesis_law": {"target_max_m": TARGETS["thesis_law_max_error_m"],
                       "achieved_m": worst["periodic-thesis"],
                       "met": worst["periodic-thesis"] <= TARGETS["thesis_law_max_error_m"]},
        "best_method": {"target_max_m": TARGETS["best_max_error_m"], "method": "periodic",
                        "achieved_m": worst["periodic"],
                        "met": worst["periodic"] <= TARGETS["best_max_error_m"]},
    }

    # ---- report ----------------------------------------------------------------------
    rep = Report("inscomp demo — the thesis's experiments, measured")
    rep.add_text("What this is",
                 "Two simulated records stand in for the thesis's experiments (Nguyen Duy Anh, "
                 "2006, ch. 4): 60 s of a 3-axis accelerometer at rest at 100 Hz, used to "
                 "calibrate the constant drift gains, and 60 s of the same sensor shaken "
                 "sinusoidally (0.3 m at 0.2 Hz on x, y and z, starting from rest) whose bias "
                 "has moved since the calibration and drifts slowly. Position errors are against "
                 "the simulation's truth, " + metrics["error_window"] + ".")
    rows = [[_LABELS[m]] + [metrics["methods"][m]["position_error"][a]["max_abs_m"] for a in axes]
            + [metrics["methods"][m]["position_error"][a]["rms_m"] for a in axes] for m in METHODS]
    rep.add_table("Position error [m]", ["method", "max x", "max y", "max z", "RMS x", "RMS y",
                                         "RMS z"], rows)
    tg = metrics["targets"]
    rep.add_table("Targets", ["target", "wanted", "achieved [m]", "met"], [
        ["constant compensation leaves metre-level error",
         f">= {tg['constant_leaves_metre_level']['target_min_m']} m",
         tg["constant_leaves_metre_level"]["achieved_m"], tg["constant_leaves_metre_level"]["met"]],
        ["thesis periodic law (Table 2 gains)", f"<= {tg['thesis_law']['target_max_m']} m",
         tg["thesis_law"]["achieved_m"], tg["thesis_law"]["met"]],
        ["inscomp harmonic filter", f"<= {tg['best_method']['target_max_m']} m",
         tg["best_method"]["achieved_m"], tg["best_method"]["met"]]],
        note="The thesis law is implemented as written with the interpretation documented in "
             "inscomp.thesis.compensate and docs/thesis-law.md; where it misses the thesis's "
             "0.05 m the number above is what it reaches, not bent to pass.")
    rep.add_table("Table 1 — calibrated bias for 60 s (stationary record)",
                  ["axis", "d_v [m/s per step]", "thesis d_v", "d_p [m per step]", "thesis d_p",
                   "bias [m/s²]", "noise σ [m/s²]"],
                  [[a, dv, THESIS_TABLE1[a][0], dp, THESIS_TABLE1[a][1], b, float(np.sqrt(r))]
                   for a, dv, dp, b, r in zip(cal.axes, cal.d_v, cal.d_p, cal.bias, cal.noise_var,
                                              strict=True)])
    g = ThesisGains.table2(axes)
    rep.add_table("Table 2 — periodic compensation parameters",
                  ["axis", "α_v", "α_p", "β_v", "β_p", "f0 [Hz]", "period [s]", "L [samples]"],
                  [[a, g.alpha_v[j], g.alpha_p[j], g.beta_v[j], g.beta_p[j], spec.f0_hz,
                    spec.period_s, spec.period_samples] for j, a in enumerate(axes)],
                  note=f"The thesis found 0.199967 Hz (period 5.0008 s) on its x axis; here the "
                       f"FFT of the filtered acceleration gives {spec.f0_hz:.6f} Hz against the "
                       f"simulated {f_true:g} Hz.")
    ts = st.time - st.time[0]
    rep.add_figure("fig08_measured", fig_acceleration(ts, st.f_b, st_none.a_filtered, axes,
                                                      "Fig. 8-9 analogue: stationary record, "
                                                      "measured and filtered"),
                   "Fig. 8-9: accelerometer at rest, measured (grey) and Kalman-filtered")
    rep.add_figure("fig10_no_compensation", fig_position(ts, {"no compensation": st_none.x}, axes,
                                                         "Fig. 10 analogue: distance without bias "
                                                         "compensation (at rest)"),
                   "Fig. 10: the stationary record double-integrated without compensation")
    rep.add_figure("fig11_constant", fig_position(ts, {"constant compensation": st_const.x}, axes,
                                                  "Fig. 11 analogue: distance with constant bias "
                                                  "compensation (at rest)"),
                   "Fig. 11: the same with the calibrated d_v, d_p")
    for j, a in enumerate(axes):
        rep.add_figure(f"fig{12 + j}_constant_{a}",
                       fig_axis(t, res["none"].a_filtered[:, j],
                                {"constant": res["constant"].x[:, j]}, a, p_true[:, j],
                                f"Fig. {12 + j} analogue: constant compensation, {a} axis"),
                       f"Fig. {12 + j}: oscillating record, constant compensation on {a}")
    rep.add_figure("fig15_fft", fig_spectrum(spec, axes),
                   "Fig. 15: FFT of the filtered acceleration")
    for j, a in enumerate(axes):
        rep.add_figure(f"fig{16 + j}_periodic_{a}",
                       fig_axis(t, res["none"].a_filtered[:, j],
                                {"thesis law": res["periodic-thesis"].x[:, j],
                                 "inscomp harmonic": res["periodic"].x[:, j]}, a, p_true[:, j],
                                f"Fig. {16 + j} analogue: periodic compensation, {a} axis"),
                       f"Fig. {16 + j}: periodic compensation on "
                       f"{a}: thesis law and inscomp's method")
    rows = [[rule] + [rule_err[rule][a]["max_abs_m"] for a in axes]
            + [metrics["integration_rules"]["closed_form_cos"][rule]["observed_order"]]
            for rule in RULES]
    rep.add_table("Integration rules (the thesis's future work)",
                  ["rule", "constant method max err x [m]", "y", "z", "observed order on cos t"],
                  rows,
                  note="Orders measured from the error of the integral of cos t over [0, 2 s] at "
                       "four steps. On the oscillating record the rule hardly matters: the drift "
                       "dominates.")
    rep.add_table("Denoising filters: RMS error of the filtered acceleration [m/s²]",
                  ["filter", "x", "y", "z"],
                  [["measured (no filter)"] + kal["raw_rms_m_s2"]]
                  + [[f"{m} filter"] + kal[m]["filter_rms_m_s2"]
                     for m in ("random-walk", "constant-jerk")]
                  + [[f"{m} RTS smoother"] + kal[m]["smoother_rms_m_s2"]
                     for m in ("random-walk", "constant-jerk")])
    rep.add_settings({"seed": seed, "calibration": cal.to_dict(),
                      "process_settings": {m: r.settings for m, r in res.items()}})
    from inscomp.io import write_table

    rep.add_file("metrics.json", lambda p: p.write_text(json.dumps(metrics, indent=2) + "\n"))
    rep.add_file("calibration.json", lambda p: cal.save(p))
    rep.add_file("data/thesis-stationary.csv", lambda p: write_table(p, st_sim.columns))
    rep.add_file("data/thesis-oscillating.csv", lambda p: write_table(p, osc_sim.columns))
    rep.write(out)
    return metrics
