"""The synthesised H-infinity coefficients in the Rust code are the synthesis script's output.

`HinfGains::synthesised()` (src/control/hinf.rs) holds the fourth-order controller that
build/hinf/synthesise.py computes (python-control + slycot, mixed sensitivity; the weights are in
its rustdoc). This runs the script in its pinned environment (target/hinf-venv from
build/hinf/requirements.txt, created the way `bash build/main.sh hinf` creates it) and compares its
printed coefficients with the ones committed in the Rust source, so neither can change alone.
"""
from __future__ import annotations

import re
import subprocess

from conftest import REPO_ROOT

COEFFICIENTS = [f"{p}{k}" for p in "nd" for k in range(5)]
#: The script prints 11 significant digits; the Rust literals are the same digits.
RELATIVE_TOLERANCE = 1e-10


def _script_coefficients() -> dict[str, float]:
    cmd = (
        "source build/env.sh && "
        "ensure_pinned_venv target/hinf-venv build/hinf/requirements.txt >&2 && "
        "target/hinf-venv/bin/python build/hinf/synthesise.py"
    )
    r = subprocess.run(["bash", "-c", cmd], cwd=REPO_ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, f"synthesis failed ({r.returncode}): {r.stderr[-2000:]}"
    found = dict(re.findall(r"^(n[0-4]|d[0-4]): ([-+0-9.eE]+),$", r.stdout, flags=re.M))
    assert sorted(found) == sorted(COEFFICIENTS), r.stdout
    assert "stable True" in r.stdout and "stable False" not in r.stdout, r.stdout
    return {k: float(v) for k, v in found.items()}


def _committed_coefficients() -> dict[str, float]:
    src = (REPO_ROOT / "src" / "control" / "hinf.rs").read_text()
    body = src[src.index("pub fn synthesised() -> Self {") :]
    body = body[: body.index("}")]
    found = dict(re.findall(r"\b(n[0-4]|d[0-4]): ([-+0-9.eE]+),", body))
    assert sorted(found) == sorted(COEFFICIENTS), body
    return {k: float(v) for k, v in found.items()}


def test_committed_hinf_coefficients_are_the_synthesis_scripts():
    script, committed = _script_coefficients(), _committed_coefficients()
    for k in COEFFICIENTS:
        assert abs(script[k] - committed[k]) <= RELATIVE_TOLERANCE * abs(committed[k]), (k, script[k], committed[k])
