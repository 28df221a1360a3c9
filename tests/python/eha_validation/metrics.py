"""Run metrics, per actuator, over the window t ∈ [t_from, t_to] (default [1, 10] s).

The samples are the communication points t_k at which the controller ran (the last record row,
t_n, has no control output and is excluded). Definitions (:class:`ActuatorMetrics`):

* ``max_e_mm``, ``rms_e_mm`` — tracking error e = y − y_ref of the plant's output against the demand
  at the same instant (mm);
* ``max_u_V`` — max |u| (V); ``sat_pct`` — % of samples with |u| ≥ u_max·(1 − 1e-9) (clipped);
* ``max_d`` — max |d| of the plant's true load d_i = FL_i/m_i (m/s²);
* ``rms_obs`` — RMS(d̂ − d) (m/s²); the H∞ controller has no observer (d̂ ≡ 0), so for it this is
  RMS(d), as in the native table;
* ``max_pL_bar`` — max |pL| (bar).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from .cosim import COL


@dataclass(frozen=True)
class ActuatorMetrics:
    """The metrics of one actuator over the metric window (units in the field names)."""

    max_e_mm: float
    rms_e_mm: float
    max_u_V: float
    sat_pct: float
    max_d: float
    rms_obs: float
    max_pL_bar: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


METRICS = [f.name for f in fields(ActuatorMetrics)]
METRIC_HEADERS = {
    "max_e_mm": "max|e| (mm)",
    "rms_e_mm": "RMS e (mm)",
    "max_u_V": "max|u| (V)",
    "sat_pct": "sat (%)",
    "max_d": "max|d| (m/s²)",
    "rms_obs": "RMS(d̂−d) (m/s²)",
    "max_pL_bar": "max|pL| (bar)",
}


@dataclass(frozen=True)
class Window:
    t_from: float = 1.0
    t_to: float = 10.0


#: The validation's window, t ∈ [1, 10] s.
DEFAULT_WINDOW = Window()


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else math.nan


def compute(
    t: np.ndarray,
    rec: np.ndarray,
    u_max: float,
    has_observer: bool = True,
    window: Window | None = None,
) -> tuple[ActuatorMetrics, ActuatorMetrics]:
    """Metrics for actuators 1 and 2."""
    window = window or DEFAULT_WINDOW
    rows = np.arange(len(t) - 1)  # rows with a control output
    tt = t[rows]
    sel = rows[(tt >= window.t_from - 1e-12) & (tt <= window.t_to + 1e-12)]
    if sel.size == 0:
        raise ValueError(f"no samples in the metric window [{window.t_from}, {window.t_to}] s")
    out = []
    for i in (1, 2):
        e = rec[sel, COL[f"y{i}"]] - rec[sel, COL[f"y{i}_ref"]]
        u = rec[sel, COL[f"u{i}"]]
        d = rec[sel, COL[f"d{i}"]]
        dh = rec[sel, COL[f"d{i}_hat"]]
        pl = rec[sel, COL[f"pL{i}"]]
        out.append(
            ActuatorMetrics(
                max_e_mm=1e3 * _max_abs(e),
                rms_e_mm=1e3 * _rms(e),
                max_u_V=_max_abs(u),
                sat_pct=100.0 * float(np.mean(np.abs(u) >= u_max * (1.0 - 1e-9))),
                max_d=_max_abs(d),
                rms_obs=_rms(dh - d) if has_observer else _rms(d),
                max_pL_bar=1e-5 * _max_abs(pl),
            )
        )
    return out[0], out[1]
