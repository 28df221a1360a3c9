"""The report of ``eha-robustness`` rendered from its data (``eha_validation.robustness_report``).

The fixture ``data/robustness`` is what ``eha-robustness --duration 2 --samples 30 --rates 10000
--only nominal,rated_flow_low,viscous_damping_high,mc16,mc25,mc27,mc28`` wrote (its study path made
relative): two Monte Carlo plants with a capacity bound > 0, two feasible. No FMUs, no native run;
tests/lab/tests/robustness_data.rs checks that the binary still writes these columns.
"""

import csv
import json
import shutil
from pathlib import Path

from eha_validation import robustness_report as rr

FIXTURE = Path(__file__).parent / "data" / "robustness"

SECTIONS = [
    "# Robustness of the bench preset (`eha-robustness`)",
    "## Targets (issue 8, CDOB)",
    "## Nominal plant, realistic sensing",
    "## Single-group corners of the envelope (realistic sensing)",
    "### Every corner, case 2, 10000 Hz",
    "## Monte Carlo over the whole envelope (realistic sensing)",
    "### Monte Carlo by feasibility (the voltage the true plant needs to follow the demand exactly, "
    "from its inverse dynamics)",
    "## What the valve's limit forces: the capacity bound",
    "### The bound over the Monte Carlo plants",
    "### Each controller's excess over the bound, Monte Carlo",
    "### Every plant with a bound > 0, case 2, 10000 Hz",
    "## The envelope (plant FMU variables; the controller keeps its nominal values)",
]


def test_renders_every_section_and_the_figure_from_the_data(tmp_path):
    for name in ("corners.csv", "montecarlo.csv", "run.json"):
        shutil.copy(FIXTURE / name, tmp_path / name)
    assert rr.main(["--dir", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    headings = [line for line in text.splitlines() if line.startswith("#")]
    assert headings == SECTIONS
    lines = text.splitlines()
    for expected in [
        "* ✓ nominal, CDOB, case2, 10000 Hz: max|e| 0.0187 ≤ 0.05 mm, sat 0.00 < 1 %, max|y| 29.02 ≤ 30 mm",
        "* ✗ corners, CDOB, case2, 10 kHz: 2/2 stable, 0 with end stop, worst sat 3.42 % (rated_flow_low) < 2 %; "
        "0 infeasible (required voltage above 10 V), worst max|e| 0.0506 mm (viscous_damping_high) ≤ 0.3 mm",
        "* ✗ Monte Carlo, CDOB, case2, 10 kHz, 4 plants: 4 stable, 0 with end stop, p95 max|e| 2.0309 ≤ 0.2 mm, "
        "worst 2.0309 ≤ 0.5 mm (mc25)",
        "* ✓ Monte Carlo, CDOB, case2, 10 kHz, the 2 plants feasible with margin (required ≤ 9.5 V): 2 stable, "
        "0 with end stop, p95 max|e| 0.0799 ≤ 0.2 mm, worst 0.0799 ≤ 0.5 mm (mc28)",
        "| cdob_backstepping | case2 | 10000 | 0.0077 / 0.0187 | 9.95 / 7.14 | 7.46 / 6.93 | 0.00 / 0.00 "
        "| 29.00 / 29.02 | 0.740 / 1.609 | ≤ 0.05 mm ✓ | 0.703 / 0.069 | 5.88 / 0.61 | 0.000 / 0.000 |",
        "| flatness_pidob | case2 | 10000 | infeasible (required > 10 V) | 2 | 100.0 | 0 | 0.0735 | 2.0344 "
        "| 2.0344 (mc25) | 0.1420 | 0 | 41.57 | 0.396 / 0.039 | 0.396 / 0.039 | 0.000 |",
        "| case2 | 4 | 2 | 0.0000 | 1.9884 | 1.9884 (mc25) |",
        "| `rod_pin_radius1` | -5 … +5 mm |",
        "| `payload` | × 0 … 2 on `disc_mass` and on `forearm_with_load_inertia − forearm_inertia` |",
        "From the study file `tests/python/studies/default.toml`.",
        "30 runs in 1.1 s wall (2.1 s summed over runs, 2 threads).",
    ]:
        assert expected in lines, expected
    # Every corner is listed, those not run (--only) without values.
    assert "| bulk_modulus_low | — |  |  |  |" in lines
    # The bound's plants, largest bound first.
    plants = [line.split(" | ")[0] for line in lines if line.startswith("| mc")]
    assert plants[-2:] == ["| mc25", "| mc16"]
    assert "max\\|e\\| 1 / 2 (mm)" in text  # a literal | is escaped in the headers
    # The valve activity (issue 19) after the existing columns, with its definition.
    assert "| target (CDOB) | u >50 Hz RMS 1 / 2 (V) | u >50 Hz p-p 1 / 2 (V) | noise rail 1 / 2 (%) |" in text
    assert "| worst sat (%) | p95 u >50 Hz RMS 1 / 2 (V) | worst u >50 Hz RMS 1 / 2 (V) | worst noise rail (%) |" in text
    assert rr.VALVE_NOTE.strip() in lines
    assert (tmp_path / rr.FIGURE).stat().st_size > 10_000


def test_a_failed_run_the_settings_and_exact_sensing():
    meta = json.loads((FIXTURE / "run.json").read_text())
    meta["settings"] = [["saturation_recovery_max_period", 0.001]]
    meta["sensing"] = "exact"
    with (FIXTURE / "corners.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    failed = next(r for r in rows if r["label"] == "nominal" and r["controller"] == "cdob_backstepping" and r["case"] == "case2")
    metrics = "max_e1_mm,max_e2_mm,rms_e1_mm,rms_e2_mm,max_u1_V,max_u2_V,sat1_pct,sat2_pct,max_abs_y1_mm,max_abs_y2_mm"
    for k in metrics.split(",") + ["settled_pct", "settled_max_e_mm", "settled_sat_pct"]:
        failed[k] = ""
    failed.update(status="failed: plant; at t = 1 s", stable="false", end_stop="true", chatters="true")
    fixed = [rr.Run.from_row(r) for r in rows]
    text = rr.render(meta, fixed, rr.load_runs(FIXTURE / "montecarlo.csv"))
    lines = text.splitlines()
    assert "**Not the bench preset**: set over it (`--set`): `saturation_recovery_max_period` = 0.001." in lines
    assert "parameters; **exact sensing** (`--sensing exact`" in text
    assert "* ✗ nominal, CDOB, case2, 10000 Hz: max|e| — ≤ 0.05 mm, sat 100.00 < 1 %, max|y| — ≤ 30 mm" in lines
    assert any(line.startswith("| cdob_backstepping | case2 | 10000 | failed: plant; at t = 1 s |  |") for line in lines)


def test_numbers_as_the_native_lab_printed_them():
    assert [rr.num(x) for x in (10000.0, 0.001, 1e-7, 2.0, 0.25)] == ["10000", "0.001", "0.0000001", "2", "0.25"]
    assert (rr.signed(5.0), rr.signed(-5.0)) == ("+5", "-5")
    assert rr.f(float("inf"), 4) == "—"
    assert rr.quantile([3.0, 1.0, 2.0, float("nan")], 0.5) == 2.0  # nearest rank, NaN last
    assert rr.quantile([], 0.5) != rr.quantile([], 0.5)
    # Ties go to the last run, as Rust's max_by.
    assert rr.last_max([("a", 1.0), ("b", 1.0)], lambda t: t[1])[0] == "b"


def test_a_missing_directory_is_exit_code_2(tmp_path):
    assert rr.main(["--dir", str(tmp_path / "none")]) == 2
