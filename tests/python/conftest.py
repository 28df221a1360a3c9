"""Shared fixtures of the fmpy tests: where the packaged FMUs are.

The FMUs are built by ``cargo run --release -p eha-packager`` (build/test.sh does it first);
``$EHA_FMU_DIR`` points the tests at another folder. A missing FMU fails the test that needs it
with the command that builds it, it is never skipped.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
MODEL_IDENTIFIERS = ("EhaController", "EhaArmPlant", "EhaDemand")


def packaged_fmu_dir() -> Path:
    env = os.environ.get("EHA_FMU_DIR")
    return Path(env).resolve() if env else REPO_ROOT / "target" / "fmu"


def packaged_fmu(model_identifier: str) -> Path:
    path = packaged_fmu_dir() / f"{model_identifier}.fmu"
    if not path.is_file():
        pytest.fail(
            f"{path} not found: build it with `cargo run --release -p eha-packager` "
            "(or set EHA_FMU_DIR to the folder holding the FMUs)",
            pytrace=False,
        )
    return path


@pytest.fixture(params=MODEL_IDENTIFIERS)
def fmu_path(request) -> Path:
    """Each packaged FMU in turn."""
    return packaged_fmu(request.param)


@pytest.fixture
def controller_fmu() -> Path:
    return packaged_fmu("EhaController")


@pytest.fixture
def plant_fmu() -> Path:
    return packaged_fmu("EhaArmPlant")
