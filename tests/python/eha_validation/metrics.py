"""Run metrics, per actuator, over the window t ∈ [t_from, t_to] (default [1, 10] s).

The samples are the communication points t_k at which the controller ran (the last record row,
t_n, has no control output and is excluded). Definitions (:class:`ActuatorMetrics`):

* ``max_e_mm``, ``rms_e_mm`` — tracking error e = y − y_ref of the plant's output against the demand
  at the same instant (mm);
* ``max_u_V`` — max |u| (V); ``sat_pct`` — % of samples with |u| ≥ u_max·(1 − 1e-9) (clipped);
* ``max_d`` — max |d| of the plant's true load d_i = FL_i/m_i (m/s²);
* ``rms_obs`` — RMS(d̂ − d) (m/s²); the H∞ controller has no observer (d̂ ≡ 0), so for it this is
  RMS(d), as in the native table;
* ``max_pL_bar`` — max |pL| (bar);
* valve activity (issue 19), the one definition of the native lab's ``eha_lab::valve`` (Rust
  rustdoc, ``tests/lab/src/valve.rs``), computed here the same way to rounding (checked against the
  shared golden values ``tests/python/data/valve_activity_golden.json``): u is high-passed by a
  2nd-order Butterworth at f_c = 50 Hz, bilinear with the corner prewarped at the control rate
  f_s = 1/h, run over every control sample from t = 0 with zero state::

      K = tan(π f_c/f_s),  n = 1/(1 + √2 K + K²)
      b0 = n, b1 = −2n, b2 = n,  a1 = 2(K² − 1)n,  a2 = (1 − √2 K + K²)n
      h_k = b0 u_k + b1 u_{k−1} + b2 u_{k−2} − a1 h_{k−1} − a2 h_{k−2}

  ``u_hf_rms_V`` = RMS of h over the window, ``u_hf_pp_V`` = max h − min h over the window (V);
  ``u_req_V`` — max |u_req| the true plant needs to follow the demand over the window (V, from the
  native lab's inverse plant, :func:`with_required`; NaN where not known); ``noise_rail_pct`` —
  the rail time caused by noise: ``sat_pct`` if ``u_req_V`` < u_max, else NaN (the rail time is
  then not attributable to noise). Strictly the rail time the plant does not force: on a loop that
  is off the rail with exact sensing it is the noise's; a loop unstable on its own shows up in it too.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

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
    u_hf_rms_V: float = math.nan
    u_hf_pp_V: float = math.nan
    u_req_V: float = math.nan
    noise_rail_pct: float = math.nan

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


#: The accuracy metrics (the tables' first metric columns, in this order).
METRICS = [f.name for f in fields(ActuatorMetrics)][:7]
#: The valve-activity metrics (issue 19), appended after every existing column of a table.
VALVE_METRICS = [f.name for f in fields(ActuatorMetrics)][7:]
METRIC_HEADERS = {
    "max_e_mm": "max|e| (mm)",
    "rms_e_mm": "RMS e (mm)",
    "max_u_V": "max|u| (V)",
    "sat_pct": "sat (%)",
    "max_d": "max|d| (m/s²)",
    "rms_obs": "RMS(d̂−d) (m/s²)",
    "max_pL_bar": "max|pL| (bar)",
    "u_hf_rms_V": "u >50 Hz RMS (V)",
    "u_hf_pp_V": "u >50 Hz p-p (V)",
    "u_req_V": "required max|u| (V)",
    "noise_rail_pct": "noise rail (%)",
}

#: Corner of the valve-activity high-pass (Hz), as ``eha_lab::valve::HIGH_PASS_HZ``.
HIGH_PASS_HZ = 50.0


def high_pass_coefficients(fc: float, fs: float) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """((b0, b1, b2), (a1, a2)) of the module docstring for corner `fc` and sample rate `fs` (Hz)."""
    k = math.tan(math.pi * fc / fs)
    r2 = math.sqrt(2.0)
    n = 1.0 / (1.0 + r2 * k + k * k)
    return (n, -2.0 * n, n), (2.0 * (k * k - 1.0) * n, (1.0 - r2 * k + k * k) * n)


def high_pass(u, fs: float) -> list[float]:
    """The valve-activity high-pass of `u` (every control sample from t = 0) at sample rate `fs`.

    A plain loop in the order of the module docstring, so that it rounds as the Rust lab does.
    """
    (b0, b1, b2), (a1, a2) = high_pass_coefficients(HIGH_PASS_HZ, fs)
    x1 = x2 = y1 = y2 = 0.0
    out = []
    for x in u.tolist() if isinstance(u, np.ndarray) else u:
        y = b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
        x2, x1 = x1, x
        y2, y1 = y1, y
        out.append(y)
    return out


def activity(h: list[float]) -> tuple[float, float]:
    """(RMS, peak-to-peak) of the high-passed samples `h` of the window (sequential sums)."""
    if not h:
        return math.nan, math.nan
    s = 0.0
    for x in h:
        s += x * x
    return math.sqrt(s / len(h)), max(h) - min(h)


def noise_rail(sat_pct: float, u_req: float, u_max: float) -> float:
    """The rule of the module docstring: `sat_pct` if `u_req` < `u_max`, else NaN."""
    return sat_pct if u_req < u_max else math.nan


def with_required(m: ActuatorMetrics, u_req: float, u_max: float) -> ActuatorMetrics:
    """`m` with the required voltage `u_req` (V) and the noise rail time it decides."""
    return replace(m, u_req_V=u_req, noise_rail_pct=noise_rail(m.sat_pct, u_req, u_max))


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
    required: tuple[float, float] | None = None,
) -> tuple[ActuatorMetrics, ActuatorMetrics]:
    """Metrics for actuators 1 and 2; `required`: the required max|u| per actuator (V), if known."""
    window = window or DEFAULT_WINDOW
    rows = np.arange(len(t) - 1)  # rows with a control output
    tt = t[rows]
    sel = rows[(tt >= window.t_from - 1e-12) & (tt <= window.t_to + 1e-12)]
    if sel.size == 0:
        raise ValueError(f"no samples in the metric window [{window.t_from}, {window.t_to}] s")
    fs = 1.0 / float(t[1] - t[0])
    # The window is a contiguous stretch of the control rows; the filter runs from row 0.
    first, last = int(sel[0]), int(sel[-1])
    out = []
    for i in (1, 2):
        hf = high_pass(rec[rows, COL[f"u{i}"]], fs)[first : last + 1]
        hf_rms, hf_pp = activity(hf)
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
                u_hf_rms_V=hf_rms,
                u_hf_pp_V=hf_pp,
            )
        )
        if required is not None:
            out[-1] = with_required(out[-1], required[i - 1], u_max)
    return out[0], out[1]
