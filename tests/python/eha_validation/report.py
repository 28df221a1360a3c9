"""The results table (terminal, Markdown, CSV), the paper's claims beside it, the comparison
with the paper's reported levels, the native-vs-FMU agreement and the per-step timing split.

Acceptance targets are not here: they are asserted by the tests (tests/python).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from . import markdown
from .cosim import controller_label
from .metrics import METRIC_HEADERS, METRICS, VALVE_METRICS
from .native import TRAJ_TOL
from .runner import RunSummary

#: What the paper reports (Section 4.2, Figs. 4–9; experiment Section 5.2 for d and pL), by
#: (case, controller). Shown beside the rows they concern.
CLAIMS = {
    ("case1", "cdob_backstepping"): "~0.1 mm (Fig. 6)",
    ("case1", "flatness_pidob"): "d̂ visibly biased (Fig. 5b)",
    ("case1", "robust_hinf"): "~1 mm (Fig. 4)",
    ("case2", "cdob_backstepping"): "smallest error; u → 10 V (Fig. 9)",
    ("case2", "robust_hinf"): "~5 mm, asymmetric bias (Fig. 7)",
}
CASE_CLAIMS = {"case1": "d ≲ 200 m/s², pL < 14 bar"}


def claim_for(case: str, controller: str) -> str:
    parts = [p for p in (CLAIMS.get((case, controller)), CASE_CLAIMS.get(case)) if p]
    return "; ".join(parts)


def paper_row(result: RunSummary) -> bool:
    """The paper's simulation is the exogenous-load (`paper`) model with ideal sensors: its claims
    go beside those rows only."""
    return result.config.load_model == "paper" and result.config.sensing.ideal


def _fmt(x, digits=4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    if x == 0:
        return "0"
    ax = abs(x)
    if ax >= 1000:
        return f"{x:.0f}"
    if ax >= 0.01:
        return f"{x:.{digits}g}" if ax < 100 else f"{x:.1f}"
    return f"{x:.3g}"


@dataclass
class Row:
    result: RunSummary
    act: int

    @property
    def cfg(self):
        return self.result.config

    @property
    def metrics(self):
        return None if self.result.metrics is None else self.result.metrics[self.act - 1]

    @property
    def native_max_e_mm(self) -> float | None:
        nat = self.result.native
        return None if nat is None or nat.native_max_e_mm is None else nat.native_max_e_mm[self.act - 1]


def rows_of(results: list[RunSummary]) -> list[Row]:
    return [Row(r, a) for r in results for a in (1, 2)]


def agreement_cell(result: RunSummary) -> str:
    """'✓ traj 1.2e-16' (trajectory discrepancy, metrics within the native table's precision) or '✗ …'."""
    ag = result.native
    if ag is None:
        return "—"
    m, tr = ag.metrics, ag.trajectory
    txt = f"traj {tr.max_rel:.1e}" if tr else "metrics only"
    if not m.ok:
        txt += f", {m.metric} off"
    return ("✓ " if ag.ok else "✗ ") + txt


# --------------------------------------------------------------------------------------------
# Comparison with the paper's reported levels


@dataclass
class Check:
    what: str
    value: str
    ok: bool | None  #: None: informative, no pass/fail


def checks(results: list[RunSummary]) -> list[Check]:
    ok_runs = [r for r in results if r.ok and r.config.sensing.ideal]
    out: list[Check] = []

    def find(lm, case, ctrl, step):
        for r in ok_runs:
            c = r.config
            if c.load_model == lm and c.demand.name == case and c.controller == ctrl and abs(c.step - step) < 1e-15:
                return r
        return None

    steps = sorted({r.config.step for r in ok_runs})
    for step in steps:
        hs = f"h = {step * 1e3:g} ms"
        for lm in ("paper", "coupled"):
            for case in ("case1", "case2"):
                cd, fl, hi = (find(lm, case, k, step) for k in ("cdob_backstepping", "flatness_pidob", "robust_hinf"))
                if cd and fl and hi:
                    a, b, c = cd.max_e_mm, fl.max_e_mm, hi.max_e_mm
                    out.append(
                        Check(
                            f"{lm} load model, {case}, {hs}: ranking CDOB ≤ Flatness+PIDOB < H∞ (max|e|)",
                            f"{_fmt(a)} ≤ {_fmt(b)} < {_fmt(c)} mm",
                            a <= b < c,
                        )
                    )
        for lm in ("paper", "coupled"):
            rs = [r for r in ok_runs if r.config.load_model == lm and r.config.demand.name == "case1" and abs(r.config.step - step) < 1e-15]
            if rs:
                d = max(m.max_d for r in rs for m in r.metrics)
                p = max(m.max_pL_bar for r in rs for m in r.metrics)
                out.append(Check(f"paper: case 1 loads, {lm} load model, {hs}: max|d| ≲ 200 m/s²", f"{_fmt(d)} m/s²", d <= 250.0))
                out.append(Check(f"paper: case 1 pressures, {lm} load model, {hs}: max|pL| < 14 bar", f"{_fmt(p)} bar", p < 14.0))
            r = find(lm, "case2", "cdob_backstepping", step)
            if r:
                u = max(m.max_u_V for m in r.metrics)
                out.append(Check(f"paper: case 2 CDOB voltage approaches 10 V, {lm} load model, {hs}", f"max|u| = {_fmt(u)} V", u >= 8.0))
            for case, ref in (("case1", 1.0), ("case2", 5.0)):
                r = find(lm, case, "robust_hinf", step)
                if r:
                    e = r.max_e_mm
                    out.append(
                        Check(f"paper: H∞ {case} ~{ref:g} mm, {lm} load model, {hs} (within ×2)", f"{_fmt(e)} mm", ref / 2 <= e <= 2 * ref)
                    )
            # Does the coupled observer beat the decoupled one?
            for case in ("case1", "case2"):
                cd, hd = find(lm, case, "cdob_backstepping", step), find(lm, case, "hdob_backstepping", step)
                if cd and hd:
                    oc = max(m.rms_obs for m in cd.metrics)
                    oh = max(m.rms_obs for m in hd.metrics)
                    out.append(
                        Check(
                            f"CDOB vs HDOB, {lm} load model, {case}, {hs}: max|e| and RMS(d̂−d)",
                            f"CDOB {_fmt(cd.max_e_mm)} mm / {_fmt(oc)} m/s² vs HDOB {_fmt(hd.max_e_mm)} mm / {_fmt(oh)} m/s²",
                            None,
                        )
                    )
    compared = [r for r in ok_runs if r.native is not None]
    if compared:
        trs = [r.native.trajectory for r in compared if r.native.trajectory is not None]
        worst = max((t.max_rel for t in trs), default=math.nan)
        worst_sig = max(trs, key=lambda t: t.max_rel).signal if trs else ""
        bad = [r.config.key for r in compared if not r.native.ok]
        out.append(
            Check(
                "native (non-FMI) closed loop agrees with the FMU co-simulation (metrics within the "
                f"native table's printed precision; y, u, d, d̂, pL at 1 kHz within {TRAJ_TOL:g} of their range)",
                f"{len(compared)} runs compared, {len(trs)} with trajectories; max trajectory discrepancy "
                + ((f"{worst:.2e} (in {worst_sig})" if worst > 0 else "0 (bit-identical)") if trs else "—")
                + (f"; out of tolerance: {', '.join(bad)}" if bad else ""),
                not bad,
            )
        )
    return out


# --------------------------------------------------------------------------------------------
# Tables


def table_header(native: bool) -> list[str]:
    h = ["load", "case", "controller", "preset", "sensing", "h (ms)", "act"] + [METRIC_HEADERS[k] for k in METRICS]
    if native:
        h += ["native max|e| (mm)", "FMU vs native"]
    h += ["paper"]
    return h + [METRIC_HEADERS[k] for k in VALVE_METRICS]


_LEFT = 7  # the identifying columns, left-aligned in the terminal


def table_rows(results: list[RunSummary], native: bool) -> list[list[str]]:
    out = []
    for row in rows_of(results):
        c = row.cfg
        base = [
            c.load_model,
            c.demand.name,
            controller_label(c.controller),
            c.effective_preset,
            c.sensing.name,
            f"{c.step * 1e3:g}",
            str(row.act),
        ]
        m = row.metrics
        if m is None:
            cells = ["FAILED"] + [""] * (len(METRICS) - 1)
        else:
            cells = [_fmt(getattr(m, k)) for k in METRICS]
            if not c.has_observer:  # no observer: the figure is RMS(d) itself
                cells[METRICS.index("rms_obs")] = f"({cells[METRICS.index('rms_obs')]})"
        if native:
            cells += [_fmt(row.native_max_e_mm), agreement_cell(row.result) if row.act == 1 else ""]
        claim = claim_for(c.demand.name, c.controller) if (row.act == 1 and paper_row(row.result)) else ""
        valve = [""] * len(VALVE_METRICS) if m is None else [_fmt(getattr(m, k)) for k in VALVE_METRICS]
        out.append(base + cells + [claim] + valve)
    return out


def terminal_table(results: list[RunSummary]) -> str:
    native = any(r.native is not None for r in results)
    claim = len(table_header(native)) - 1 - len(VALVE_METRICS)

    def claim_last(cells):  # on a terminal the (long) claim goes last, after the valve columns
        return cells[:claim] + cells[claim + 1 :] + [cells[claim]]

    head = claim_last(table_header(native))
    rows = [claim_last(r) for r in table_rows(results, native)]
    widths = [max(len(head[j]), *(len(r[j]) for r in rows)) for j in range(len(head))]
    widths[-1] = min(widths[-1], 40)

    def line(cells):
        return "  ".join(
            c.ljust(widths[j]) if j < _LEFT or j == len(cells) - 1 else c.rjust(widths[j])
            for j, c in enumerate(cells)
        ).rstrip()

    sep = "  ".join("-" * w for w in widths)
    out = [line(head), sep]
    prev = None
    for r in rows:
        key = (r[0], r[1], r[4])
        if prev is not None and key != prev:
            out.append("")
        prev = key
        out.append(line(r))
    return "\n".join(out)


def markdown_table(results: list[RunSummary]) -> str:
    native = any(r.native is not None for r in results)
    head = table_header(native)
    rows = table_rows(results, native)
    return markdown.table(head, rows)


def timing_lines(results: list[RunSummary], markdown: bool = False) -> list[str]:
    ok = [r for r in results if r.ok]
    head = ["run", "wall (s)", "µs/step", "controller FMU", "plant FMU", "Python master", "ctypes dispatch (6 calls)"]
    rows = []
    for r in ok:
        us = r.timing.per_step_us()
        rows.append(
            [
                r.config.key,
                f"{r.wall:.1f}",
                f"{us['total']:.1f}",
                f"{us['controller']:.1f}",
                f"{us['plant']:.1f}",
                f"{us['python']:.1f}",
                _fmt(us["dispatch"], 2),
            ]
        )
    if ok:
        tot = [
            sum(r.timing.per_step_us()[k] for r in ok) / len(ok) for k in ("total", "controller", "plant", "python", "dispatch")
        ]
        rows.append(["mean", f"{sum(r.wall for r in ok) / len(ok):.1f}"] + [f"{x:.1f}" for x in tot[:4]] + [_fmt(tot[4], 2)])
    if markdown:
        return ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"] + [
            "| " + " | ".join(r) + " |" for r in rows
        ]
    widths = [max(len(head[j]), *(len(r[j]) for r in rows)) if rows else len(head[j]) for j in range(len(head))]

    def fmt(cells):
        return "  ".join(c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(cells))

    return [fmt(head), "  ".join("-" * w for w in widths)] + [fmt(r) for r in rows]


def checks_lines(cs: list[Check], markdown: bool = False) -> list[str]:
    out = []
    for c in cs:
        mark = "info" if c.ok is None else ("PASS" if c.ok else "FAIL")
        out.append(f"- **{mark}** {c.what}: {c.value}" if markdown else f"[{mark}] {c.what}: {c.value}")
    return out


TIMING_NOTE = (
    "Per communication step: 'controller FMU' and 'plant FMU' are the wall time inside each FMU's "
    "fmi2SetReal + fmi2DoStep + fmi2GetReal (ctypes dispatch + native code); 'Python master' is the "
    "rest of the loop; 'ctypes dispatch' is 6 × the measured cost of an FMI call that does no work, "
    "the part of the FMU columns that is Python-side call overhead."
)


def write_csv(results: list[RunSummary], path: Path) -> None:
    native = any(r.native is not None for r in results)
    head = ["load_model", "case", "controller", "preset", "sensing", "step_s", "actuator"] + METRICS
    if native:
        head += ["native_max_e_mm", "native_trajectory_max_rel_discrepancy", "native_agrees"]
    head += ["wall_s", "us_per_step", "us_controller", "us_plant", "us_python", "paper_claim", "error"]
    head += VALVE_METRICS
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for row in rows_of(results):
            c = row.cfg
            rec = [c.load_model, c.demand.name, c.controller, c.effective_preset, c.sensing.name, f"{c.step:g}", row.act]
            m = row.metrics
            rec += [repr(getattr(m, k)) if m else "" for k in METRICS]
            if native:
                ag = row.result.native
                tr = ag.trajectory if ag else None
                nm = row.native_max_e_mm
                rec += [repr(nm) if nm is not None else "", repr(tr.max_rel) if tr else "", str(ag.ok) if ag else ""]
            if row.result.timing is not None:
                us = row.result.timing.per_step_us()
                rec += [f"{row.result.wall:.3f}"] + [f"{us[k]:.3f}" for k in ("total", "controller", "plant", "python")]
            else:
                rec += [""] * 5
            rec += [claim_for(c.demand.name, c.controller) if paper_row(row.result) else "", row.result.error or ""]
            rec += [("" if math.isnan(getattr(m, k)) else repr(getattr(m, k))) if m else "" for k in VALVE_METRICS]
            w.writerow(rec)


def native_timing_line(native_us: dict) -> str:
    """The native loop's compute per step, the floor under the FMU columns."""
    if not native_us:
        return ""
    parts = [f"{us:.2f} µs/step at h = {h * 1e3:g} ms" for h, us in sorted(native_us.items())]
    return (
        "Native closed loop (the same Rust controller + plant, no FMI, no Python): "
        + ", ".join(parts)
        + " — the numerical work inside the two FMUs; the rest of the FMU columns is the FMI/ctypes call path."
    )


def write_markdown(
    results: list[RunSummary],
    cs: list[Check],
    path: Path,
    preamble: list[str],
    native_timing: str = "",
    window_text: str = "t ∈ [1, 10] s",
) -> None:
    lines = ["# EHA closed loop through the FMUs (fmpy co-simulation)", ""] + preamble + [""]
    lines += [f"## Metrics ({window_text})", "", markdown_table(results), ""]
    lines += ["## Comparison with the paper", ""] + checks_lines(cs, markdown=True) + [""]
    lines += ["## Time per communication step (µs)", "", TIMING_NOTE, ""] + timing_lines(results, markdown=True)
    if native_timing:
        lines += ["", native_timing]
    errs = [r for r in results if not r.ok]
    if errs:
        lines += ["", "## Failed runs", ""] + [f"- `{r.config.key}`: {r.error}" for r in errs]
    path.write_text("\n".join(lines) + "\n")
