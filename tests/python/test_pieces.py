"""Unit tests of the validation pieces that need no FMU: demands, metrics, sensing, enumerations
from the modelDescription, report, plots, the command line's run list."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import fmpy
from eha_validation import cli, cosim, metrics, native, plots, report
from eha_validation.cosim import COL, NCOL, RunConfig, Timing
from eha_validation.demands import L_MAX, CsvDemand, SineCase
from eha_validation.fmu import FmuError, enumeration_code, enumeration_items, fmu_paths
from eha_validation.runner import RunSummary

from conftest import REPO_ROOT

DATA = Path(__file__).resolve().parent / "data"
MODEL_DESCRIPTIONS = REPO_ROOT / "modelDescription"


def test_sine_cases_match_the_paper_and_their_derivatives():
    t = np.linspace(0.0, 10.0, 100001)
    for case, (w1, w2) in ((1, (0.5 * math.pi, math.pi)), (2, (1.6 * math.pi, 2 * math.pi))):
        d = SineCase(case).sample(t)
        # SineCase calls the C library's scalar sin, np.sin NumPy's own (dispatched by CPU: SVML,
        # SIMD routines or libm, each within a few ulp): a few ulp of 1 × 0.029 m ≲ 1e-16 m,
        # inside 1e-15 m.
        assert np.allclose(d[:, 0], 0.5 * L_MAX * np.sin(w1 * t), rtol=0, atol=1e-15)
        assert np.allclose(d[:, 1], 0.5 * L_MAX * np.sin(w2 * t), rtol=0, atol=1e-15)
        assert abs(np.max(np.abs(d[:, :2])) - 0.029) < 1e-6
        # Analytic derivatives against central differences of the sampled signal.
        h = t[1] - t[0]
        for i in range(2):
            v = np.gradient(d[:, i], h)
            a = np.gradient(d[:, 2 + i], h)
            assert np.max(np.abs(v[1:-1] - d[1:-1, 2 + i])) < 1e-6 * np.max(np.abs(d[:, 2 + i]))
            assert np.max(np.abs(a[1:-1] - d[1:-1, 4 + i])) < 1e-6 * np.max(np.abs(d[:, 4 + i]))
    with pytest.raises(ValueError):
        SineCase(3)


def test_csv_demand_reads_interpolates_and_rejects_bad_files(tmp_path):
    d = CsvDemand(DATA / "pick_and_place.csv")
    assert d.end_time == pytest.approx(6.0)
    assert not d.analytic_derivatives
    s = d.sample(np.array([0.0, 1.0, 1.005, 6.0, 7.0]))
    i = int(np.searchsorted(d.time, 1.0))
    assert s[1, 0] == pytest.approx(d.y[i, 0])
    assert s[2, 0] == pytest.approx(0.5 * (d.y[i, 0] + d.y[i + 1, 0]))  # linear interpolation
    assert s[4, 0] == pytest.approx(d.y[-1, 0])  # held after the end
    assert np.max(np.abs(d.y)) <= 0.029

    bad_header = tmp_path / "h.csv"
    bad_header.write_text("t,y1,y2\n0,0,0\n1,0,0\n")
    with pytest.raises(ValueError, match="time,y1_ref,y2_ref"):
        CsvDemand(bad_header)
    not_increasing = tmp_path / "n.csv"
    not_increasing.write_text("time,y1_ref,y2_ref\n0,0,0\n0,0.001,0\n")
    with pytest.raises(ValueError, match="increasing"):
        CsvDemand(not_increasing)
    millimetres = tmp_path / "mm.csv"
    millimetres.write_text("time,y1_ref,y2_ref\n0,0,0\n1,20,-15\n")
    with pytest.raises(ValueError, match="metres"):
        CsvDemand(millimetres)


def synthetic(
    controller="cdob_backstepping", case=1, load_model="paper", amp_e=(1e-4, 5e-5), u_amp=12.0, step=1e-3, stop=10.0
):
    """A record with known signals: e_i = amp_e[i]·sin(2πt), u = u_amp·sin(2πt) clipped at 10 V."""
    cfg = RunConfig(
        controller=controller, demand=SineCase(case), load_model=load_model, step=step, stop_time=stop
    )
    n = int(round(stop / step))
    t = np.arange(n + 1) * step
    rec = np.zeros((n + 1, NCOL))
    rec[:, COL["y1_ref"] : COL["y1_ref"] + 6] = cfg.demand.sample(t)
    s = np.sin(2 * math.pi * t)
    for i in (1, 2):
        rec[:, COL[f"y{i}"]] = rec[:, COL[f"y{i}_ref"]] + amp_e[i - 1] * s
        rec[:, COL[f"u{i}"]] = np.clip(u_amp * s, -10.0, 10.0)
        rec[:, COL[f"d{i}"]] = 100.0 * i * np.cos(t)
        rec[:, COL[f"d{i}_hat"]] = rec[:, COL[f"d{i}"]] + 2.0
        rec[:, COL[f"pL{i}"]] = 12e5 * s
    timing = Timing(steps=n, total=1.0, controller=0.3, plant=0.5, setup=0.01, call_floor=1e-7)
    return cosim.Result(cfg, t, rec, timing, 10.0, [])


def test_metrics_on_known_signals():
    r = synthetic()
    m = metrics.compute(r.t, r.rec, r.u_max, has_observer=True)
    assert m[0].max_e_mm == pytest.approx(0.1, rel=1e-6)
    assert m[1].max_e_mm == pytest.approx(0.05, rel=1e-6)
    assert m[0].rms_e_mm == pytest.approx(0.1 / math.sqrt(2), rel=1e-3)
    assert m[0].max_u_V == pytest.approx(10.0)
    # |12 sin| ≥ 10 for a fraction 1 − (2/π)·asin(10/12) of the time.
    assert m[0].sat_pct == pytest.approx(100 * (1 - 2 / math.pi * math.asin(10 / 12)), abs=0.25)
    assert m[1].max_d == pytest.approx(200.0, rel=1e-3)
    assert m[0].rms_obs == pytest.approx(2.0, rel=1e-9)
    assert m[0].max_pL_bar == pytest.approx(12.0, rel=1e-6)
    m4 = metrics.compute(r.t, r.rec, r.u_max, has_observer=False)
    assert m4[0].rms_obs == pytest.approx(100.0 / math.sqrt(2), rel=2e-2)  # RMS(d) of 100·cos t


def test_valve_activity_reproduces_the_golden_values_the_rust_lab_reproduces():
    """One definition in two languages (eha_lab::valve, eha_validation.metrics): both reproduce the
    shared golden values (tests/lab/src/valve.rs checks the same file) to 1e-12 relative, through
    the functions and through :func:`metrics.compute` on a record."""
    import tomllib

    golden = tomllib.loads((DATA / "valve_activity_golden.toml").read_text())["case"]
    assert [c["rate_hz"] for c in golden] == [10000.0, 1000.0]
    for c in golden:
        fs = c["rate_hz"]
        b, a = metrics.high_pass_coefficients(metrics.HIGH_PASS_HZ, fs)
        assert list(b) + list(a) == pytest.approx(c["b"] + c["a"], rel=1e-12, abs=0)
        n = int(10 * fs)
        u = [
            4 * math.sin(math.pi * (k / fs)) + 0.3 * math.sin(2 * math.pi * 180 * (k / fs))
            + 0.1 * math.cos(2 * math.pi * 2345 * (k / fs))
            for k in range(n)
        ]
        rms, pp = metrics.activity(metrics.high_pass(u, fs)[int(fs) :])
        assert (rms, pp) == pytest.approx((c["hf_rms_V"], c["hf_pp_V"]), rel=1e-12, abs=0)
        # The same through the record: rows t_0 .. t_n, the window [1, 10] s.
        t = np.arange(n + 1) * (1.0 / fs)
        rec = np.zeros((n + 1, NCOL))
        rec[:n, COL["u1"]] = u
        m = metrics.compute(t, rec, 10.0, True, required=(9.0, 10.0))
        assert (m[0].u_hf_rms_V, m[0].u_hf_pp_V) == pytest.approx((c["hf_rms_V"], c["hf_pp_V"]), rel=1e-12, abs=0)
        assert m[1].u_hf_rms_V == 0.0
        # Rail time counts as noise's only where the plant needs less than u_max.
        assert (m[0].u_req_V, m[0].noise_rail_pct) == (9.0, m[0].sat_pct)
        assert math.isnan(m[1].noise_rail_pct)


def test_metric_window_excludes_the_start_up():
    r = synthetic()
    r.rec[: int(0.5 / r.config.step), COL["y1"]] += 0.01  # a 10 mm transient before t = 1 s
    m = metrics.compute(r.t, r.rec, r.u_max, True)
    assert m[0].max_e_mm == pytest.approx(0.1, rel=1e-6)
    m0 = metrics.compute(r.t, r.rec, r.u_max, True, metrics.Window(0.0, 10.0))
    assert m0[0].max_e_mm > 10.0


def test_native_comparisons(tmp_path):
    r = synthetic(step=1e-4)
    m = metrics.compute(r.t, r.rec, r.u_max, True)
    # What the native table prints and the comparison reads (native.NATIVE_METRIC), valve activity included.
    compared = set(native.NATIVE_METRIC.values())
    assert {"u_hf_rms_V", "u_hf_pp_V"} <= compared
    printed = [{k: (float(f"{v:.4f}"), 4) for k, v in mi.as_dict().items() if k in compared} for mi in m]
    assert native.compare_metrics(m, printed).ok
    hf = [dict(p) for p in printed]
    hf[0]["u_hf_rms_V"] = (printed[0]["u_hf_rms_V"][0] + 2e-4, 4)
    res = native.compare_metrics(m, hf)
    assert not res.ok and res.metric == "u_hf_rms_V"
    off = [dict(p) for p in printed]
    off[1]["max_e_mm"] = (printed[1]["max_e_mm"][0] + 2e-4, 4)
    res = native.compare_metrics(m, off)
    assert not res.ok and res.metric == "max_e_mm"
    assert not native.compare_metrics(m, ["FAILED: at t = 3 s: diverged", printed[1]]).ok

    # A native series at 1 kHz, printed exactly: identical -> 0; a one-sample delay -> caught.
    k = np.arange(0, len(r.t) - 1, 10)
    head = list(native.SERIES_COLUMNS)

    def write(path, shift):
        with open(path, "w") as fh:
            fh.write("t_s," + ",".join(head) + "\n")
            for j in k:
                src = max(j - shift, 0)
                vals = [r.rec[src, COL[native.SERIES_COLUMNS[h]]] for h in head]
                fh.write(repr(float(r.t[j])) + "," + ",".join(repr(float(v)) for v in vals) + "\n")

    write(tmp_path / "same.csv", 0)
    same = native.compare_trajectories(r.t, r.rec, tmp_path / "same.csv", 1e-4)
    # Exact: the same doubles, printed with repr (shortest round trip) and read back.
    assert same.ok and same.max_rel == 0.0 and same.samples == len(k)
    write(tmp_path / "late.csv", 1)
    late = native.compare_trajectories(r.t, r.rec, tmp_path / "late.csv", 1e-4)
    assert not late.ok and late.max_rel > 1e-4


def _summary(r):
    env_t, env = plots.error_envelope(r)
    return RunSummary(
        config=r.config,
        metrics=metrics.compute(r.t, r.rec, r.u_max, r.config.has_observer),
        timing=r.timing,
        wall=1.0,
        envelope_t=env_t,
        envelope=env,
        u_max=10.0,
    )


def test_report_tables_checks_and_files(tmp_path):
    results = [
        _summary(synthetic(controller=k, amp_e=(a, a / 2)))
        for k, a in (
            ("cdob_backstepping", 5e-5),
            ("hdob_backstepping", 6e-5),
            ("flatness_pidob", 2e-4),
            ("robust_hinf", 1e-3),
        )
    ]
    results.append(RunSummary(config=RunConfig(controller="cdob_backstepping", demand=SineCase(2), load_model="paper"), error="FmuError: boom"))
    txt = report.terminal_table(results)
    assert "CDOB" in txt and "Robust H∞" in txt and "FAILED" in txt and "~0.1 mm (Fig. 6)" in txt
    cs = report.checks(results)
    rank = [c for c in cs if "ranking" in c.what]
    assert len(rank) == 1 and rank[0].ok
    h = [c for c in cs if "H∞ case1" in c.what]
    assert h and h[0].ok  # 1 mm
    report.write_csv(results, tmp_path / "r.csv")
    report.write_markdown(results, cs, tmp_path / "r.md", ["pre"])
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * len(results)
    # The existing columns keep their order; the valve activity is appended after them.
    head = lines[0].split(",")
    assert head[-6:] == ["paper_claim", "error", "u_hf_rms_V", "u_hf_pp_V", "u_req_V", "noise_rail_pct"]
    assert head[7:14] == ["max_e_mm", "rms_e_mm", "max_u_V", "sat_pct", "max_d", "rms_obs", "max_pL_bar"]
    md_head = report.table_header(False)
    assert md_head[-5:] == ["paper", "u >50 Hz RMS (V)", "u >50 Hz p-p (V)", "required max|u| (V)", "noise rail (%)"]
    md = (tmp_path / "r.md").read_text()
    assert "| paper |" in md and "FmuError: boom" in md and "µs" in md
    # A broken ranking is reported as a failure.
    results[0].metrics = (metrics.ActuatorMetrics(**{**results[0].metrics[0].as_dict(), "max_e_mm": 5.0}), results[0].metrics[1])
    assert not [c for c in report.checks(results) if "ranking" in c.what][0].ok


def test_plots_write_pngs(tmp_path):
    r = synthetic(controller="cdob_backstepping")
    p = plots.run_figure(r, tmp_path / "run.png", metrics.compute(r.t, r.rec, r.u_max, True))
    assert p.stat().st_size > 20000
    r4 = synthetic(controller="robust_hinf")
    plots.run_figure(r4, tmp_path / "run4.png")
    ctrls = ("cdob_backstepping", "hdob_backstepping", "flatness_pidob", "robust_hinf")
    entries = [_summary(synthetic(controller=k, case=c)) for k in ctrls for c in (1, 2)]
    s = plots.summary_figure(entries, "paper", tmp_path / "summary.png", 1e-3)
    assert s.stat().st_size > 20000


def test_missing_fmus_give_a_clear_message(tmp_path):
    with pytest.raises(FmuError, match="eha-packager"):
        fmu_paths(tmp_path)


def test_run_config_defaults_follow_the_load_model():
    c = cosim.make_config("cdob_backstepping", case=1, load_model="coupled")
    assert c.effective_preset == "coupled_arm" and c.effective_reference_source == "inputs"
    assert c.effective_velocity_source == "measured"
    p = cosim.make_config("robust_hinf", case=2, load_model="paper")
    assert p.effective_preset == "paper" and not p.has_observer
    u = cosim.make_config("cdob_backstepping", csv=str(DATA / "pick_and_place.csv"))
    assert u.effective_reference_source == "filtered" and u.effective_derivative_method == "dsc"
    r = cosim.make_config("cdob_backstepping", sensing="realistic")
    assert r.effective_velocity_source == "estimated" and "sensing-realistic" in r.key
    with pytest.raises(ValueError):
        cosim.Sensing("broken", position_noise_rms=-1.0)


def test_native_summary_line_gives_the_compute_per_step():
    line = "32 runs of 10 s at 10000 Hz in 7.6 s wall (15.2 s summed over runs, 2 threads)\n"
    assert native.per_step_us("table...\n" + line) == pytest.approx(15.2e6 / (32 * 100000))
    assert native.per_step_us("no summary") is None


def _model_description(name: str, bench: bool | None = None) -> str:
    """The committed modelDescription's text; `bench` True/False: with/without a `bench` preset."""
    xml = (MODEL_DESCRIPTIONS / f"{name}.xml").read_text()
    if bench is None:
        return xml
    xml = re.sub(r'\s*<Item name="bench"[^>]*/>', "", xml)
    if bench:
        items = enumeration_items(fmpy.read_model_description(str(MODEL_DESCRIPTIONS / f"{name}.xml")), "preset")
        marker = '<Item name="paper"'
        assert marker in xml
        xml = xml.replace(marker, f'<Item name="bench" value="{max(items.values()) + 1}"/>\n        {marker}', 1)
    return xml


def test_enumeration_codes_come_from_the_model_description(tmp_path):
    md = fmpy.read_model_description(str(MODEL_DESCRIPTIONS / "EhaController.xml"))
    items = enumeration_items(md, "controller")
    assert set(items) >= {"cdob_backstepping", "hdob_backstepping", "flatness_pidob", "robust_hinf"}
    # The codes are the ones the XML declares, wherever they are.
    xml = _model_description("EhaController")
    for name, code in items.items():
        assert f'<Item name="{name}" value="{code}"' in xml
        assert enumeration_code(md, "controller", name) == code
    with pytest.raises(FmuError, match="no item 'pid'.*cdob_backstepping"):
        enumeration_code(md, "controller", "pid")
    with pytest.raises(FmuError, match="not an Enumeration"):
        enumeration_items(md, "u_max")
    # A renumbered enumeration is followed, not contradicted.
    renumbered = tmp_path / "modelDescription.xml"
    renumbered.write_text(xml.replace('<Item name="robust_hinf" value="4"', '<Item name="robust_hinf" value="7"'))
    assert enumeration_code(fmpy.read_model_description(str(renumbered)), "controller", "robust_hinf") == 7


def test_realistic_sensing_adds_noise_quantises_positions_and_hides_the_velocity():
    r = synthetic(step=1e-4, stop=2.0)
    cfg = r.config.with_(sensing=cosim.REALISTIC_SENSING, sensing_seed=7)
    sense, cin = cosim._sensor(cfg, r.rec)
    for k in range(len(r.t)):
        sense(k)
    true = r.rec[:, cosim._C_IN.start : cosim._C_IN.start + len(cosim.MEASURED)]
    pos, vel, p = cin[:, 0:2], cin[:, 2:4], cin[:, 4:6]
    assert np.all(vel == 0.0)  # no velocity sensor
    q = cosim.REALISTIC_SENSING.position_quantum
    assert np.max(np.abs(pos / q - np.rint(pos / q))) < 1e-6  # on the 1 µm grid
    # Noise of 1 µm RMS, then rounding to 1 µm: the error's RMS is sqrt(1 + 1/12) µm.
    assert np.std(pos - true[:, 0:2]) == pytest.approx(math.sqrt(1 + 1 / 12) * 1e-6, rel=0.03)
    assert np.std(p - true[:, 4:6]) == pytest.approx(0.05e5, rel=0.03)
    assert np.array_equal(cin[:, 6:8], true[:, 6:8])  # spool positions unchanged
    assert np.array_equal(cin[:, 8:], r.rec[:, COL["y1_ref"] : COL["y1_ref"] + 6])  # the demand follows
    # The same seed gives the same noise, bit for bit (one process, one NumPy, the same generator
    # stream); another seed another.
    sense2, cin2 = cosim._sensor(cfg, r.rec)
    sense3, cin3 = cosim._sensor(cfg.with_(sensing_seed=8), r.rec)
    for k in range(len(r.t)):
        sense2(k)
        sense3(k)
    assert np.array_equal(cin, cin2) and not np.array_equal(cin, cin3)


def _cli_configs(tmp_path, argv, bench_declared: bool):
    cxml = tmp_path / "EhaController.xml"
    cxml.write_text(_model_description("EhaController", bench_declared))
    messages = []
    cfgs = cli.build_configs(
        cli.parse_args(argv),
        fmpy.read_model_description(str(cxml)),
        fmpy.read_model_description(str(MODEL_DESCRIPTIONS / "EhaArmPlant.xml")),
        log=messages.append,
    )
    return cfgs, messages


def test_bench_rows_follow_the_preset_the_fmu_declares(tmp_path):
    argv = ["--controllers", "cdob_backstepping,robust_hinf", "--cases", "2", "--step", "1e-4"]
    plain, msgs = _cli_configs(tmp_path, argv, bench_declared=False)
    assert len(plain) == 2 * 2 and all(c.sensing.ideal for c in plain)
    assert msgs and "no preset 'bench'" in msgs[0]
    with_bench, msgs = _cli_configs(tmp_path, argv, bench_declared=True)
    bench = [c for c in with_bench if c.preset == "bench"]
    assert not msgs and len(bench) == len(plain) // 2 and len(with_bench) == len(plain) + len(bench)
    assert {c.load_model for c in bench} == {"coupled"}  # the arm the bench preset models
    assert all(c.sensing == cosim.REALISTIC_SENSING and c.effective_velocity_source == "estimated" for c in bench)
    assert all(not c.controller_params and not c.plant_params for c in bench)  # nominal plant
    off, _ = _cli_configs(tmp_path, argv + ["--bench", "off"], bench_declared=True)
    assert len(off) == len(plain)


def test_unknown_enumeration_names_are_refused_before_anything_runs(tmp_path):
    with pytest.raises(SystemExit, match="no controller 'pid'.*cdob_backstepping"):
        _cli_configs(tmp_path, ["--controllers", "pid"], bench_declared=False)
    with pytest.raises(SystemExit, match="no load_model 'rigid'"):
        _cli_configs(tmp_path, ["--load-models", "rigid"], bench_declared=False)
    with pytest.raises(SystemExit, match="no preset 'best'"):
        _cli_configs(tmp_path, ["--preset", "best"], bench_declared=False)
