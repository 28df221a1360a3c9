"""A user demand given as a CSV of positions only (tests/python/data/pick_and_place.csv) drives
the closed loop through the controller's own reference filter (reference_source = filtered)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from eha_validation import cli, cosim, metrics
from eha_validation.cosim import COL
from eha_validation.demands import CsvDemand
from eha_validation.fmu import ExtractedFmu, FmuError, fmu_paths

CSV = Path(__file__).resolve().parent / "data" / "pick_and_place.csv"


@pytest.fixture(scope="module")
def fmus():
    try:
        c, p = fmu_paths()
    except FmuError as exc:
        pytest.fail(str(exc), pytrace=False)
    ec, ep = ExtractedFmu.open(c), ExtractedFmu.open(p)
    yield ec, ep
    ec.close()
    ep.close()


def test_csv_demand_runs_and_tracks(fmus):
    dem = CsvDemand(CSV)
    cfg = cosim.RunConfig(controller="cdob_backstepping", demand=dem, load_model="coupled", step=1e-4, stop_time=dem.end_time)
    assert cfg.effective_reference_source == "filtered"
    res = cosim.run(cfg, *fmus)
    assert np.all(np.isfinite(res.rec[:-1]))
    m = metrics.compute(res.t, res.rec, res.u_max, True, metrics.Window(1.0, dem.end_time))
    # The demand moves 30 mm in 1 s; tracking it within half a millimetre from positions alone
    # shows the filtered-reference path works (a controller without derivatives lags by mm).
    for i, mi in enumerate(m, start=1):
        assert mi.max_e_mm < 0.5, f"actuator {i}: {mi}"
    # The controller's own error output agrees with y − y_ref of the master.
    e1 = res.rec[:-1, COL["y1"]] - res.rec[:-1, COL["y1_ref"]]
    assert np.max(np.abs(res.rec[:-1, COL["e1"]] - e1)) < 1e-12
    # The valve voltage is smooth: the file's 10 ms kinks leave less than 1 V of ripple (u minus its
    # 10 ms moving average) — with the backward-difference α̇ it would be ~6 V at 100 Hz.
    assert cfg.effective_derivative_method == "dsc"
    win = (res.t[:-1] >= 1.0) & (res.t[:-1] <= 5.0)
    for i in (1, 2):
        u = res.rec[:-1, COL[f"u{i}"]]
        ripple = u - np.convolve(u, np.ones(100) / 100, mode="same")
        assert np.ptp(ripple[win]) < 1.0, f"u{i} ripple {np.ptp(ripple[win]):.3g} V peak-to-peak"
    # The final hold: both cylinders settle on the last waypoint.
    assert abs(res.rec[-1, COL["y1"]] - dem.y[-1, 0]) < 2e-4
    assert abs(res.rec[-1, COL["y2"]] - dem.y[-1, 1]) < 2e-4


def test_cli_with_csv_writes_the_table_and_figures(tmp_path, fmus):
    rc = cli.main(
        [
            "--csv",
            str(CSV),
            "--controllers",
            "cdob_backstepping,robust_hinf",
            "--load-models",
            "coupled",
            "--out",
            str(tmp_path),
            "--jobs",
            "2",
            "--native",
            "off",
            "--step",
            "1e-4",
            "--bench",
            "off",
        ]
    )
    assert rc == 0
    md = (tmp_path / "results.md").read_text()
    assert "csv-pick_and_place" in md and "CDOB" in md
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2
    figs = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert any("cdob" in f for f in figs) and any(f.startswith("summary_") for f in figs)
