"""The two packaged FMUs in closed loop in fmpy over a short horizon: the paper's ranking and the
magnitudes the acceptance targets set.

Horizon 3 s at the default 1e-4 s communication step, metrics over t ∈ [1, 3] s (the start-up
transient is excluded as in the full validation's [1, 10] s window). The FMUs are taken from
target/fmu/ or $EHA_FMU_DIR; a missing FMU fails the test with the command that builds it.
"""

from __future__ import annotations

import os

import pytest
from eha_validation import cosim, metrics, runner
from eha_validation.demands import SineCase
from eha_validation.fmu import FmuError, fmu_paths

HORIZON = 3.0
STEP = 1e-4
WINDOW = metrics.Window(1.0, HORIZON)
CDOB, HDOB, FLAT, HINF = "cdob_backstepping", "hdob_backstepping", "flatness_pidob", "robust_hinf"
COUPLED, PAPER = "coupled", "paper"


def _cfg(controller, case, load_model, preset):
    return cosim.RunConfig(
        controller=controller,
        demand=SineCase(case),
        load_model=load_model,
        preset=preset,
        step=STEP,
        stop_time=HORIZON,
    )


#: A rig's sensors (noise, 1 µm quantisation, no velocity sensor), DSC virtual-control derivatives.
NOISY = cosim.RunConfig(
    controller=CDOB,
    demand=SineCase(1),
    load_model=COUPLED,
    preset="coupled_arm",
    step=STEP,
    stop_time=HORIZON,
    derivative_method="dsc",
    sensing=cosim.REALISTIC_SENSING,
)

RUNS = (
    [_cfg(k, c, PAPER, "paper") for c in (1, 2) for k in (CDOB, FLAT, HINF)]
    + [_cfg(CDOB, c, COUPLED, "coupled_arm") for c in (1, 2)]
    + [NOISY]
)


@pytest.fixture(scope="module")
def results():
    try:
        fmu_paths()
    except FmuError as exc:
        pytest.fail(str(exc), pytrace=False)
    out = runner.run_all(RUNS, jobs=min(2, os.cpu_count() or 1), figure_dir=None, window=WINDOW)
    errors = [f"{r.config.describe()}: {r.error}" for r in out if not r.ok]
    assert not errors, "closed-loop runs failed:\n" + "\n".join(errors)
    return {(r.config.controller, r.config.demand.name, r.config.load_model, not r.config.sensing.ideal): r for r in out}


def max_e(r) -> float:
    return r.max_e_mm


def test_every_run_is_finite_and_within_the_voltage_limit(results):
    for r in results.values():
        assert r.finite, f"{r.config.describe()}: non-finite signal"
        for m in r.metrics:
            assert m.max_u_V <= r.u_max * (1 + 1e-12)
            assert m.max_e_mm < 29.0  # never lost the demand


@pytest.mark.parametrize("case", [1, 2])
def test_paper_ranking_on_the_paper_load_model(results, case):
    cd, fl, hi = (max_e(results[(k, f"case{case}", PAPER, False)]) for k in (CDOB, FLAT, HINF))
    assert cd <= fl < hi, f"case {case}: CDOB {cd:.4g} mm, flatness {fl:.4g} mm, H∞ {hi:.4g} mm"


@pytest.mark.parametrize("case,limit_mm", [(1, 0.1), (2, 0.5)])
def test_cdob_paper_targets(results, case, limit_mm):
    r = results[(CDOB, f"case{case}", PAPER, False)]
    assert max_e(r) <= limit_mm, f"CDOB paper model case {case}: max|e| = {max_e(r):.4g} mm > {limit_mm} mm"
    for m in r.metrics:
        assert m.sat_pct < 1.0


@pytest.mark.parametrize("case,limit_mm", [(1, 0.02), (2, 0.05)])
def test_cdob_coupled_arm_targets(results, case, limit_mm):
    r = results[(CDOB, f"case{case}", COUPLED, False)]
    assert r.config.effective_preset == "coupled_arm"
    assert max_e(r) <= limit_mm, f"CDOB coupled arm case {case}: max|e| = {max_e(r):.4g} mm > {limit_mm} mm"
    for m in r.metrics:
        assert m.sat_pct < 1.0


def test_the_observers_estimate_the_load(results):
    # H∞ has no observer: its RMS(d̂ − d) is RMS(d), the size of the load itself.
    load_rms = results[(HINF, "case1", PAPER, False)].metrics
    for k in (CDOB, FLAT):
        for i, m in enumerate(results[(k, "case1", PAPER, False)].metrics):
            assert m.rms_obs < 0.2 * load_rms[i].rms_obs, (k, i + 1, m)


def test_realistic_sensors_without_velocity_stay_stable_and_accurate(results):
    r = results[(CDOB, "case1", COUPLED, True)]
    assert r.config.effective_velocity_source == "estimated"
    for i, m in enumerate(r.metrics, start=1):
        assert m.sat_pct < 1.0, (i, m)
        assert m.max_e_mm < 0.15, (i, m)
