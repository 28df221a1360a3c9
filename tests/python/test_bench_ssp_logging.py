"""The logging benchmark (bench_ssp_logging.py, not collected: it asserts no time) runs in smoke
mode, a few steps per case, and reports a number for every engine case: libcosim on the SSP at its
default log level and at ERROR, libcosim's floor, and the controller's fmpy round trip with
loggingOn false and true. OMSimulator is optional: a number or the reason there is none."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import ssp_engines
from conftest import packaged_fmu_dir

BENCH = Path(__file__).resolve().parent / "bench_ssp_logging.py"
CASES = (
    "libcosim-ssp-default",
    "libcosim-ssp-error",
    "libcosim-floor-default",
    "libcosim-floor-error",
    "fmpy-controller-loggingOn-false",
    "fmpy-controller-loggingOn-true",
)


def test_the_logging_benchmark_runs_and_reports_numbers(tmp_path):
    if not ssp_engines.SSP.is_file():
        pytest.fail(f"{ssp_engines.SSP} not found: run `cargo run --release -p eha-packager`", pytrace=False)
    out = tmp_path / "bench.json"
    p = subprocess.run(
        [sys.executable, str(BENCH), "--smoke", "--ssp", str(ssp_engines.SSP),
         "--fmu-dir", str(packaged_fmu_dir()), "--json", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    report = json.loads(out.read_text())
    assert report["steps"] > 0 and report["floor"]
    for case in CASES:
        r = report["results"][case]
        assert "error" not in r, (case, r)
        assert math.isfinite(r["us_per_step"]) and r["us_per_step"] > 0, (case, r)
        assert case in p.stdout
    assert report["results"]["fmpy-controller-loggingOn-true"]["inputs"] == 14
    oms = report["results"]["omsimulator-ssp"]
    assert "us_per_step" in oms or oms["error"], oms
    for level in ("default", "error"):
        assert report[f"libcosim_ratio_{level}"] > 0
