"""Drawing a study's samples and laying out its results table.

Sample i's parameter values depend only on (seed, i): ``numpy.random.default_rng([seed, i])``
draws them in the order of the study file (a parameter with ``draw_with`` takes the uniform number of
the one it names and draws nothing itself; with ``redraw_unbuildable``, a redraw after a refused
plant comes from ``default_rng([seed, i, attempt])``, attempt 1, 2, …, and which attempt a sample
ends on is decided by the plant FMU alone, see :func:`.worker.buildable_draw`). A run can therefore be repeated alone from its seed and
index, a resumed study draws exactly what the uninterrupted one would, and every combination of
controller × preset × demand × sensing × rate meets the same plants (and the same sensor noise).
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import METRICS
from .spec import StudySpec

#: Columns before the parameters, with their types.
KEY_COLUMNS = {
    "row_id": str,
    "index": int,
    "controller": str,
    "preset": str,
    "demand": str,
    "sensing": str,
    "control_rate_hz": float,
}
#: Per-actuator metric columns (metric name, actuator): e.g. max_e_mm_1.
#: The study's metrics: the accuracy metrics, then (appended, issue 19) the valve activity above
#: 50 Hz. Not the required voltage nor the noise rail time: the study's plants are drawn through
#: the plant FMU's parameters and their inverse is the native lab's (``eha-robustness``).
STUDY_METRICS = METRICS + ["u_hf_rms_V", "u_hf_pp_V"]
METRIC_COLUMNS = [f"{m}_{i}" for m in STUDY_METRICS for i in (1, 2)]


def draw(spec: StudySpec, index: int, attempt: int = 0) -> dict[str, float | str | bool]:
    """The varied parameters of sample `index`, by column name ("plant.bulk_modulus1", ...);
    `attempt` > 0: the attempt-th redraw of that sample."""
    rng = np.random.default_rng([spec.seed, index] if attempt == 0 else [spec.seed, index, attempt])
    out: dict[str, float | str | bool] = {}
    u: dict[str, float] = {}  #: the uniform number each (log-)uniform parameter was drawn from
    for p in spec.parameters:
        if p.distribution in ("uniform", "log-uniform"):
            # lo + (hi − lo)·u: what rng.uniform(lo, hi) computes from rng.random(), bit for bit.
            x = u[p.column] = u[f"{p.fmu}.{p.draw_with}"] if p.draw_with else float(rng.random())
            lo, hi = p.args
            if p.distribution == "uniform":
                out[p.column] = float(lo + (hi - lo) * x)
            else:
                a, b = math.log(lo), math.log(hi)
                out[p.column] = float(math.exp(a + (b - a) * x))
        elif p.distribution == "normal":
            out[p.column] = float(rng.normal(*p.args))
        else:
            v = p.values[int(rng.integers(len(p.values)))]
            out[p.column] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    return out


def sensing_seed(spec: StudySpec, index: int) -> int:
    """The sensor-noise seed of sample `index` (the same under every combination)."""
    return int(np.random.SeedSequence([spec.seed, index, 0x5E45]).generate_state(1)[0])


def row_id(spec: StudySpec, combo_index: int, index: int) -> str:
    return f"{spec.combos[combo_index].key}#{index}"


def columns(spec: StudySpec) -> dict[str, type]:
    """The results table's columns and their Python types, in order."""
    cols: dict[str, type] = dict(KEY_COLUMNS)
    for p in spec.parameters:
        if p.distribution == "choice" and not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p.values):
            cols[p.column] = bool if all(isinstance(v, bool) for v in p.values) else str
        else:
            cols[p.column] = float
    if spec.redraw_unbuildable:
        cols["redraws"] = int
    cols["status"] = str
    cols["message"] = str
    for c in METRIC_COLUMNS:
        cols[c] = float
    return cols


def row(
    spec: StudySpec, combo_index: int, index: int, values: dict, status: str, message: str, m, redraws: int = 0
) -> dict:
    """One results row; `m` the two actuators' metrics or None (all NaN); `redraws` the draws of
    the sample refused before `values` (a column only with ``redraw_unbuildable``)."""
    c = spec.combos[combo_index]
    r: dict = {
        "row_id": row_id(spec, combo_index, index),
        "index": index,
        "controller": c.controller,
        "preset": c.preset,
        "demand": c.demand_name,
        "sensing": c.sensing.name,
        "control_rate_hz": c.control_rate,
    }
    r.update(values)
    if spec.redraw_unbuildable:
        r["redraws"] = redraws
    r["status"] = status
    r["message"] = message
    for name in STUDY_METRICS:
        for i in (1, 2):
            r[f"{name}_{i}"] = math.nan if m is None else float(getattr(m[i - 1], name))
    return r
