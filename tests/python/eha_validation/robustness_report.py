"""The report of ``eha-robustness``: report.md and the Monte Carlo figure, from its data.

The native binary ``eha-robustness`` (tests/lab) writes the data only: ``corners.csv`` (nominal and
single-group corner runs), ``montecarlo.csv`` (one row per controller, case, rate and Monte Carlo
plant, every number at full precision) and ``run.json`` (its arguments, the rejected draws, the
timing, the envelope, the corner names and the targets and limits the verdicts use). This module
is the one renderer: the targets checklist (issue 8, CDOB), the nominal plant, the corners (per
group, and every corner at case 2), the Monte Carlo and its split by feasibility, the capacity
bound (over the Monte Carlo plants, each controller's excess over it, every plant with a bound
> 0), the envelope, and the figure of ``eha_validation.robustness_plot``.

Usage: ``python -m eha_validation.robustness_report [--dir target/robustness]``: writes
``DIR/report.md`` and ``DIR/montecarlo_max_error.png`` (if there are Monte Carlo runs) and prints
the report.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import markdown

#: The studied controllers, in the report's order (``eha-robustness``'s ``KINDS``).
KINDS = ("cdob_backstepping", "hdob_backstepping", "flatness_pidob")
CDOB = "cdob_backstepping"
REQUIRED_COLUMN = "required max|u| 1 / 2 (V) (time above 10 V)"
FIGURE = "montecarlo_max_error.png"
VALVE_NOTE = (
    "Valve activity (`eha_lab::valve`): `u >50 Hz` is each valve command through a 2nd-order Butterworth "
    "high-pass at 50 Hz (bilinear, corner prewarped, at the control rate, from t = 0), RMS and peak-to-peak "
    "over the metrics window; `noise rail` is the time on the rail (`sat`) on an actuator whose required "
    "voltage stays below u_max over the window, counted as caused by noise (— where the plant needs ≥ u_max).\n"
)


def num(x: float) -> str:
    """A number as Rust's ``{}`` prints it: shortest round trip, never an exponent."""
    return np.format_float_positional(float(x), trim="-")


def signed(x: float) -> str:
    """Rust's ``{:+}``."""
    s = num(x)
    return s if s.startswith("-") else "+" + s


def f(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, "—" if not finite."""
    return f"{x:.{digits}f}" if math.isfinite(x) else "—"


def mark(ok: bool) -> str:
    return "✓" if ok else "✗"


def table(head: list[str], rows: list[list[str]]) -> str:
    return markdown.table(head, rows, escape_head=True) + "\n"


def _total(x: float) -> tuple[bool, float]:
    """Sort key of Rust's ``f64::total_cmp`` for the values here (NaN last)."""
    return (math.isnan(x), 0.0 if math.isnan(x) else x)


def quantile(xs: list[float], q: float) -> float:
    """The ``q``-quantile (0…1, nearest rank), as ``eha_lab::robustness::quantile``."""
    if not xs:
        return math.nan
    v = sorted(xs, key=_total)
    rank = min(max(math.ceil(q * len(v)), 1), len(v))
    return v[rank - 1]


def last_max(items, key):
    """The last of the largest ``items`` by ``key`` (Rust's ``Iterator::max_by`` with
    ``total_cmp``), None if empty."""
    best = None
    for it in items:
        if best is None or _total(key(it)) >= _total(key(best)):
            best = it
    return best


def worst_by(runs, key):
    """The largest of ``runs`` by ``key``, NaN left out."""
    return last_max([r for r in runs if not math.isnan(key(r))], key)


def nan_max(*xs: float) -> float:
    """Rust's ``f64::max``: NaN only if both are."""
    vals = [x for x in xs if not math.isnan(x)]
    return max(vals) if vals else math.nan


def nan_min(*xs: float) -> float:
    vals = [x for x in xs if not math.isnan(x)]
    return min(vals) if vals else math.nan


def _float(row: dict, key: str) -> float:
    """A CSV cell as a number, NaN if empty or missing."""
    try:
        return float(row.get(key) or "nan")
    except ValueError:
        return math.nan


@dataclass
class Run:
    """One row of ``corners.csv``/``montecarlo.csv``: what ``eha_lab::robustness::Run`` says."""

    kind: str
    case: str
    rate_hz: float
    label: str
    status: str
    max_e: tuple[float, float]
    max_u: tuple[float, float]
    sat: tuple[float, float]
    max_y: tuple[float, float]
    rms_obs: tuple[float, float]
    stable_: bool
    end_stop_: bool
    chatters_: bool
    #: Required peak voltage per actuator and the share above the limit, None if unknown.
    required: tuple[float, float] | None
    over_limit_pct: tuple[float, float]
    settled_max_e: float
    bound: tuple[float, float] | None
    excess: tuple[float, float]
    #: Valve activity (``eha_lab::valve``): u above 50 Hz, RMS and peak-to-peak (V), and the rail
    #: time caused by noise (%, NaN where the plant needs ≥ u_max); NaN if not in the data.
    hf_rms: tuple[float, float] = (math.nan, math.nan)
    hf_pp: tuple[float, float] = (math.nan, math.nan)
    noise_rail: tuple[float, float] = (math.nan, math.nan)

    @classmethod
    def from_row(cls, row: dict) -> "Run":
        pair = lambda a, b: (_float(row, a), _float(row, b))  # noqa: E731
        required = pair("u_req1_V", "u_req2_V")
        bound = pair("bound_max_e1_mm", "bound_max_e2_mm")
        status = row["status"]
        excess = pair("excess_max_e1_mm", "excess_max_e2_mm")
        if status.startswith("failed"):
            excess = (math.inf, math.inf)
        return cls(
            kind=row["controller"],
            case=row["case"],
            rate_hz=float(row["rate_Hz"]),
            label=row["label"],
            status=status,
            max_e=pair("max_e1_mm", "max_e2_mm"),
            max_u=pair("max_u1_V", "max_u2_V"),
            sat=pair("sat1_pct", "sat2_pct"),
            max_y=pair("max_abs_y1_mm", "max_abs_y2_mm"),
            rms_obs=pair("rms_obs1_m_s2", "rms_obs2_m_s2"),
            stable_=row["stable"] == "true",
            end_stop_=row["end_stop"] == "true",
            chatters_=row["chatters"] == "true",
            required=None if any(math.isnan(v) for v in required) else required,
            over_limit_pct=pair("u_req_over1_pct", "u_req_over2_pct"),
            settled_max_e=_float(row, "settled_max_e_mm"),
            bound=None if all(math.isnan(v) for v in bound) else bound,
            excess=excess,
            hf_rms=pair("hf_rms1_V", "hf_rms2_V"),
            hf_pp=pair("hf_pp1_V", "hf_pp2_V"),
            noise_rail=pair("noise_rail1_pct", "noise_rail2_pct"),
        )

    @property
    def failed(self) -> bool:
        return self.status.startswith("failed")

    def max_error_mm(self) -> float:
        return math.inf if self.failed else nan_max(*self.max_e)

    def saturated_pct(self) -> float:
        return 100.0 if self.failed else nan_max(*self.sat)

    def max_abs_position_mm(self) -> float:
        return math.inf if self.failed else nan_max(*self.max_y)

    def settled_error_mm(self) -> float:
        return math.inf if math.isnan(self.settled_max_e) else self.settled_max_e

    def stable(self) -> bool:
        return self.stable_

    def end_stop(self) -> bool:
        return self.end_stop_

    def chatters(self) -> bool:
        return self.chatters_

    def within_limit_everywhere(self, limit: float) -> bool:
        return self.max_error_mm() < limit

    def required_voltage(self) -> float:
        return math.inf if self.required is None else nan_max(*self.required)

    def feasible(self, limit: float) -> bool:
        return self.required_voltage() <= limit

    def bound_mm(self) -> float:
        return math.nan if self.bound is None else nan_max(*self.bound)

    def worst_excess(self) -> float:
        """The larger of the two actuators' excess over the bound (mm)."""
        return nan_max(*self.excess)


def load_runs(path: Path) -> list[Run]:
    with path.open(newline="") as fh:
        return [Run.from_row(row) for row in csv.DictReader(fh)]


class Report:
    def __init__(self, meta: dict):
        self.meta = meta
        self.c = meta["constants"]
        self.text = ""
        self.checks: list[tuple[bool, str]] = []

    def check(self, ok: bool, what: str) -> None:
        self.checks.append((ok, what))

    def nominal_mm(self, case: str, rate: float) -> float | None:
        i = {"case1": 1, "case2": 2}.get(case)
        if i is None:
            return None
        if rate == 10_000.0:
            return self.c[f"nominal_10kHz_mm_case{i}"]
        if rate == 1_000.0:
            return self.c[f"nominal_1kHz_mm_case{i}"]
        return None

    # -- sections, in the order eha-robustness wrote them -------------------------------------

    def nominal_section(self, runs: list[Run]) -> None:
        c = self.c
        rows = []
        for r in runs:
            req = "—" if r.required is None else f"{f(r.required[0], 2)} / {f(r.required[1], 2)}"
            two = lambda p, d: f"{f(p[0], d)} / {f(p[1], d)}"  # noqa: E731
            if r.failed:
                e, u, sat, y, obs = r.status, "", "", "", ""
                valve = ["", "", ""]
            else:
                e, u, sat, y, obs = two(r.max_e, 4), two(r.max_u, 2), two(r.sat, 2), two(r.max_y, 2), two(r.rms_obs, 3)
                valve = [two(r.hf_rms, 3), two(r.hf_pp, 2), two(r.noise_rail, 3)]
            t = self.nominal_mm(r.case, r.rate_hz)
            verdict = ""
            if t is not None:
                ok = (
                    r.max_error_mm() <= t
                    and r.saturated_pct() < c["nominal_sat_pct"]
                    and r.max_abs_position_mm() <= c["startup_max_y_mm"]
                    and not r.end_stop()
                )
                if r.kind == CDOB:
                    self.check(
                        ok,
                        f"nominal, CDOB, {r.case}, {num(r.rate_hz)} Hz: max|e| {f(r.max_error_mm(), 4)} ≤ {num(t)} mm, "
                        f"sat {f(r.saturated_pct(), 2)} < {num(c['nominal_sat_pct'])} %, "
                        f"max|y| {f(r.max_abs_position_mm(), 2)} ≤ {num(c['startup_max_y_mm'])} mm",
                    )
                verdict = f"≤ {num(t)} mm {mark(ok)}"
            rows.append([r.kind, r.case, num(r.rate_hz), e, u, req, sat, y, obs, verdict, *valve])
        head = [
            "controller",
            "case",
            "rate (Hz)",
            "max|e| 1 / 2 (mm)",
            "max|u| 1 / 2 (V)",
            "required max|u| 1 / 2 (V)",
            "sat 1 / 2 (%)",
            "max|y| whole run 1 / 2 (mm)",
            "RMS(d̂−d) 1 / 2 (m/s²)",
            "target (CDOB)",
            "u >50 Hz RMS 1 / 2 (V)",
            "u >50 Hz p-p 1 / 2 (V)",
            "noise rail 1 / 2 (%)",
        ]
        self.text += f"## Nominal plant, realistic sensing\n\n{table(head, rows)}\n{VALVE_NOTE}\n"

    def corner_section(self, corners: list[Run], rates: list[float]) -> None:
        c = self.c
        u_limit = c["u_limit_V"]
        rows = []
        for kind in KINDS:
            for case in ("case1", "case2"):
                for rate in rates:
                    sel = [r for r in corners if r.kind == kind and r.case == case and r.rate_hz == rate]
                    if not sel:
                        continue
                    stable = sum(r.stable() for r in sel)
                    stops = sum(r.end_stop() for r in sel)
                    worst_e = last_max(sel, Run.max_error_mm)
                    worst_s = last_max(sel, Run.saturated_pct)
                    max_y = 0.0
                    for r in sel:
                        max_y = nan_max(max_y, r.max_abs_position_mm())
                    if kind == CDOB and rate == 10_000.0:
                        ok = stable == len(sel) and stops == 0 and worst_s.saturated_pct() < c["corner_sat_pct"]
                        what = (
                            f"corners, CDOB, {case}, 10 kHz: {stable}/{len(sel)} stable, {stops} with end stop, "
                            f"worst sat {f(worst_s.saturated_pct(), 2)} % ({worst_s.label}) < {num(c['corner_sat_pct'])} %"
                        )
                        infeasible = [r.label for r in sel if not r.feasible(u_limit)]
                        what += f"; {len(infeasible)} infeasible (required voltage above {num(u_limit)} V)" + (
                            f": {', '.join(infeasible)}" if infeasible else ""
                        )
                        if case == "case2":
                            w = last_max([r for r in sel if r.feasible(u_limit)], Run.max_error_mm)
                            if w is not None:
                                self.check(
                                    w.max_error_mm() <= c["corner_case2_mm"],
                                    f"corners, CDOB, case2, 10 kHz, feasible corners only: worst max|e| "
                                    f"{f(w.max_error_mm(), 4)} mm ({w.label}) ≤ {num(c['corner_case2_mm'])} mm",
                                )
                            ok &= worst_e.max_error_mm() <= c["corner_case2_mm"]
                            what += (
                                f", worst max|e| {f(worst_e.max_error_mm(), 4)} mm ({worst_e.label}) "
                                f"≤ {num(c['corner_case2_mm'])} mm"
                            )
                        self.check(ok, what)
                    rows.append(
                        [
                            kind,
                            case,
                            num(rate),
                            f"{stable}/{len(sel)}",
                            str(sum(r.chatters() for r in sel)),
                            str(stops),
                            f"{f(worst_e.max_error_mm(), 4)} ({worst_e.label})",
                            f"{f(worst_s.saturated_pct(), 2)} ({worst_s.label})",
                            f(max_y, 2),
                        ]
                    )
        head = [
            "controller",
            "case",
            "rate (Hz)",
            "stable",
            "chattering",
            "end stop",
            "worst max|e| (mm)",
            "worst sat (%)",
            "max|y| (mm)",
        ]
        self.text += f"## Single-group corners of the envelope (realistic sensing)\n\n{table(head, rows)}\n"
        # Every corner, case 2 at the highest rate, controllers side by side.
        rate = max([0.0, *rates])
        rows = []
        for name in self.meta["corners"]:
            req = next((r for r in corners if r.case == "case2" and r.label == name), None)
            row = [name, required_cell(req)]
            for kind in KINDS:
                r = next(
                    (r for r in corners if r.kind == kind and r.case == "case2" and r.rate_hz == rate and r.label == name),
                    None,
                )
                row.append(
                    ""
                    if r is None
                    else f"{f(r.max_error_mm(), 4)} / {f(r.saturated_pct(), 2)}{' stop' if r.end_stop() else ''}"
                )
            rows.append(row)
        head = per_controller_head(["corner", REQUIRED_COLUMN], "max|e| (mm) / sat (%)")
        self.text += f"### Every corner, case 2, {num(rate)} Hz\n\n{table(head, rows)}\n"

    def mc_section(self, mc: list[Run], rates: list[float], cases: list[str]) -> None:
        c = self.c
        rows = []
        for kind in KINDS:
            for case in cases:
                for rate in rates:
                    sel = [r for r in mc if r.kind == kind and r.case == case and r.rate_hz == rate]
                    if not sel:
                        continue
                    n, stable, stops, e, p95, worst, worst_label = summary(sel)
                    sat = [r.saturated_pct() for r in sel]
                    if kind == CDOB and case == "case2" and rate == 10_000.0:
                        self.check(
                            stable == n and stops == 0 and p95 <= c["mc_p95_mm"] and worst <= c["mc_worst_mm"],
                            f"Monte Carlo, CDOB, case2, 10 kHz, {n} plants: {stable} stable, {stops} with end stop, "
                            f"p95 max|e| {f(p95, 4)} ≤ {num(c['mc_p95_mm'])} mm, worst {f(worst, 4)} ≤ "
                            f"{num(c['mc_worst_mm'])} mm ({worst_label})",
                        )
                    within = sum(r.within_limit_everywhere(c["stable_limit_mm"]) for r in sel)
                    rows.append(
                        [
                            kind,
                            case,
                            num(rate),
                            str(n),
                            f"{100.0 * stable / n:.1f}",
                            f"{100.0 * within / n:.1f}",
                            str(sum(r.chatters() for r in sel)),
                            str(stops),
                            f(quantile(e, 0.5), 4),
                            f(p95, 4),
                            f"{f(worst, 4)} ({worst_label})",
                            f(quantile(sat, 0.95), 2),
                            f(quantile(sat, 1.0), 2),
                        ]
                    )
        head = [
            "controller",
            "case",
            "rate (Hz)",
            "plants",
            "stable (%)",
            "max|e| < 2 mm throughout (%)",
            "chattering",
            "end stop",
            "p50 max|e| (mm)",
            "p95 max|e| (mm)",
            "worst max|e| (mm)",
            "p95 sat (%)",
            "worst sat (%)",
        ]
        self.text += f"## Monte Carlo over the whole envelope (realistic sensing)\n\n{table(head, rows)}\n"
        self.mc_feasibility_section(mc, rates, cases)

    def mc_feasibility_section(self, mc: list[Run], rates: list[float], cases: list[str]) -> None:
        c = self.c
        u_limit, margin = c["u_limit_V"], c["feasible_margin_V"]
        subsets = [
            ("all", lambda r: True),
            ("feasible (required ≤ 10 V)", lambda r: r.feasible(u_limit)),
            ("with margin (required ≤ 9.5 V)", lambda r: r.feasible(margin)),
            ("infeasible (required > 10 V)", lambda r: not r.feasible(u_limit)),
        ]
        rows = []
        for kind in KINDS:
            for case in cases:
                for rate in rates:
                    for name, keep in subsets:
                        sel = [r for r in mc if r.kind == kind and r.case == case and r.rate_hz == rate and keep(r)]
                        n = len(sel)
                        if n == 0:
                            rows.append([kind, case, num(rate), name, "0"])
                            continue
                        _, stable, stops, e, p95, worst, worst_label = summary(sel)
                        if kind == CDOB and case == "case2" and rate == 10_000.0 and name.startswith("with margin"):
                            self.check(
                                stable == n and stops == 0 and p95 <= c["mc_p95_mm"] and worst <= c["mc_worst_mm"],
                                f"Monte Carlo, CDOB, case2, 10 kHz, the {n} plants feasible with margin (required ≤ "
                                f"{num(margin)} V): {stable} stable, {stops} with end stop, p95 max|e| {f(p95, 4)} ≤ "
                                f"{num(c['mc_p95_mm'])} mm, worst {f(worst, 4)} ≤ {num(c['mc_worst_mm'])} mm ({worst_label})",
                            )
                        sat = [r.saturated_pct() for r in sel]
                        settled = [r.settled_error_mm() for r in sel]
                        # Over the runs that have them: a failed run has no activity, a plant that
                        # needs ≥ u_max no noise rail time.
                        hf = [[r.hf_rms[i] for r in sel if not math.isnan(r.hf_rms[i])] for i in (0, 1)]
                        rail = [x for r in sel for x in r.noise_rail if not math.isnan(x)]
                        rows.append(
                            [
                                kind,
                                case,
                                num(rate),
                                name,
                                str(n),
                                f"{100.0 * stable / n:.1f}",
                                str(stops),
                                f(quantile(e, 0.5), 4),
                                f(p95, 4),
                                f"{f(worst, 4)} ({worst_label})",
                                f(quantile(settled, 1.0), 4),
                                str(sum(r.chatters() for r in sel)),
                                f(quantile(sat, 1.0), 2),
                                f"{f(quantile(hf[0], 0.95), 3)} / {f(quantile(hf[1], 0.95), 3)}",
                                f"{f(quantile(hf[0], 1.0), 3)} / {f(quantile(hf[1], 1.0), 3)}",
                                f(quantile(rail, 1.0), 3),
                            ]
                        )
        head = [
            "controller",
            "case",
            "rate (Hz)",
            "plants",
            "n",
            "stable (%)",
            "end stop",
            "p50 max|e| (mm)",
            "p95 max|e| (mm)",
            "worst max|e| (mm)",
            "worst settled max|e| (mm)",
            "chattering",
            "worst sat (%)",
            "p95 u >50 Hz RMS 1 / 2 (V)",
            "worst u >50 Hz RMS 1 / 2 (V)",
            "worst noise rail (%)",
        ]
        self.text += (
            "### Monte Carlo by feasibility (the voltage the true plant needs to follow the demand "
            f"exactly, from its inverse dynamics)\n\n{table(head, rows)}\n"
        )

    def bound_section(self, corners: list[Run], mc: list[Run], rates: list[float], cases: list[str]) -> None:
        c = self.c
        u = num(c["u_limit_V"])
        ms = num(c["bound_head_start_s"] * 1e3)
        self.text += (
            "## What the valve's limit forces: the capacity bound\n\n"
            f"Per plant and actuator, the least max|e| that the valve's {u} V permit by the "
            f"plant's physics, whatever the controller: {ms} ms before each stretch where the true "
            f"plant needs more than {u} V (its inverse dynamics), the true plant is started "
            "exactly on the demand's state (positions, velocities, the inverse's pressures and "
            "spools), the actuator that needs it is driven on the rail in the needed direction and "
            "the other by its own required voltage, clipped; the bound is the largest lag until the "
            "full-effort plant is back on the demand. It bounds every controller without preview of "
            f"the demand that is on the demand at some instant of those {ms} ms (0 on a feasible "
            "plant). Excess = max|e_i| − bound_i, the larger of the two actuators.\n\n"
        )
        # The bound is a property of (case, plant): one value per Monte Carlo label.
        rows = []
        for case in cases:
            plants: dict[str, Run] = {}
            for r in mc:
                if r.case == case:
                    plants.setdefault(r.label, r)
            ps = list(plants.values())
            bounds = [r.bound_mm() for r in ps]
            if not any(not math.isnan(b) for b in bounds):
                continue
            p50, p95 = quantile(bounds, 0.5), quantile(bounds, 0.95)
            worst = worst_by(ps, Run.bound_mm)
            positive = sum(b > 0.0 for b in bounds)
            if case == "case2":
                over_p95 = p95 - c["mc_p95_mm"]
                over_worst = worst.bound_mm() - c["mc_worst_mm"]
                what = (
                    f"capacity bound, Monte Carlo, case2, {len(ps)} plants ({positive} with a bound > 0): "
                    f"p95 {f(p95, 4)} ≤ {num(c['mc_p95_mm'])} mm, worst {f(worst.bound_mm(), 4)} ≤ "
                    f"{num(c['mc_worst_mm'])} mm ({worst.label})"
                )
                if over_p95 > 0.0 or over_worst > 0.0:
                    what += (
                        " — the Monte Carlo target is out of reach of any causal controller without "
                        f"preview: the bound's p95 exceeds it by {f(max(over_p95, 0.0), 4)} mm, its worst by "
                        f"{f(max(over_worst, 0.0), 4)} mm"
                    )
                self.check(over_p95 <= 0.0 and over_worst <= 0.0, what)
            rows.append(
                [case, str(len(ps)), str(positive), f(p50, 4), f(p95, 4), f"{f(worst.bound_mm(), 4)} ({worst.label})"]
            )
        head = ["case", "plants", "bound > 0", "p50 bound (mm)", "p95 bound (mm)", "worst bound (mm)"]
        self.text += f"### The bound over the Monte Carlo plants\n\n{table(head, rows)}\n"
        rows = []
        for kind in KINDS:
            for case in cases:
                for rate in rates:
                    sel = [r for r in mc if r.kind == kind and r.case == case and r.rate_hz == rate]
                    if not sel:
                        continue
                    bounded = [r for r in sel if r.bound_mm() > 0.0]
                    ex = [r.worst_excess() for r in bounded]
                    below = []
                    for r in sel:
                        m = math.inf
                        for x in r.excess:
                            m = nan_min(m, x)
                        if m < 0.0:
                            below.append(m)

                    def cell(runs: list[Run]) -> str:
                        w = worst_by(runs, Run.worst_excess)
                        return "—" if w is None else f"{f(w.worst_excess(), 4)} ({w.label})"

                    rows.append(
                        [
                            kind,
                            case,
                            num(rate),
                            str(len(bounded)),
                            f(quantile(ex, 0.5), 4),
                            f(quantile(ex, 0.95), 4),
                            cell(bounded),
                            cell(sel),
                            "0" if not below else f"{len(below)} (by up to {f(-quantile(below, 0.0), 4)} mm)",
                        ]
                    )
        head = [
            "controller",
            "case",
            "rate (Hz)",
            "plants with bound > 0",
            "their p50 excess (mm)",
            "p95 excess (mm)",
            "worst excess (mm)",
            "worst excess, all plants (mm)",
            "runs below the bound (either actuator)",
        ]
        self.text += f"### Each controller's excess over the bound, Monte Carlo\n\n{table(head, rows)}\n"
        # Every bounded plant (corners and Monte Carlo, case 2, the highest rate), controllers
        # side by side.
        rate = max([0.0, *rates])
        rows = []
        for runs in (corners, mc):
            first = next((k for k in KINDS if any(r.kind == k and r.rate_hz == rate for r in runs)), None)
            if first is None:
                continue
            plants = [
                r for r in runs if r.kind == first and r.case == "case2" and r.rate_hz == rate and r.bound_mm() > 0.0
            ]
            plants.sort(key=lambda r: _total(r.bound_mm()), reverse=True)
            for p in plants:
                row = [p.label, required_cell(p), f"{f(p.bound[0], 4)} / {f(p.bound[1], 4)}"]
                for kind in KINDS:
                    r = next(
                        (
                            r
                            for r in runs
                            if r.kind == kind and r.case == "case2" and r.rate_hz == rate and r.label == p.label
                        ),
                        None,
                    )
                    row.append("" if r is None else f"{f(r.max_error_mm(), 4)} / {f(r.worst_excess(), 4)}")
                rows.append(row)
        head = per_controller_head(["plant", REQUIRED_COLUMN, "bound 1 / 2 (mm)"], "max|e| / excess (mm)")
        self.text += f"### Every plant with a bound > 0, case 2, {num(rate)} Hz\n\n{table(head, rows)}\n"

    def envelope_section(self) -> str:
        rows = []
        for e in self.meta["envelope"]:
            lo, hi = e["low"], e["high"]
            if e["change"] == "factor" and e["distribution"] == "log-uniform":
                rng = f"× {num(lo)} … {num(hi)} (log-uniform)"
            elif e["change"] == "factor":
                rng = f"× {num(lo)} … {num(hi)}"
            elif e["change"] == "offset":
                rng = f"{signed(lo * 1e3)} … {signed(hi * 1e3)} mm"
            else:
                rng = f"× {num(lo)} … {num(hi)} on `disc_mass` and on `forearm_with_load_inertia − forearm_inertia`"
            rows.append([f"`{e['variable']}`", rng])
        return (
            "## The envelope (plant FMU variables; the controller keeps its nominal values)\n\n"
            f"From the study file `{self.meta['study']}`.\n\n{table(['variable', 'range'], rows)}\n"
        )

    def header(self) -> str:
        m, c = self.meta, self.c
        sensing = (
            "**exact sensing** (`--sensing exact`: no noise, no quantisation, the measured velocity; "
            "the targets are for realistic sensing)."
            if m["sensing"] == "exact"
            else "realistic sensing: Gaussian noise 1 µm RMS on y and 0.05 bar RMS on p_L at every "
            "controller sample, y then quantised to 1 µm, velocity estimated (not measured)."
        )
        d = num(m["duration_s"])
        settings = (
            "**Not the bench preset**: set over it (`--set`): "
            + ", ".join(f"`{n}` = {num(v)}" for n, v in m["settings"])
            + ".\n\n"
            if m["settings"]
            else ""
        )
        return (
            "# Robustness of the bench preset (`eha-robustness`)\n\n"
            "Native closed loop, coupled plant perturbed while the controllers keep their nominal "
            f"parameters; {sensing} {d} s per run, metrics on t ∈ [1, {d}] s, max|y| and end stops over the "
            f"whole run. Stable: the run completes with max|e| < {num(c['stable_limit_mm'])} mm over its settled "
            f"samples, those at least {num(c['recovery_time_s'])} s after the true plant last needed more than the "
            "valve's 10 V (its inverse dynamics; every sample of a feasible plant). Chattering: saturated on "
            f"more than {num(c['chatter_pct'])} % of the settled samples (on the rail where the plant does not "
            f"need it). Seed {m['seed']}, {m['samples']} Monte Carlo plants drawn uniformly over the envelope "
            f"({m['rejected_draws']} further draws rejected: their combined mount offsets put a dead point of "
            "the mount inside the ±32 mm stroke, a plant the model refuses).\n\n"
            f"{settings}## Targets (issue 8, CDOB)\n\n"
        )


def required_cell(r: Run | None) -> str:
    """The required-voltage cell of the per-plant tables."""
    if r is None or r.required is None:
        return "—"
    return f"{f(r.required[0], 2)} / {f(r.required[1], 2)} ({f(nan_max(*r.over_limit_pct), 2)} %)"


def per_controller_head(fixed: list[str], column: str) -> list[str]:
    return fixed + [f"{k}: {column}" for k in KINDS]


def summary(sel: list[Run]):
    """n, stable, with an end stop, the max|e| (mm), their p95, worst and the worst's label."""
    errors = [r.max_error_mm() for r in sel]
    w = last_max(sel, Run.max_error_mm)
    return (
        len(sel),
        sum(r.stable() for r in sel),
        sum(r.end_stop() for r in sel),
        errors,
        quantile(errors, 0.95),
        quantile(errors, 1.0),
        "" if w is None else w.label,
    )


def render(meta: dict, fixed: list[Run], mc: list[Run]) -> str:
    """report.md from ``run.json``'s contents and the runs of corners.csv and montecarlo.csv."""
    rep = Report(meta)
    rates = [float(r) for r in meta["rates_Hz"]]
    rep.nominal_section([r for r in fixed if r.label == "nominal"])
    corners = [r for r in fixed if r.label != "nominal"]
    rep.corner_section(corners, rates)
    rep.mc_section(mc, rates, meta["mc_cases"])
    rep.bound_section(corners, mc, rates, meta["mc_cases"])
    text = rep.header()
    text += "".join(f"* {mark(ok)} {what}\n" for ok, what in rep.checks)
    text += "\n" + rep.text + rep.envelope_section()
    text += (
        f"\n{meta['runs']} runs in {meta['wall_s']:.1f} s wall ({meta['run_s_summed']:.1f} s summed over runs, "
        f"{meta['threads']} threads).\n"
    )
    return text


def write(directory: Path) -> tuple[Path, Path | None]:
    """Writes ``directory/report.md`` and, if there are Monte Carlo runs, the figure; returns
    their paths."""
    from . import robustness_plot

    meta = json.loads((directory / "run.json").read_text())
    fixed = load_runs(directory / "corners.csv")
    mc = load_runs(directory / "montecarlo.csv")
    report = directory / "report.md"
    report.write_text(render(meta, fixed, mc))
    figure = None
    if mc:
        figure = robustness_plot.figure(robustness_plot.load(directory / "montecarlo.csv"), directory / FIGURE)
    return report, figure


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dir", type=Path, default=Path("target/robustness"), help="eha-robustness's --out")
    a = p.parse_args(argv)
    try:
        report, figure = write(a.dir)
    except FileNotFoundError as e:
        print(f"{e.filename}: not found (run eha-robustness --out {a.dir} first)")
        return 2
    print(report.read_text(), end="")
    print(f"wrote {report}" + (f", {figure}" if figure else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
