"""The SSP of the closed loop runs in a second engine, libcosim, and agrees with fmpy to within
what libcosim's fixed-step (Jacobi) algorithm explains: libcosim equals fmpy driving the same three
FMUs with a Jacobi master to rounding, and differs from the project's Gauss-Seidel convention by
the effect of one communication step of delay on the voltage (see ssp_engines.py). 1.5 s of
demand case 1 at 10 kHz: the default preset (bench) ramps the demand in over the first second, so
tracking is checked after it."""

from __future__ import annotations

import numpy as np
import pytest

import ssp_engines
from conftest import packaged_fmu_dir

STOP, STEP = 1.5, 1e-4
#: libcosim against fmpy's Jacobi loop, relative to each signal's range (see the test).
RELATIVE_TOLERANCE = 1e-8
#: After the start-up ramp-in (the bench preset's `startup_ramp_time`, 1 s), e = y - y_ref is tracking.
TRACKING_FROM = 1.1


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not ssp_engines.SSP.is_file():
        pytest.fail(f"{ssp_engines.SSP} not found: run `cargo run --release -p eha-packager`", pytrace=False)
    ssp_dir = ssp_engines.unpack(ssp_engines.SSP, tmp_path_factory.mktemp("ssp"))
    fmus = packaged_fmu_dir()
    return (
        ssp_engines.libcosim_loop(ssp_dir, STOP, STEP),
        ssp_engines.fmpy_loop(fmus, STOP, STEP, jacobi=True),
        ssp_engines.fmpy_loop(fmus, STOP, STEP, jacobi=False),
    )


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    ok = ~np.isnan(a) & ~np.isnan(b)
    return float(np.max(np.abs(a[ok] - b[ok])) / np.ptp(b[ok]))


def test_libcosim_is_the_jacobi_loop_to_rounding(runs):
    cosim, jacobi, _ = runs
    assert cosim.shape == jacobi.shape
    assert np.count_nonzero(np.isfinite(cosim[:, 1])) == len(cosim) - 1  # all but t = 0
    worst = {name: _rel(cosim[:, j], jacobi[:, j]) for j, name in enumerate(ssp_engines.COLUMNS) if j}
    print("libcosim vs fmpy Jacobi, max |difference| / range:", {k: f"{v:.1e}" for k, v in worst.items()})
    # Not bit for bit: the same binaries, but the masters' time arithmetic differs (libcosim counts
    # integer nanoseconds, fmpy k·h), so the FMUs see times a last bit apart and the loop carries
    # that on, most into the high-gain voltage (measured: u1 1e-11, y 7e-14 of range). 1e-8 keeps
    # 10³ above that and 10² below one step of delay (a few 1e-6 of y's range, the next test).
    assert all(v <= RELATIVE_TOLERANCE for v in worst.values()), worst


def test_libcosim_differs_from_the_convention_by_one_step_of_delay(runs):
    cosim, jacobi, gauss_seidel = runs
    # The convention applies u(t) over [t, t + h]; libcosim u(t - h): both track, not identically.
    late = slice(round(TRACKING_FROM / STEP), None)
    for r in (cosim, gauss_seidel):
        assert np.nanmax(np.abs(r[late, 5:7])) < 5e-5, "the loop does not track"
    dy = np.nanmax(np.abs(cosim[1:, 1:3] - gauss_seidel[1:, 1:3]))
    e_gap = np.nanmax(np.abs(cosim[late, 5:7] - gauss_seidel[late, 5:7]))
    print(f"libcosim vs fmpy Gauss-Seidel: max|Δy| {dy:.2e} m, max|Δe| after {TRACKING_FROM} s {e_gap:.2e} m")
    assert dy > 1e-12, "a one-step delay must show"
    # One step of delay at 10 kHz moves the demand (max 0.091 m/s) by at most ~9.1 µm per step
    # of lag; the closed loop keeps the difference within that order.
    assert dy < 2e-5 and e_gap < 2e-5
