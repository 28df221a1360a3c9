"""Robustness studies: Monte Carlo over plant, controller, sensor and demand uncertainty, on Dask.

Python API::

    from eha_validation import study
    spec = study.load("my_study.toml")              # checked against the FMUs' modelDescriptions
    result = study.run_study(spec, "target/study")  # LocalCluster, one worker per core
    result.rows                                     # one dict per run, as in results.csv

Command line: ``eha-validation study STUDY.toml`` (``--help``). Modules: :mod:`.spec` (the study
file), :mod:`.sampling` (draws and the table's columns), :mod:`.worker` (one run on a Dask
worker), :mod:`.run` (scheduling, journal, resume), :mod:`.report` (report.md and figures).
"""

from __future__ import annotations

from pathlib import Path

import fmpy

from ..fmu import fmu_paths
from .run import StudyResult, run_study
from .spec import StudyError, StudySpec, parse


def load(path: str | Path, fmu_dir: str | Path | None = None) -> StudySpec:
    """Read a study file and check it against the modelDescriptions of the FMUs in `fmu_dir`."""
    from . import spec as _spec

    c, p = fmu_paths(fmu_dir)
    return _spec.load(path, fmpy.read_model_description(str(c)), fmpy.read_model_description(str(p)))


__all__ = ["StudyError", "StudyResult", "StudySpec", "load", "parse", "run_study"]
