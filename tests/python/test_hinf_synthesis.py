"""The committed H-infinity controller is the synthesis script's, to what the synthesis determines.

`HinfGains::synthesised()` (src/control/hinf.rs) holds the fourth-order controller that
build/hinf/synthesise.py computes (python-control + slycot, mixed sensitivity). The synthesis is an
iterative computation through LAPACK/BLAS, whose kernels are chosen by CPU at run time, so its digits
are not a property of the script (its docstring lists what is and is not well determined). This runs
the script in its pinned environment (target/hinf-venv from build/hinf/requirements.txt, as
`bash build/main.sh hinf` creates it) and checks what the design guarantees:

* the script's controller and the committed one stabilise the plant over the checked mass range;
* the committed controller's weighted H-infinity cost on the design problem is within
  COST_MARGIN of the optimal gamma;
* their frequency responses agree within RESPONSE_TOLERANCE over the script's band.

Two more tests show that the check fails for a real change: a wrong coefficient, a changed weight.
"""
from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from conftest import REPO_ROOT

COEFFICIENTS = [f"{p}{k}" for p in "nd" for k in range(5)]
#: Relative difference allowed between two frequency responses over the band. The script's
#: controller moves by at most 6e-5 across OpenBLAS kernels (default, Haswell, Sandybridge, Prescott,
#: measured on one CPU); a 1 % change of one coefficient moves it by ~1e-2.
RESPONSE_TOLERANCE = 1e-3
#: The reduced controller's weighted cost above the optimal gamma: the fourth-order reduction costs
#: 0.003 % to 0.22 % depending on the BLAS kernel (the slow zero's rounding, see the script).
COST_MARGIN = 0.01


def _committed_coefficients() -> dict[str, float]:
    src = (REPO_ROOT / "src" / "control" / "hinf.rs").read_text()
    body = src[src.index("pub fn synthesised() -> Self {") :]
    body = body[: body.index("}")]
    found = dict(re.findall(r"\b(n[0-4]|d[0-4]): ([-+0-9.eE]+),", body))
    assert sorted(found) == sorted(COEFFICIENTS), body
    return {k: float(v) for k, v in found.items()}


def _synthesis(*options: str) -> dict:
    committed = ",".join(repr(_committed_coefficients()[k]) for k in COEFFICIENTS)
    cmd = (
        "source build/env.sh && "
        "ensure_pinned_venv target/hinf-venv build/hinf/requirements.txt >&2 && "
        f"target/hinf-venv/bin/python -W ignore build/hinf/synthesise.py --json --evaluate {committed} "
        + " ".join(options)
    )
    r = subprocess.run(["bash", "-c", cmd], cwd=REPO_ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, f"synthesis failed ({r.returncode}): {r.stderr[-2000:]}"
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def design() -> dict:
    return _synthesis()


def _response(c: dict[str, float], w: np.ndarray) -> np.ndarray:
    """K(jw) in the adopted ascending reading (n0, d0 multiply s^4)."""
    s = 1j * w
    return np.polyval([c[f"n{k}"] for k in range(5)], s) / np.polyval([c[f"d{k}"] for k in range(5)], s)


def _problems(report: dict, committed: dict[str, float]) -> list[str]:
    """What is wrong with `committed` as the controller of the synthesis `report` (empty: nothing)."""
    problems = []
    for who in ("synthesised", "evaluated"):
        for m in report[who]["masses"]:
            if not m["stable"]:
                problems.append(f"{who} controller unstable at m = {m['mass']} kg")
    cost, gamma = report["evaluated"]["weighted_norm"], report["gamma_optimal"]
    if not cost <= (1 + COST_MARGIN) * gamma:
        problems.append(f"committed controller's weighted cost {cost:.6f} above (1 + {COST_MARGIN}) x gamma {gamma:.6f}")
    w = np.logspace(np.log10(report["band"][0]), np.log10(report["band"][1]), 400)
    ks, kc = _response(report["coefficients"], w), _response(committed, w)
    worst = float(np.max(np.abs(kc / ks - 1)))
    if not worst <= RESPONSE_TOLERANCE:
        at = float(w[np.argmax(np.abs(kc / ks - 1))])
        problems.append(f"frequency responses differ by {worst:.2e} (at {at:.3g} rad/s) > {RESPONSE_TOLERANCE}")
    return problems


def test_committed_hinf_controller_is_the_synthesis_scripts(design):
    assert _problems(design, _committed_coefficients()) == []


def test_the_check_fails_for_a_wrong_coefficient(design):
    wrong = dict(_committed_coefficients())
    wrong["n1"] *= 1.01
    problems = _problems(design, wrong)
    assert any("frequency responses differ" in p for p in problems), problems


def test_the_check_fails_for_a_changed_weight():
    changed = _synthesis("--bandwidth", "44")
    problems = _problems(changed, _committed_coefficients())
    assert any("frequency responses differ" in p for p in problems), problems
